"""Issue 20's study form in Chromium against a real API and worker: a scenario's parameter overrides (tyre damping
among them), a road's band in Hz, constraints that name their scenarios and the study's fixed parameters, each
field with its unit and each 422 at its field; "New study from this one" and "Simulate this design" carry the
study's parameters."""

import time

from playwright.sync_api import expect

LONG = 120_000  # ms: a study or a simulation, with the worker's first warm-up under load


def submit(page):
    page.get_by_role("button", name="Start study").click()


def add_parameter(page, container, name, value):
    """A new row in a parameters field: pick the parameter, type its value."""
    box = page.locator(f"[data-path='{container}']")
    box.get_by_role("button", name="Add a parameter").click()
    box.locator(".parameter-row select").last.select_option(name)
    page.fill(f"#f-{container.replace('.', '-')}-{name}", value)


def wait_for(dashboard, kind, job_id):
    for _ in range(900):
        state = dashboard.http.get(f"/{kind}/{job_id}").json()
        if state["status"] in {"succeeded", "failed", "cancelled"}:
            return state
        time.sleep(0.2)
    raise AssertionError(f"{kind} {job_id} still {state['status']}")


def test_overrides_band_constraint_scenarios_and_fixed_parameters_each_at_its_field(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.select_option("#f-model", "pitch")
    page.fill("#f-name", "damped tyres")
    page.fill("#f-pop_size", "6")
    page.fill("#f-n_gen", "1")
    page.fill("#f-scenarios-0-name", "rough")
    page.fill("#f-scenarios-0-duration", "1")
    expect(page.locator("label[for='f-scenarios-0-band_hz']")).to_contain_text("(Hz)")
    page.fill("#f-scenarios-0-band_hz", "20,1")  # high below low: the API's 422, at the band
    submit(page)
    expect(page.locator("#err-scenarios-0-band_hz")).to_contain_text("low < high", timeout=LONG)
    page.fill("#f-scenarios-0-band_hz", "0.5,20")

    add_parameter(page, "scenarios.0.overrides", "k_s", "-1")  # a scenario's parameter: refused at its row
    submit(page)
    expect(page.locator("#err-scenarios-0-overrides-k_s")).not_to_be_empty(timeout=LONG)
    row = page.locator("[data-path='scenarios.0.overrides.k_s']")
    row.locator("select").select_option("d_zf")  # the row follows its parameter: path, unit, placeholder
    expect(page.locator("label[for='f-scenarios-0-overrides-d_zf']")).to_have_text("d_zf (N·s/m)")
    page.fill("#f-scenarios-0-overrides-d_zf", "150")

    page.locator("[data-path='constraints']").get_by_role("button", name="Add a constraint").click()
    page.select_option("#f-constraints-0-metric", "pitch_acc_rms")
    page.fill("#f-constraints-0-limit", "50")
    page.fill("#f-constraints-0-scenarios", "smooth")  # no such scenario
    submit(page)
    expect(page.locator("#err-constraints-0-scenarios")).to_contain_text("smooth", timeout=LONG)
    page.fill("#f-constraints-0-scenarios", "rough")

    add_parameter(page, "parameters", "d_zr", "-5")  # the study's fixed parameters: a 422 at its row too
    expect(page.locator("label[for='f-parameters-d_zr']")).to_have_text("d_zr (N·s/m)")
    submit(page)
    expect(page.locator("#err-parameters-d_zr")).not_to_be_empty(timeout=LONG)
    page.fill("#f-parameters-d_zr", "100")
    submit(page)
    page.wait_for_url("**/#/study/*", timeout=LONG)
    study_id = page.url.split("/study/")[1]
    spec = dashboard.http.get(f"/optimisations/{study_id}").json()["spec"]
    assert spec["model"] == "pitch" and spec["parameters"] == {"d_zr": 100}
    [scenario] = spec["scenarios"]
    assert scenario["band_hz"] == [0.5, 20] and scenario["overrides"] == {"d_zf": 150} and scenario["name"] == "rough"
    assert spec["constraints"][0]["scenarios"] == ["rough"]
    assert wait_for(dashboard, "optimisations", study_id)["status"] == "succeeded"

    # "New study from this one": every one of those fields filled again, and the same spec sent
    page.goto(f"{dashboard.url}/#/new?from={study_id}")
    expect(page.locator("#f-parameters-d_zr")).to_have_value("100")
    expect(page.locator("#f-scenarios-0-overrides-d_zf")).to_have_value("150")
    expect(page.locator("#f-scenarios-0-band_hz")).to_have_value("0.5,20")
    submit(page)
    page.wait_for_url(lambda url: "/study/" in url and study_id not in url, timeout=LONG)
    again = dashboard.http.get(f"/optimisations/{page.url.split('/study/')[1]}").json()["spec"]
    assert {**again, "name": None} == {**spec, "name": None}

    # "Simulate this design": the chair of the study, its fixed parameters under the scenario's own
    page.goto(f"{dashboard.url}/#/study/{study_id}")
    page.get_by_role("button", name="Simulate the suggested compromise").click()
    expect(page.locator("[data-region=simulation] .scenario-run .objectives-table")).to_have_count(1, timeout=LONG)
    page.wait_for_function("() => document.querySelector(\"[data-region=simulation] [data-history='theta']\")?.data?.length === 2",
                           timeout=LONG)
    runs = [s for s in dashboard.http.get("/simulations/").json()["data"] if (s.get("label") or "").startswith(f"study {study_id}")]
    assert len(runs) == 2, runs
    for run in runs:
        assert run["request"]["scenario"]["overrides"] == {"d_zr": 100, "d_zf": 150}, run["request"]
        assert run["request"]["model"] == "pitch"
    page.goto(f"{dashboard.url}/#/simulate/{runs[0]['id']}")  # opened again: the scenario's parameters are said, and kept
    expect(page.locator("[data-region=scenario-overrides]")).to_contain_text("d_zr = 100, d_zf = 150", timeout=LONG)

    # the design sheet's sensitivity: the same chair, in the study's model
    page.goto(f"{dashboard.url}/#/study/{study_id}/design/0")
    expect(page.locator("[data-region=sheet-settings]")).to_contain_text("d_zr = 100 N·s/m", timeout=LONG)
    expect(page.locator("[data-region=sheet-elasticities] tr[data-metric='f1'] td")).to_have_count(len(spec["variables"]), timeout=LONG)
    [evaluation] = dashboard.http.get("/evaluations/").json()["data"][:1]
    assert evaluation["request"]["model"] == "pitch"
    assert evaluation["request"]["scenarios"][0]["overrides"] == {"d_zr": 100, "d_zf": 150}
    expect(page.locator("[data-region=sheet-settings]")).to_contain_text("band 0.5–20 Hz, with d_zf = 150")
    with page.expect_download() as download:
        page.get_by_role("button", name="Export sheet (CSV)").click()
    lines = download.value.path().read_text().splitlines()
    assert "parameter,d_zr,,N s/m,100,100," in lines, lines[:20]  # the study's fixed parameter, with its unit
    assert any(line.startswith("# scenario rough: ") and "with d_zf = 150" in line for line in lines)


def test_a_preset_fills_the_fixed_parameters_and_the_models_help(page, dashboard):
    """The engineering preset (a pitch study with fixed parameters): each of its parameters in a row, the value
    readable beside its parameter, and the help under Model that of the pitch model."""
    preset = dashboard.http.get("/defaults/presets").json()["engineering"]
    models = {m["name"]: m["description"] for m in dashboard.http.get("/defaults/models").json()}
    page.goto(f"{dashboard.url}/#/new")
    page.locator("[data-preset='engineering']").click()
    expect(page.locator("#f-model")).to_have_value(preset["model"])
    expect(page.locator("[data-path='model'] .help")).to_have_text(models[preset["model"]])
    assert preset["parameters"]
    for name, value in preset["parameters"].items():
        field = page.locator(f"#f-parameters-{name}")
        expect(field).to_have_value(str(value) if value != int(value) else str(int(value)))
        assert field.bounding_box()["width"] > 60  # not squeezed out by its select
