"""Issue 20's robustness view in Chromium against a real API and worker: the chosen design and the nominal chair
evaluated on a matrix the user picks, each metric's spread side by side, the sensitivity chart, a 422 at its field."""

import time

from playwright.sync_api import expect

from tests.e2e.conftest import LAPTOP

LONG = 120_000


def test_the_chosen_designs_robustness_and_sensitivity(page, dashboard):
    body = {"variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}, "pop_size": 6, "n_gen": 1,
            "scenarios": [{"kind": "random", "duration": 1.0}]}
    study_id = finished_study(dashboard, body)
    page.goto(f"{dashboard.url}/#/study/{study_id}")
    form = page.locator("form[aria-label='Robustness']")
    page.fill("#f-matrix-speeds_kmh", "-3")  # the API refuses it, at its field
    page.fill("#f-matrix-road_seeds", "1, 2")
    page.fill("#f-matrix-road_classes", "B, C")
    page.fill("#f-matrix-user_masses_kg", "0")
    page.fill("#f-matrix-curb_heights", "0.05")
    form.get_by_role("button", name="Evaluate robustness").click()
    expect(page.locator("#err-matrix-speeds_kmh")).not_to_be_empty(timeout=LONG)
    page.fill("#f-matrix-speeds_kmh", "4, 8")
    form.get_by_role("button", name="Evaluate robustness").click()
    row = page.locator("[data-region=robustness] tr[data-metric='f1'] td")
    expect(row).to_have_count(2, timeout=LONG)
    nominal, chosen = row.all_inner_texts()
    assert "±" in nominal and "±" in chosen and nominal != chosen
    page.wait_for_function("() => document.querySelector(\"[data-figure='sensitivity']\")?.data?.length === 3", timeout=LONG)
    bars = page.evaluate("document.querySelector(\"[data-figure='sensitivity']\").data")
    assert [b["name"] for b in bars] == ["f1", "f2", "f3"] and all(b["x"] == ["K_s", "N_s"] for b in bars)
    assert all(isinstance(y, float) for b in bars for y in b["y"])


def test_the_robustness_matrix_is_kept_in_the_url(page, dashboard, browser):
    """The matrix evaluated goes into the URL, and the same link in a fresh browser fills the form and shows the
    same evaluation, reused (no new job)."""
    body = {"variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}, "pop_size": 6, "n_gen": 1,
            "scenarios": [{"kind": "curb", "duration": 1.0}]}
    study_id = finished_study(dashboard, body)
    before = dashboard.http.get("/evaluations/").json()["count"]
    page.goto(f"{dashboard.url}/#/study/{study_id}?design=0")
    page.fill("#f-matrix-road_seeds", "1")
    page.fill("#f-matrix-road_classes", "C")
    page.fill("#f-matrix-speeds_kmh", "4")
    page.fill("#f-matrix-user_masses_kg", "80")
    page.fill("#f-matrix-curb_heights", "")
    page.locator("form[aria-label='Robustness']").get_by_role("button", name="Evaluate robustness").click()
    row = page.locator("[data-region=robustness] tr[data-metric='travel_rms'] td")
    expect(row).to_have_count(2, timeout=LONG)
    page.wait_for_function("() => location.hash.includes('matrix=')")
    url = page.url
    assert "design=0" in url and "matrix=seeds:1;classes:C;speeds:4;masses:80;curbs:" in url, url
    [evaluation] = dashboard.http.get("/evaluations/").json()["data"][:1]
    assert len(evaluation["result"]["scenarios"]) == 1
    design = front_design(dashboard, study_id, 0)
    assert evaluation["request"]["designs"] == [{}, design]

    context = browser.new_context(viewport=LAPTOP)
    other = context.new_page()
    other.goto(url)
    expect(other.locator("#f-matrix-road_classes")).to_have_value("C", timeout=LONG)  # a fresh browser, under load
    expect(other.locator("#f-matrix-curb_heights")).to_have_value("")
    shown = other.locator("[data-region=robustness] tr[data-metric='travel_rms'] td")
    expect(shown).to_have_count(2, timeout=LONG)
    assert shown.all_inner_texts() == row.all_inner_texts()
    context.close()
    assert dashboard.http.get("/evaluations/").json()["count"] == before + 1  # the link's evaluation was reused


def finished_study(dashboard, body) -> str:
    """The id of the study of `body`, once it has ended."""
    study_id = dashboard.http.post("/optimisations/", json=body).json()["id"]
    for _ in range(900):
        if dashboard.http.get(f"/optimisations/{study_id}").json()["status"] in {"succeeded", "failed"}:
            break
        time.sleep(0.2)
    return study_id


def front_design(dashboard, study_id, k):
    front = dashboard.http.get(f"/optimisations/{study_id}/front").json()
    return dict(sorted(zip(front["variables"], front["X"][k])))


def test_a_pitch_studys_robustness_runs_in_the_pitch_model(page, dashboard):
    """A pitch study's chosen design and nominal chair are evaluated in the pitch model (they pitch), with the
    study's fixed parameters in both."""
    body = {"model": "pitch", "variables": {"K_s": [10_000, 20_000], "k_s": [0.2, 0.4]}, "pop_size": 6, "n_gen": 1,
            "parameters": {"d_zf": 150.0}, "objectives": ["f1", "pitch_acc_rms"],
            "scenarios": [{"kind": "curb", "duration": 1.0}]}
    study_id = finished_study(dashboard, body)
    page.goto(f"{dashboard.url}/#/study/{study_id}?design=0")
    expect(page.locator("[data-region=robustness-panel] h3")).to_contain_text("pitch model", timeout=LONG)
    page.fill("#f-matrix-road_seeds", "1")
    page.fill("#f-matrix-road_classes", "C")
    page.fill("#f-matrix-speeds_kmh", "4")
    page.fill("#f-matrix-user_masses_kg", "80")
    page.fill("#f-matrix-curb_heights", "0.05")
    page.locator("form[aria-label='Robustness']").get_by_role("button", name="Evaluate robustness").click()
    expect(page.locator("[data-region=robustness] tr[data-metric='pitch_acc_rms'] td")).to_have_count(2, timeout=LONG)
    [evaluation] = dashboard.http.get("/evaluations/").json()["data"][:1]
    assert evaluation["request"]["model"] == "pitch"
    assert evaluation["request"]["designs"] == [{"d_zf": 150.0}, {"d_zf": 150.0} | front_design(dashboard, study_id, 0)]
    assert all(v > 0 for v in evaluation["result"]["summary"]["pitch_acc_rms"]["mean"])  # both chairs pitch


def test_the_matrix_runs_the_studys_band_by_default(page, dashboard):
    """A study of roads in 0.5-20 Hz: the matrix's band field starts at the study's band (the command line's
    review does the same), goes to the API and into the URL, and a band the API refuses is marked at its field."""
    body = {"variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}, "pop_size": 6, "n_gen": 1,
            "scenarios": [{"kind": "random", "duration": 1.0, "band_hz": [0.5, 20]}]}
    study_id = finished_study(dashboard, body)
    page.goto(f"{dashboard.url}/#/study/{study_id}?design=0")
    band = page.locator("#f-matrix-band_hz")
    expect(band).to_have_value("0.5, 20", timeout=LONG)
    for field, value in (("road_seeds", "1"), ("road_classes", "C"), ("speeds_kmh", "4"), ("user_masses_kg", "0"),
                         ("curb_heights", "")):
        page.fill(f"#f-matrix-{field}", value)
    form = page.locator("form[aria-label='Robustness']")
    band.fill("20, 0.5")
    form.get_by_role("button", name="Evaluate robustness").click()
    expect(page.locator("#err-matrix-band_hz")).to_contain_text("low < high", timeout=LONG)
    band.fill("0.5, 20")
    form.get_by_role("button", name="Evaluate robustness").click()
    expect(page.locator("[data-region=robustness] tr[data-metric='f1'] td")).to_have_count(2, timeout=LONG)
    [evaluation] = dashboard.http.get("/evaluations/").json()["data"][:1]
    assert evaluation["request"]["matrix"]["band_hz"] == [0.5, 20.0]
    page.wait_for_function("() => location.hash.includes('band:0.5,20')")
    band.fill("")  # the paper's band: no band_hz sent
    form.get_by_role("button", name="Evaluate robustness").click()
    page.wait_for_function("() => location.hash.includes('band:;') || location.hash.endsWith('band:')", timeout=LONG)
    [evaluation] = dashboard.http.get("/evaluations/").json()["data"][:1]
    assert evaluation["request"]["matrix"]["band_hz"] is None
