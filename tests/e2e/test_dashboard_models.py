"""Issue 20's model selector in Chromium against a real API and worker: New study and Simulate offer the paper
and pitch models; the pitch model's parameters and design variables appear, with their units, only when it is
chosen; the choice reaches the request, and a 422 on a pitch parameter lands at its field. New study also sends
the kernel's precision (issue 21).
"""

import re
import time

from playwright.sync_api import expect

LONG = 120_000  # ms: a simulation, with the worker's first warm-up under load
PITCH_PARAMETERS = {"k_s": "m", "k_u": "m", "user_x": "m", "user_z": "m", "d_zf": "N·s/m", "d_zr": "N·s/m"}


def finished(dashboard, sim_id):
    for _ in range(900):
        state = dashboard.http.get(f"/simulations/{sim_id}").json()
        if state["status"] in {"succeeded", "failed", "cancelled"}:
            return state
        time.sleep(0.2)
    raise AssertionError(f"simulation {sim_id} still {state['status']}")


def test_simulate_offers_the_pitch_models_parameters_and_sends_the_model(page, dashboard):
    page.goto(f"{dashboard.url}/#/simulate")
    model = page.locator("#f-model")
    expect(model).to_have_value("paper")
    expect(model.locator("option")).to_have_text(["paper", "pitch"])
    expect(page.locator("[data-path='overrides.k_s']")).to_be_hidden()  # not a parameter of the paper's chair
    expect(page.locator("[data-path='overrides.d_zf']")).to_be_visible()
    model.select_option("pitch")
    expect(page.locator("[data-path='model'] .help")).to_contain_text("pitch")
    for name, unit in PITCH_PARAMETERS.items():
        expect(page.locator(f"label[for='f-overrides-{name}']")).to_have_text(re.compile(rf"^{name}\s*\({re.escape(unit)}\)\s*$"))
    page.fill("#f-overrides-k_s", "-1")
    page.fill("#f-scenario-duration", "1")
    page.get_by_role("button", name="Run simulation").click()
    expect(page.locator("#err-overrides-k_s")).to_contain_text("must be > 0", timeout=LONG)  # the API's 422, at its field
    expect(page.locator("#f-overrides-k_s")).to_have_attribute("aria-invalid", "true")
    page.fill("#f-overrides-k_s", "0.3")
    page.fill("#f-overrides-user_x", "0.05")
    page.get_by_role("button", name="Run simulation").click()
    page.wait_for_url(re.compile(r"#/simulate/\w+$"), timeout=LONG)
    sim = finished(dashboard, page.url.rsplit("/", 1)[1])
    assert sim["status"] == "succeeded", sim
    assert sim["request"]["model"] == "pitch" and sim["request"]["overrides"] == {"k_s": 0.3, "user_x": 0.05}
    page.reload()
    expect(page.locator("#f-model")).to_have_value("pitch")  # the shown run's model, kept in the form
    expect(page.locator("#f-overrides-k_s")).to_have_value("0.3")


def test_new_study_offers_the_pitch_models_variables_and_shows_its_422(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.locator("[data-preset='paper']").click()
    expect(page.locator("#f-model")).to_have_value("paper")
    k_s = page.locator("[data-path='variables.k_s']")
    expect(k_s).to_be_hidden()
    page.select_option("#f-model", "pitch")
    expect(k_s).to_be_visible()
    expect(page.locator("label[for='f-variables-user_x-use']")).to_contain_text("(m)")
    page.check("#f-variables-k_s-use")
    page.fill("#f-variables-k_s-lb", "0.2")
    page.fill("#f-variables-k_s-ub", "40")  # beyond the physical limit of 1 m: the API refuses it
    page.fill("#f-pop_size", "8")
    page.fill("#f-n_gen", "1")
    page.get_by_role("button", name="Start study").click()
    expect(page.locator("#err-variables-k_s")).to_contain_text("physical limits", timeout=LONG)
    expect(page.locator(".form-summary")).to_contain_text("k")
    page.select_option("#f-model", "paper")  # the paper model's study no longer sends k_s
    expect(k_s).to_be_hidden()
    body = page.evaluate("""() => new Promise((resolve) => {
      const original = window.fetch;
      window.fetch = (url, init) => { if (init?.method === 'POST') resolve(JSON.parse(init.body)); return original(url, init); };
      document.querySelector("form[aria-label='New study'] button[type=submit]").click();
    })""")
    assert body["model"] == "paper" and "k_s" not in body["variables"], body
    assert body["precision"] == "double", body


def test_new_study_sends_the_kernels_precision(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.locator("[data-preset='paper']").click()
    page.locator("summary", has_text="Advanced settings").click()
    precision = page.locator("#f-precision")
    expect(precision).to_have_value("double")
    expect(precision.locator("option")).to_have_text(["double", "single"])  # from the API's schema
    precision.select_option("single")
    page.fill("#f-pop_size", "8")
    page.fill("#f-n_gen", "2")
    page.get_by_role("button", name="Start study").click()
    page.wait_for_url("**/#/study/*", timeout=LONG)
    spec = dashboard.http.get(f"/optimisations/{page.url.split('/study/')[1]}").json()["spec"]
    assert spec["precision"] == "single", spec


def test_a_pitch_runs_histories_show_theta_and_the_seat_acceleration(page, dashboard):
    sim = dashboard.http.post("/simulations/", json={"model": "pitch", "scenario": {"kind": "curb", "duration": 1.0}})
    assert sim.status_code in (200, 202), sim.text
    done = finished(dashboard, sim.json()["id"])
    assert done["status"] == "succeeded", done
    page.goto(f"{dashboard.url}/#/simulate/{done['id']}")
    lengths = "k => document.querySelector(`[data-history='${k}']`)?.data?.[0]?.y?.length ?? 0"
    for key in ("theta", "thetadd", "zdd"):
        page.wait_for_function(f"({lengths})('{key}') > 10", timeout=LONG)
    theta = page.evaluate("document.querySelector(\"[data-history='theta']\").data[0].y")
    assert max(theta) > min(theta)  # the chair pitches over the kerb
    layout = "k => document.querySelector(`[data-history='${k}']`).layout.title.text"
    assert page.evaluate(f"({layout})('zdd')") == "Seat acceleration (pitch model)"
    assert page.evaluate(f"({layout})('theta')") == "Pitch of the sprung mass"
    paper = dashboard.http.post("/simulations/", json={"scenario": {"kind": "curb", "duration": 1.0}})
    paper_id = finished(dashboard, paper.json()["id"])["id"]
    page.goto(f"{dashboard.url}/#/simulate/{paper_id}")
    page.wait_for_function(f"({lengths})('zdd') > 10", timeout=LONG)
    expect(page.locator("[data-history='theta']")).to_have_count(0)  # the paper's chair does not pitch
    assert page.evaluate(f"({layout})('zdd')") == "Sprung-mass acceleration"


def test_simulate_this_design_runs_a_pitch_studys_design_in_the_pitch_model(page, dashboard):
    body = {"model": "pitch", "variables": {"K_s": [10_000, 20_000], "k_s": [0.2, 0.4]}, "pop_size": 6, "n_gen": 1,
            "scenarios": [{"kind": "curb", "duration": 1.0}]}
    job = dashboard.http.post("/optimisations/", json=body)
    assert job.status_code == 202, job.text
    study_id = job.json()["id"]
    for _ in range(900):
        if dashboard.http.get(f"/optimisations/{study_id}").json()["status"] in {"succeeded", "failed"}:
            break
        time.sleep(0.2)
    page.goto(f"{dashboard.url}/#/study/{study_id}")
    page.get_by_role("button", name="Simulate the suggested compromise").click()
    page.wait_for_function("() => document.querySelector(\"[data-region=simulation] [data-history='theta']\")?.data?.length === 2",
                           timeout=LONG)
    runs = dashboard.http.get("/simulations/").json()["data"]
    mine = [s for s in runs if (s.get("label") or "").startswith(f"study {study_id}")]
    # the design's run is labelled with the study; the nominal's may be an identical earlier run, reused
    assert any("design #" in s["label"] for s in mine) and all(s["request"]["model"] == "pitch" for s in mine), mine
