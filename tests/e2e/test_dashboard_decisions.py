"""Issue 11 in Chromium against a real API and worker: feasibility marking and the "feasible only" toggle,
the nominal design in every view and in the Tab. 8 table, the per-scenario breakdown and its simulations,
the scenario-set form with presets, comparing two studies.

Studies use constraints on f1 (the metrics today's evaluator computes), small populations and 2 s roads.
"""

import os
import shutil
import time
from pathlib import Path

import pytest
from playwright.sync_api import expect

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"
LONG = 120_000  # ms: a study or a simulation, with the worker's first warm-up
VARIABLES = {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}
TWO_ROADS = [{"kind": "random", "duration": 2.0}, {"kind": "random", "duration": 2.0, "user_mass_kg": 80, "name": "laden"}]


def figure(page, name):
    return page.evaluate("n => document.querySelector(`[data-figure='${n}']`).data", name)


def wait_figure(page, name, timeout=LONG):
    page.wait_for_function("n => document.querySelector(`[data-figure='${n}']`)?.data?.length > 0", arg=name, timeout=timeout)


def finished(dashboard, body):
    """Submit a study through the API and wait for its end; its id and front."""
    job = dashboard.http.post("/optimisations/", json=body)
    assert job.status_code == 202, job.text
    job_id = job.json()["id"]
    for _ in range(600):
        state = dashboard.http.get(f"/optimisations/{job_id}").json()
        if state["status"] in {"succeeded", "failed", "cancelled"}:
            break
        time.sleep(0.2)
    assert state["status"] == "succeeded", state
    return job_id, dashboard.http.get(f"/optimisations/{job_id}/front").json()


@pytest.fixture(scope="module")
def constrained(dashboard):
    """Two roads (empty, laden), f1 max <= 2.2: the front is feasible, the nominal chair (f1 max 2.37) is not."""
    return finished(dashboard, {"name": "constrained", "variables": VARIABLES, "objectives": ["f1", "f2", "f3"],
                                "constraints": ["f1:max<=2.2"], "scenarios": TWO_ROADS, "pop_size": 12, "n_gen": 4})


@pytest.fixture(scope="module")
def infeasible(dashboard):
    """f1 max <= 0.5, which no chair reaches: the front holds the least infeasible designs."""
    return finished(dashboard, {"name": "infeasible", "variables": VARIABLES, "objectives": ["f1", "f2"],
                                "constraints": ["f1:max<=0.5"], "scenarios": TWO_ROADS[:1], "pop_size": 8, "n_gen": 3})


def test_the_nominal_design_in_every_view_and_in_the_table(page, dashboard, constrained):
    job_id, front = constrained
    nominal = front["nominal"]
    assert nominal["feasible"] is False and all(front["feasible"])  # the premise: a feasible front, an infeasible chair
    page.goto(f"{dashboard.url}/#/study/{job_id}")
    for name in ("front3d", "proj-f1-f2", "proj-f1-f3", "proj-f2-f3", "levels", "parcoords"):
        wait_figure(page, name)
    n = len(front["X"])
    proj = figure(page, "proj-f1-f2")
    assert proj[-1]["name"] == "nominal design"
    assert proj[-1]["x"] == pytest.approx([nominal["F"][0]]) and proj[-1]["y"] == pytest.approx([nominal["F"][1]])
    assert proj[-1]["marker"]["symbol"] == "x"
    assert proj[0]["marker"]["symbol"] == ["circle"] * n  # every design on this front is feasible
    d3 = figure(page, "front3d")
    assert d3[-1]["name"] == "nominal design" and d3[-1]["z"] == pytest.approx([nominal["F"][2]]) and d3[-1]["text"] == ["✕"]
    levels = figure(page, "levels")
    assert sum(t["name"] == "nominal design" for t in levels) == 3 + 2  # one per objective and per variable panel
    parcoords = figure(page, "parcoords")[0]
    assert len(parcoords["dimensions"][0]["values"]) == n + 1 and parcoords["line"]["color"][-1] == 0.75
    assert parcoords["dimensions"][0]["values"][-1] == pytest.approx(nominal["X"][0])

    table = page.locator(".tradeoff-table")
    expect(table.locator("th.nominal-col")).to_contain_text("nominal")
    compromise = front["compromise"]["index"]
    f1_row = table.locator("tbody tr").first
    change = 100 * (front["F"][compromise][0] - nominal["F"][0]) / nominal["F"][0]
    expect(f1_row.locator("td").first.locator("[data-change]")).to_have_text(f"{change:.0f} %" if abs(change) >= 10 else f"{change:.1f} %")
    expect(f1_row.locator("td.nominal-col")).to_contain_text(f"{nominal['F'][0]:.4f}"[:5])
    constraint = table.locator("tr[data-constraint='0']")
    expect(constraint.locator("th")).to_contain_text("f1:max ≤ 2.2")
    expect(constraint.locator("td.nominal-col")).to_have_class("num nominal-col violated")
    expect(page.locator("[data-region='feasibility']")).to_contain_text(f"{n} of {n} designs meet the constraints")


def test_infeasible_designs_are_hollow_and_the_feasible_only_toggle_hides_them(page, dashboard, infeasible):
    job_id, front = infeasible
    assert front["feasible_found"] is False and not any(front["feasible"])
    n = len(front["X"])
    page.goto(f"{dashboard.url}/#/study/{job_id}")
    wait_figure(page, "proj-f1-f2")
    designs = figure(page, "proj-f1-f2")[0]
    assert designs["marker"]["symbol"] == ["circle-open"] * n and len(designs["x"]) == n
    assert set(designs["marker"]["color"]) == {"#8a939e"}
    expect(page.locator("[data-region='feasibility']")).to_contain_text("No design meets the constraints")
    expect(page.locator(".tradeoff-table").locator("xpath=..")).to_contain_text("least infeasible")
    page.get_by_label("Feasible designs only").check()
    page.wait_for_function("() => document.querySelector(`[data-figure='proj-f1-f2']`).data[0].x.length === 0")
    assert len(figure(page, "parcoords")[0]["dimensions"][0]["values"]) == 1  # the nominal design's line only
    assert figure(page, "proj-f1-f2")[-1]["name"] == "nominal design"  # the reference stays
    page.get_by_label("Feasible designs only").uncheck()
    page.wait_for_function(f"() => document.querySelector(`[data-figure='proj-f1-f2']`).data[0].x.length === {n}")


def test_per_scenario_table_and_simulating_every_scenario(page, dashboard, constrained):
    job_id, front = constrained
    page.goto(f"{dashboard.url}/#/study/{job_id}")
    wait_figure(page, "proj-f1-f2")
    i = front["compromise"]["index"]
    table = page.locator("[data-region='scenario-breakdown'] table")
    expect(table.locator("thead th[scope='colgroup']")).to_have_text(["paper road", "laden"])
    for metric in ("f1", "f2", "f3", "f1w", "vdv", "f2d", "liftoff_f", "travel_peak"):  # every metric of the catalogue
        row = table.locator(f"tr[data-metric='{metric}']")
        for scenario in ("paper road", "laden"):
            value = front["metrics"][scenario][metric][i]
            shown = float(row.locator(f"td[data-scenario='{scenario}']").inner_text().replace(",", ""))
            assert shown == pytest.approx(value, rel=1e-4, abs=1e-12)
    page.get_by_role("button", name="Simulate the suggested compromise").click()
    runs = page.locator("[data-region='simulation'] .scenario-run")
    expect(runs).to_have_count(2, timeout=LONG)
    for k in range(2):
        expect(runs.nth(k).locator(".objectives-table thead th")).to_have_text(["metric", "nominal design", f"design #{i}"])
    expect(page.locator("[data-region='simulation'] h4")).to_have_text(["Scenario 1: paper road", "Scenario 2: laden"])


def test_comparing_two_studies_overlays_their_fronts_with_common_hypervolumes(page, dashboard, constrained, infeasible):
    (a, front_a), (b, _) = constrained, infeasible
    page.goto(f"{dashboard.url}/#/study/{a}")
    page.get_by_role("link", name="Compare…").click()  # from a study: it comes checked
    expect(page.get_by_label("constrained")).to_be_checked()
    expect(page.locator(".compare-picker + .toolbar + .field-error")).to_have_text("pick 1 or more studies to compare with this one")
    page.get_by_label("constrained").uncheck()
    page.get_by_role("button", name="Compare").click()
    expect(page.locator(".compare-picker + .toolbar + .field-error")).to_have_text("choose 2 to 4 studies (0 chosen)")
    page.get_by_label("constrained").check()
    page.get_by_label("infeasible").check()
    page.get_by_role("button", name="Compare").click()
    page.wait_for_url("**/#/compare?ids=*")
    chosen = page.evaluate("location.hash").split("=", 1)[1].split(",")
    assert sorted(chosen) == sorted([a, b])
    wait_figure(page, "compare-f1-f2")
    expect(page.locator("[data-figure='compare-3d']")).to_have_count(0)  # two objectives in common: no 3-D
    api = dashboard.http.get("/optimisations/compare", params={"ids": ",".join(chosen)}).json()
    assert [o["metric"] for o in api["objectives"]] == ["f1", "f2"]
    traces = figure(page, "compare-f1-f2")
    by_id = {s["id"]: s for s in api["studies"]}
    fronts = [t for t in traces if t["name"] in {"constrained", "infeasible"}]
    assert [len(t["x"]) for t in fronts] == [len(by_id[i]["F"]) for i in chosen]
    hollow = next(t for t in fronts if t["name"] == "infeasible")
    assert set(hollow["marker"]["symbol"]) == {"circle-open"}
    for study in api["studies"]:
        cell = page.locator(f".compare-hv tr[data-study='{study['id']}'] td").first
        if study["hypervolume"] is None:  # the infeasible study: nothing met its constraints
            expect(cell).to_have_text("none: no feasible design")
        else:
            assert float(cell.get_attribute("data-hypervolume")) == pytest.approx(study["hypervolume"])
    header = page.locator(".compare-compromises thead th")
    expect(header).to_have_count(3)
    compromise = front_a["compromise"]
    row = page.locator(".compare-compromises tr[data-quantity='K_s'] td").nth(chosen.index(a))
    assert float(row.inner_text().replace(",", "")) == pytest.approx(compromise["x"]["K_s"], rel=1e-4)
    page.reload()  # the ids are in the URL: the same comparison comes back
    wait_figure(page, "compare-f1-f2")
    expect(page.get_by_label("constrained")).to_be_checked()


def test_scenario_set_form_with_presets_constraints_and_errors_at_the_field(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    scenarios = page.locator("fieldset.scenario")
    expect(scenarios).to_have_count(1)  # the paper's study: one road
    page.locator("[data-preset='engineering']").click()
    expect(scenarios).to_have_count(10)  # the designer's load-case matrix
    expect(page.locator("#f-scenarios-5-user_mass_kg")).to_have_value("80")
    checked = page.evaluate("[...document.querySelectorAll('.objectives-choice tr')].filter(r => r.querySelector('input:checked'))"
                            ".map(r => [r.dataset.metric, r.querySelector('select').value])")
    assert checked == [["f1w", "mean"], ["f2d", "max"], ["travel_rms", "max"]]
    expect(page.locator("fieldset.constraint")).to_have_count(4)
    expect(page.locator("#f-constraints-2-limit")).to_have_value("0.025")
    page.locator("[data-preset='paper']").click()
    expect(scenarios).to_have_count(1)
    expect(page.locator("fieldset.constraint")).to_have_count(0)
    expect(page.locator("#f-scenarios-0-duration")).to_have_value("5")

    # a second scenario: a 10 cm curb with an 80 kg user; the road's fields leave, the curb's come
    page.get_by_role("button", name="Add a scenario").click()
    expect(scenarios).to_have_count(2)
    page.locator("#f-scenarios-1-kind").select_option("curb")
    expect(page.locator("#f-scenarios-1-curb_height")).to_be_visible()
    expect(page.locator("#f-scenarios-1-road_seed")).to_be_hidden()
    page.locator("#f-scenarios-1-curb_height").fill("0.1")
    page.locator("#f-scenarios-1-user_mass_kg").fill("80")
    page.locator("#f-scenarios-1-duration").fill("1")
    page.locator("#f-scenarios-0-duration").fill("1")
    page.locator("#f-scenarios-1-speed_kmh").fill("61")
    page.locator("#f-scenarios-1-speed_kmh").dispatch_event("change")
    expect(page.locator("#err-scenarios-1-speed_kmh")).to_have_text("must be ≤ 60")
    page.locator("#f-scenarios-1-speed_kmh").fill("6")
    # remove and add again: the rows keep their values and their paths
    page.get_by_role("button", name="Add a scenario").click()
    page.get_by_role("button", name="remove scenario 3").click()
    expect(page.locator("#f-scenarios-1-curb_height")).to_have_value("0.1")

    page.locator("tr[data-metric='f3'] input[type=checkbox]").uncheck()
    page.locator("tr[data-metric='f2'] select").select_option("max")
    page.get_by_role("button", name="Add a constraint").click()
    page.locator("#f-constraints-0-limit").fill("3")
    for name in ("m_s", "m_c", "m_ft", "m_rt", "N_s", "c_zf", "c_zr"):
        page.locator(f"#f-variables-{name}-use").uncheck()
    page.locator("#f-pop_size").fill("8")
    page.locator("#f-n_gen").fill("2")
    # names must be unique: only the API judges it, and its 422 lands at the second scenario's name
    page.locator("#f-scenarios-0-name").fill("same")
    page.locator("#f-scenarios-1-name").fill("same")
    page.get_by_role("button", name="Start study").click()
    expect(page.locator("#err-scenarios-1-name")).to_have_text("scenario 1 has this name already: names must be unique")
    page.locator("#f-scenarios-1-name").fill("kerb, laden")
    page.get_by_role("button", name="Start study").click()
    page.wait_for_url("**/#/study/*")
    job_id = page.evaluate("location.hash").rsplit("/", 1)[1]
    spec = dashboard.http.get(f"/optimisations/{job_id}").json()["spec"]
    assert [(s["kind"], s["user_mass_kg"], s["name"]) for s in spec["scenarios"]] == [
        ("random", 0.0, "same"), ("curb", 80.0, "kerb, laden")]
    assert spec["scenarios"][1]["curb_height"] == 0.1 and spec["scenarios"][1]["speed_kmh"] == 6
    assert spec["objectives"] == [{"metric": "f1", "aggregate": "mean"}, {"metric": "f2", "aggregate": "max"}]
    assert spec["constraints"] == [{"metric": "f1", "aggregate": "max", "op": "<=", "limit": 3.0}]
    assert list(spec["variables"]) == ["K_s"] and spec["model"] == "paper"
    assert "parameters" not in spec  # the paper preset cleared the engineering preset's fixed parameters


ENGINEERING_LIKE = {  # an engineer's study of the paper model, on 3 s roads, at 60 x 25
    "variables": {"m_s": [46, 80], "K_s": [10_000, 20_000], "N_s": [1_000, 2_500], "c_zf": [90_000, 100_000]},
    "objectives": ["f1w:mean", "f2d:max", "travel_rms:max"],
    "constraints": ["liftoff_f:max<=0.02", "liftoff_r:max<=0.02", "travel_peak:max<=0.025"],
    "scenarios": [{"kind": "random", "duration": 3.0, "name": "road, empty"},
                  {"kind": "random", "duration": 3.0, "user_mass_kg": 80, "name": "road, 80 kg"}],
    "pop_size": 60, "n_gen": 25,
}


def test_readme_screenshots_of_a_constrained_study_and_a_comparison(page, dashboard):
    """docs/study-constraints.png and docs/compare.png (written when missing or UPDATE_DOCS_SCREENSHOT=1)."""
    paper_road, _ = finished(dashboard, ENGINEERING_LIKE | {"name": "engineering, paper road"})
    class_c, _ = finished(dashboard, ENGINEERING_LIKE | {"name": "engineering, ISO class C road", "scenarios": [
        s | {"road_class": "C"} if s["kind"] == "random" else s for s in ENGINEERING_LIKE["scenarios"]]})
    page.goto(f"{dashboard.url}/#/study/{class_c}")  # the nominal chair's front tyre lifts off on class C: infeasible
    for name in ("front3d", "levels", "parcoords"):
        wait_figure(page, name)
    expect(page.locator(".tradeoff-table th.nominal-col")).to_be_visible()
    page.wait_for_timeout(500)
    study_png = shoot(page, "study-constraints.png")
    page.goto(f"{dashboard.url}/#/compare?ids={paper_road},{class_c}")
    wait_figure(page, "compare-3d")
    wait_figure(page, "compare-f1w-f2d")
    page.wait_for_timeout(500)
    compare_png = shoot(page, "compare.png")
    if os.environ.get("UPDATE_DOCS_SCREENSHOT") == "1" or not (DOCS / "compare.png").exists():
        shutil.copy(study_png, DOCS / "study-constraints.png")
        shutil.copy(compare_png, DOCS / "compare.png")


def shoot(page, name):
    artifacts = REPO / "test-artifacts"
    artifacts.mkdir(exist_ok=True)
    page.screenshot(path=artifacts / name, full_page=True)
    return artifacts / name
