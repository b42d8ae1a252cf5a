"""Issue 20's designer's study in Chromium against a real API and worker: two named load cases, constraints that
name their scenario, and the chosen design's sheet (#/study/ID/design/K: variables, objectives, constraints with
the scenario that breaks them, every metric per scenario, the sensitivity from the evaluation job, the settings;
CSV and JSON exports; the same sheet from its URL in a fresh browser, its evaluation reused)."""

import csv
import io
import json
import os
import shutil
import time

import pytest
from playwright.sync_api import expect

from tests.e2e.conftest import ARTIFACTS, LAPTOP, REPO

DOCS = REPO / "docs"

LONG = 120_000  # ms: a study or an evaluation, with the worker's first warm-up under load
# Two load cases of one road, each constraint in one of them: the nominal chair (K_s 10 kN/m) shakes the empty chair
# more than f1 <= 2.5 allows (2.81 m/s^2), so it breaks the first in "empty"; the front's designs meet both.
STUDY = {
    "name": "designer's chair", "variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}, "pop_size": 10, "n_gen": 3,
    "scenarios": [{"kind": "random", "duration": 1.0, "name": "empty"},
                  {"kind": "random", "duration": 1.0, "user_mass_kg": 80, "name": "laden"}],
    "constraints": [{"metric": "f1", "aggregate": "max", "op": "<=", "limit": 2.5, "scenarios": ["empty"]},
                    {"metric": "travel_peak", "aggregate": "max", "op": "<=", "limit": 0.006, "scenarios": ["laden"]}],
}


def finished(dashboard, kind, body):
    """Submit a job through the API and wait for its end; its final state."""
    job = dashboard.http.post(f"/{kind}/", json=body)
    assert job.status_code in (200, 202), job.text
    for _ in range(900):
        state = dashboard.http.get(f"/{kind}/{job.json()['id']}").json()
        if state["status"] in {"succeeded", "failed", "cancelled"}:
            break
        time.sleep(0.2)
    assert state["status"] == "succeeded", state
    return state


@pytest.fixture(scope="module")
def study(dashboard):
    """The finished designer's study and its front."""
    job = finished(dashboard, "optimisations", STUDY)
    return job, dashboard.http.get(f"/optimisations/{job['id']}/front").json()


def number(text):
    return float(text.replace(",", ""))


def test_the_chosen_designs_sheet(page, dashboard, study, browser, tmp_path):
    job, front = study
    k = front["compromise"]["index"]
    assert front["nominal"]["G"][0] > 0 and front["nominal"]["G_scenario"][0] == "empty"
    page.goto(f"{dashboard.url}/#/study/{job['id']}?design={k}")
    page.locator("[data-region=sheet-link]").click()
    page.wait_for_url(f"**/#/study/{job['id']}/design/{k}")
    expect(page.locator("h1")).to_contain_text(f"Design #{k} of designer's chair")

    for j, name in enumerate(front["variables"]):  # variables against the nominal chair
        cells = page.locator(f"[data-region=sheet-variables] tr[data-name='{name}'] td").all_inner_texts()
        assert number(cells[0]) == pytest.approx(front["X"][k][j], rel=1e-4)
        assert number(cells[1]) == pytest.approx(front["nominal"]["X"][j], rel=1e-4)
        assert cells[2].endswith("%")
    for j, c in enumerate(front["constraints"]):  # G, and the scenario of largest G: the one it names
        row = page.locator(f"[data-region=sheet-constraints] tr[data-constraint='{j}']")
        expect(row).to_have_attribute("data-met", "yes")  # NSGA-II's front: feasible designs only, when there are any
        expect(row).to_have_attribute("data-scenario", c["scenarios"][0])
        assert number(row.locator("td").nth(1).inner_text()) == pytest.approx(front["G"][k][j], rel=1e-3)
    nominal = page.locator("[data-region=sheet-constraints] tr[data-constraint='0'] td").nth(5)
    expect(nominal).to_have_text("broken in empty")
    expect(nominal).to_have_class("muted violated")
    cell = page.locator("[data-region=scenario-breakdown] tr[data-metric='f1'] td[data-scenario='laden']")
    assert number(cell.inner_text()) == pytest.approx(front["metrics"]["laden"]["f1"][k], rel=1e-4)

    # the sensitivity: the evaluation job on the study's scenarios, each with its user on board
    elasticities = page.locator("[data-region=sheet-elasticities] tr[data-metric='f1'] td")
    expect(elasticities).to_have_count(2, timeout=LONG)
    [evaluation] = dashboard.http.get("/evaluations/").json()["data"]
    assert evaluation["label"] == f"study {job['id']}, design #{k}, sensitivity"
    assert [s["user_mass_kg"] for s in evaluation["request"]["scenarios"]] == [0, 80]
    result = evaluation["result"]
    for scenario in ("empty", "laden"):  # the same design in the same scenarios as the study's evaluator
        assert result["metrics"][scenario]["f1"][0] == pytest.approx(front["metrics"][scenario]["f1"][k], rel=1e-9)
    mean = result["sensitivity"]["elasticity"][0]["mean"]["f1"]
    assert [number(t) for t in elasticities.all_inner_texts()] == pytest.approx([mean["K_s"], mean["N_s"]], rel=2e-3, abs=1e-3)
    page.wait_for_function("() => document.querySelector(\"[data-figure='sheet-sensitivity']\")?.data?.length === 3")
    expect(page.locator("[data-region=sheet-settings]")).to_contain_text("f1:max ≤ 2.5 @empty")

    with page.expect_download() as download:
        page.get_by_role("button", name="Export sheet (CSV)").click()
    assert download.value.suggested_filename == f"design-{k}-designer-s-chair.csv"
    text = download.value.path().read_text()
    about = [line for line in text.splitlines() if line.startswith("# ")]
    assert json.loads(next(line for line in about if line.startswith("# spec: "))[8:]) == job["spec"]
    rows = list(csv.DictReader(io.StringIO("\n".join(line for line in text.splitlines() if not line.startswith("#")))))
    by = {(r["section"], r["name"], r["scenario"]): r for r in rows}
    assert float(by["variable", "K_s", ""]["design"]) == front["X"][k][0] and by["variable", "K_s", ""]["unit"] == "N/m"
    assert float(by["G", "travel_peak:max ≤ 0.006 @laden", "laden"]["design"]) == front["G"][k][1]
    assert float(by["G", "f1:max ≤ 2.5 @empty", "empty"]["nominal"]) == front["nominal"]["G"][0]
    assert float(by["metric", "f3", "empty"]["nominal"]) == front["nominal"]["metrics"]["empty"]["f3"]
    assert float(by["elasticity", "d ln f1 / d ln K_s", "mean"]["design"]) == mean["K_s"]
    with page.expect_download() as download:
        page.get_by_role("button", name="Export sheet (JSON)").click()
    sheet = json.loads(download.value.path().read_text())
    assert sheet["design"] == {"index": k, "feasible": True, "compromise": True,
                               "best_for": [o for o, d in front["best"].items() if d["index"] == k]}
    assert sheet["constraints"][1]["G"] == front["G"][k][1] and sheet["sensitivity"]["flat_directions"] == result["flat_directions"][0]

    # the URL is the sheet: a fresh browser shows it, and its sensitivity is the evaluation that ran
    context = browser.new_context(viewport=LAPTOP)
    other = context.new_page()
    other.goto(f"{dashboard.url}/#/study/{job['id']}/design/{k}")
    expect(other.locator("[data-region=sheet-elasticities] tr[data-metric='f1'] td")).to_have_count(2, timeout=LONG)
    context.close()
    assert dashboard.http.get("/evaluations/").json()["count"] == 1


def test_a_sheet_of_no_such_design(page, dashboard, study):
    job, front = study
    page.goto(f"{dashboard.url}/#/study/{job['id']}/design/{len(front['X'])}")
    expect(page.locator("main")).to_contain_text(f"has {len(front['X'])} designs")


def test_the_sheet_on_a_phone_scrolls_no_sideways(page, dashboard, study):
    """At 390 px the sheet's wide tables scroll in their panels, and its settings (the study's id) wrap."""
    job, front = study
    page.set_viewport_size({"width": 390, "height": 844})
    page.goto(f"{dashboard.url}/#/study/{job['id']}/design/{front['compromise']['index']}")
    page.wait_for_function("() => document.querySelector(\"[data-figure='sheet-sensitivity']\")?.data?.length === 3", timeout=LONG)
    assert page.evaluate("document.documentElement.scrollWidth") <= 390


def test_every_value_that_breaks_a_constraint_is_marked_with_its_scenario(page, dashboard, study):
    """The study page: the compromise table's G says where it is broken, and the per-scenario table marks each
    value beyond a (max) constraint in the scenarios that constraint names, and no other."""
    job, front = study
    k = front["compromise"]["index"]
    page.goto(f"{dashboard.url}/#/study/{job['id']}?design={k}")
    nominal_g = page.locator(".tradeoff-table tr[data-constraint='0'] td.nominal-col")
    expect(nominal_g).to_have_class("num nominal-col violated", timeout=LONG)  # the front's first draw, under load
    expect(nominal_g).to_have_attribute("data-scenario", "empty")
    expect(nominal_g).to_contain_text("in empty")
    table = page.locator("[data-region=scenario-breakdown]")
    expect(table).to_contain_text("Red: the value alone breaks a constraint")
    marked = 0
    for c in front["constraints"]:
        for scenario in ("empty", "laden"):
            value = front["nominal"]["metrics"][scenario][c["metric"]]
            broken = scenario in c["scenarios"] and value > c["limit"]
            cell = table.locator(f"tr[data-metric='{c['metric']}'] td[data-nominal='{scenario}']")
            assert ("violated" in cell.get_attribute("class")) == broken, (c, scenario, value)
            if broken:
                marked += 1
                expect(cell).to_have_attribute("data-breaks", f"{c['metric']}:max ≤ {c['limit']:g} @{scenario}")
            design = table.locator(f"tr[data-metric='{c['metric']}'] td[data-scenario='{scenario}']")
            assert "violated" not in design.get_attribute("class")  # the front's designs meet both
    assert marked >= 1  # f1 of the empty chair


# The README's pictures of a designer's study (docs/dashboard.md): three variables, three objectives, a
# constraint in each load case, on 2 s roads at 24 x 8; the nominal chair's f1 in "empty" (2.37) breaks the first.
SHOWCASE = STUDY | {
    "name": "designer's chair, two load cases", "pop_size": 24, "n_gen": 8,
    "constraints": [STUDY["constraints"][0] | {"limit": 2.2}, STUDY["constraints"][1]],
    "variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500], "c_zf": [90_000, 100_000]},
    "objectives": ["f1w:mean", "f2d:max", "travel_rms:max"],
    "scenarios": [s | {"duration": 2.0} for s in STUDY["scenarios"]],
}


def test_readme_screenshots_of_a_designers_study_its_sheet_and_robustness(page, dashboard):
    """docs/designer-study.png, docs/design-sheet.png and docs/robustness.png (written when missing or
    UPDATE_DOCS_SCREENSHOT=1): the per-scenario table with the nominal's broken constraint marked, the sheet, and
    the robustness panel after an evaluation."""
    job = finished(dashboard, "optimisations", SHOWCASE)
    front = dashboard.http.get(f"/optimisations/{job['id']}/front").json()
    k = front["compromise"]["index"]
    page.goto(f"{dashboard.url}/#/study/{job['id']}?design={k}")
    decision = page.locator("section[aria-labelledby=decision-title]")
    expect(decision.locator("[data-region=scenario-breakdown] td.violated").first).to_be_visible(timeout=LONG)
    page.wait_for_timeout(300)
    shots = {"designer-study.png": shoot(decision, "designer-study.png")}
    page.goto(f"{dashboard.url}/#/study/{job['id']}/design/{k}")
    page.wait_for_function("() => document.querySelector(\"[data-figure='sheet-sensitivity']\")?.data?.length === 3", timeout=LONG)
    page.fill("#f-matrix-road_seeds", "1, 2, 3")
    page.fill("#f-matrix-curb_heights", "0.05")
    page.get_by_role("button", name="Evaluate robustness").click()
    page.wait_for_function("() => document.querySelector(\"[data-figure='sensitivity']\")?.data?.length === 3", timeout=LONG)
    page.wait_for_timeout(500)
    robustness = page.locator("section[aria-labelledby=sheet-robustness]")
    expect(robustness.locator("h2, h3")).to_have_count(1)  # the sheet's heading, not the panel's too
    expect(robustness.locator("h2")).to_contain_text("model's batched kernel")
    shots["robustness.png"] = shoot(robustness, "robustness.png")
    page.evaluate("document.querySelector('section[aria-labelledby=sheet-robustness]').hidden = true")
    shots["design-sheet.png"] = shoot(page, "design-sheet.png", full_page=True)
    if os.environ.get("UPDATE_DOCS_SCREENSHOT") == "1" or not (DOCS / "design-sheet.png").exists():
        for name, path in shots.items():
            shutil.copy(path, DOCS / name)


def shoot(target, name, **options):
    """A screenshot of a page or an element into test-artifacts/."""
    ARTIFACTS.mkdir(exist_ok=True)
    target.screenshot(path=ARTIFACTS / name, **options)
    return ARTIFACTS / name
