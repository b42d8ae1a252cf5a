"""Issue 17 in Chromium: a scenario kind declared outside wheelchair/ (tests/kinds/ramp.py) is in the study
and simulation forms, with its label, unit, help and bounds, though nothing in frontend/ names it; a study
and a simulation of it run on the real worker. The service's processes declare the kind at start-up
(tests/kinds/sitecustomize.py on their PYTHONPATH).
"""

import re
import time

from playwright.sync_api import expect

LONG = 120_000  # ms: a study or a simulation, with the worker's first warm-up


def finished(dashboard, route, job_id):
    for _ in range(600):
        state = dashboard.http.get(f"/{route}/{job_id}").json()
        if state["status"] in {"succeeded", "failed", "cancelled"}:
            return state
        time.sleep(0.2)
    raise AssertionError(f"{route}/{job_id} still {state['status']}")


def test_a_declared_kind_is_in_the_study_form_and_its_study_runs(page, ramp_dashboard):
    page.goto(f"{ramp_dashboard.url}/#/new")
    page.locator("[data-preset='paper']").click()
    kind = page.locator("#f-scenarios-0-kind")
    expect(kind.locator("option[value='ramp']")).to_have_text("ramp")
    kind.select_option("ramp")
    height = page.locator("#f-scenarios-0-ramp_height")
    expect(height).to_have_value("0.08")  # the kind's default
    expect(page.locator("label[for='f-scenarios-0-ramp_height']")).to_have_text("Ramp height (m)")
    expect(page.locator("[data-path='scenarios.0.ramp_height'] .help")).to_have_text("e.g. 0.08 over 1 m")
    expect(page.locator("fieldset.scenario .help").first).to_contain_text("rolling up a ramp")
    expect(page.locator("#f-scenarios-0-road_seed")).to_have_count(0)  # the road's fields left with the road
    expect(page.locator("#f-scenarios-0-duration")).to_have_value("5")  # the preset's, kept across kinds
    height.fill("0.5")
    height.dispatch_event("change")
    expect(page.locator("#err-scenarios-0-ramp_height")).to_have_text("must be ≤ 0.3")  # the kind's bound
    height.fill("0.05")
    page.locator("#f-scenarios-0-duration").fill("1")
    for name in ("m_s", "m_c", "m_ft", "m_rt", "N_s", "c_zf", "c_zr"):
        page.locator(f"#f-variables-{name}-use").uncheck()
    page.locator("#f-pop_size").fill("8")
    page.locator("#f-n_gen").fill("2")
    page.get_by_role("button", name="Start study").click()
    page.wait_for_url("**/#/study/*", timeout=LONG)
    job_id = page.evaluate("location.hash").rsplit("/", 1)[1]
    spec = ramp_dashboard.http.get(f"/optimisations/{job_id}").json()["spec"]
    assert spec["scenarios"] == [{"kind": "ramp", "name": None, "duration": 1.0, "user_mass_kg": 0.0, "speed_kmh": 8.0,
                                  "ramp_start": 1.0, "ramp_length": 1.0, "ramp_height": 0.05}]
    assert finished(ramp_dashboard, "optimisations", job_id)["status"] == "succeeded"
    front = ramp_dashboard.http.get(f"/optimisations/{job_id}/front").json()
    assert [s["name"] for s in front["scenarios"]] == ["ramp 5 cm"] and len(front["F"]) > 0


def test_a_declared_kind_is_in_the_simulation_form_and_runs(page, ramp_dashboard):
    page.goto(f"{ramp_dashboard.url}/#/simulate")
    page.select_option("#f-scenario-kind", "ramp")
    expect(page.locator("#f-scenario-speed_kmh")).to_have_value("8")  # an on-the-road kind has a speed
    page.fill("#f-scenario-ramp_height", "0.06")
    page.fill("#f-scenario-duration", "1")
    page.get_by_role("button", name="Run simulation").click()
    page.wait_for_url(re.compile(r"#/simulate/\w+$"), timeout=LONG)
    sim_id = page.url.rsplit("/", 1)[1]
    sim = finished(ramp_dashboard, "simulations", sim_id)
    assert sim["status"] == "succeeded", sim
    assert sim["request"]["scenario"]["kind"] == "ramp" and sim["request"]["scenario"]["ramp_height"] == 0.06
