"""Issue 20's defects in Chromium against a real API and worker: every metric in the simulation table, the
user's mass on the Simulate page, units beside constraint limits, a study with no feasible design said as
such, reused simulations, the minor ones, and the layouts at 1366, 1024 and 390 px.
"""

import json
import re
import time
from pathlib import Path

import pytest
from playwright.sync_api import expect

from wheelchair.presets import ENGINEERING

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"
LONG = 120_000  # ms: a study or a simulation, with the worker's first warm-up under load
VARIABLES = {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}
ROAD = {"kind": "random", "duration": 2.0}


def finished(dashboard, kind, body):
    """Submit a job through the API and wait for its end; its final state."""
    job = dashboard.http.post(f"/{kind}/", json=body)
    assert job.status_code in (200, 202), job.text
    job_id = job.json()["id"]
    for _ in range(900):
        state = dashboard.http.get(f"/{kind}/{job_id}").json()
        if state["status"] in {"succeeded", "failed", "cancelled"}:
            break
        time.sleep(0.2)
    assert state["status"] == "succeeded", state
    return state


def figure(page, name):
    return page.evaluate("n => document.querySelector(`[data-figure='${n}']`).data", name)


def wait_figure(page, name, timeout=LONG):
    page.wait_for_function("n => document.querySelector(`[data-figure='${n}']`)?.data?.length > 0", arg=name, timeout=timeout)


@pytest.fixture(scope="module")
def laden_run(dashboard):
    """One finished simulation of a road with 80 kg on board and one parameter changed."""
    return finished(dashboard, "simulations", {"scenario": {**ROAD, "user_mass_kg": 80}, "overrides": {"K_s": 15000},
                                               "label": "issue 20, laden"})


def test_the_simulation_table_shows_every_metric(page, dashboard, laden_run):
    page.goto(f"{dashboard.url}/#/simulate/{laden_run['id']}")
    table = page.locator("[data-region=simulation] .objectives-table")
    expect(table).to_be_visible(timeout=LONG)
    metrics = laden_run["summary"]["metrics"]
    for name in ("f1", "f2d", "travel_rms", "travel_peak", "liftoff_f", "vdv", "sag"):  # not only f1, f2, f3, f1w
        cell = table.locator(f"tr[data-metric='{name}'] td")
        shown = cell.inner_text().replace(",", "")
        assert shown != "–" and float(shown) == pytest.approx(metrics[name], rel=1e-3, abs=1e-9), name


def test_the_simulate_page_keeps_the_users_mass(page, dashboard, laden_run):
    page.goto(f"{dashboard.url}/#/simulate/{laden_run['id']}")
    mass = page.get_by_label("User's mass on board (kg)")
    expect(mass).to_have_value("80")  # prefilled from the run's scenario
    expect(page.locator("#f-user_mass")).not_to_be_checked()  # the paper's user is another thing
    page.get_by_role("button", name="Run simulation").click()  # the same request again: the same run
    expect(page.locator(".status-line")).to_contain_text("not run twice")
    assert page.url.endswith(laden_run["id"])
    page.fill("#f-overrides-K_s", "16000")  # another design, the same user on board
    page.get_by_role("button", name="Run simulation").click()
    page.wait_for_function("id => location.hash.startsWith('#/simulate/') && !location.hash.endsWith(id)", arg=laden_run["id"])
    rerun = dashboard.http.get(f"/simulations/{page.url.rsplit('/', 1)[1]}").json()
    assert rerun["request"]["scenario"]["user_mass_kg"] == 80  # not an empty chair
    assert rerun["request"]["overrides"] == {"K_s": 16000}

    page.goto(f"{dashboard.url}/#/simulate")
    page.get_by_label("User's mass on board (kg)").fill("300")
    page.get_by_role("button", name="Run simulation").click()
    expect(page.locator("#err-scenario-user_mass_kg")).to_contain_text("≤ 250")  # the schema's limit, inline


def test_constraint_limits_show_their_unit(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.locator("[data-preset=engineering]").click()
    limits = page.locator("fieldset.constraint [data-path$='.limit']")
    expect(limits).to_have_count(4)
    expect(limits.nth(0).locator("label")).to_have_text("Limit (fraction of the run)")  # liftoff_f
    expect(limits.nth(0).locator(".help").first).to_contain_text("0.02 = 2 %")
    expect(limits.nth(2).locator("label")).to_have_text("Limit (m)")  # travel_peak
    limits.nth(2).locator("input").fill("25")  # meaning mm
    expect(limits.nth(2).locator("[data-warning]")).to_contain_text("25 mm = 0.025")
    page.select_option("#f-constraints-2-metric", "f1w")
    expect(limits.nth(2).locator("label")).to_have_text("Limit (m/s²)")
    expect(limits.nth(2).locator("[data-warning]")).to_be_hidden()


def test_no_stale_help_under_objectives(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    help_text = page.locator("fieldset[data-path=objectives] .help")
    expect(help_text).to_contain_text("every metric")
    expect(help_text).not_to_contain_text("only f₁, f₂, f₃")


CLASS_D = [{"kind": "random", "road_class": "D", "duration": 2.0},
           {"kind": "random", "road_class": "D", "duration": 2.0, "user_mass_kg": 80}]
CAPS = [{"metric": "liftoff_f", "aggregate": "max", "op": "<=", "limit": 0.02},
        {"metric": "travel_peak", "aggregate": "max", "op": "<=", "limit": 0.025}]


@pytest.fixture(scope="module")
def no_feasible(dashboard):
    """A class D road with the engineering preset's caps: no chair keeps its front tyre down 98 % of the run."""
    job = finished(dashboard, "optimisations", {
        "name": "class D", "variables": VARIABLES, "objectives": ["f1w", "f2d:max", "travel_rms:max"],
        "constraints": CAPS, "scenarios": CLASS_D, "pop_size": 8, "n_gen": 3})
    front = dashboard.http.get(f"/optimisations/{job['id']}/front").json()
    assert front["feasible_found"] is False and job["hypervolume"] == 0  # the premise
    return job, front


def test_a_study_with_no_feasible_design_says_so(page, dashboard, no_feasible):
    job, front = no_feasible
    page.goto(f"{dashboard.url}/#/jobs")
    row = page.locator(f"tr[data-job='{job['id']}']")
    expect(row.locator("[data-status]")).to_have_text("succeeded")
    expect(row.locator("[data-feasibility=none]")).to_have_text("no feasible design")
    expect(row.locator("td").nth(5)).to_have_text("none feasible")  # not "0 m/s²·N·m"

    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    wait_figure(page, "levels")
    expect(page.locator("h1 [data-feasibility=none]")).to_have_text("no feasible design")
    expect(page.locator("[data-field=hypervolume]")).to_have_text("none: no feasible design")
    assert "no feasible design" in page.evaluate("document.querySelector(`[data-figure='hypervolume']`).layout.annotations[0].text")
    report = page.locator("[data-region=infeasible-report]")
    expect(report).to_contain_text("No design met the constraints")
    liftoff = report.locator("tr[data-constraint='0']")
    expect(liftoff).to_have_attribute("data-broken", "yes")
    i = int(report.locator("thead th").nth(1).inner_text().removeprefix("design #"))
    excess = front["G"][i][0]
    assert excess > 0
    expect(liftoff.locator("td").nth(1)).to_contain_text(f"{100 * excess:.3g} % of the run")  # by how much
    worst = [s["name"] for s in front["scenarios"] if front["metrics"][s["name"]]["liftoff_f"][i] > 0.02]
    for name in worst:  # and where
        expect(liftoff.locator("td").nth(2)).to_contain_text(f"{name}:")
    expect(page.locator(".tradeoff-table thead")).to_contain_text("least infeasible compromise")
    c = front["compromise"]["index"]  # the per-scenario table marks each value beyond a max constraint
    for scenario in (s["name"] for s in front["scenarios"]):
        cell = page.locator(f"[data-region=scenario-breakdown] tr[data-metric=liftoff_f] td[data-scenario='{scenario}']")
        beyond = front["metrics"][scenario]["liftoff_f"][c] > 0.02
        assert ("violated" in cell.get_attribute("class")) == beyond, scenario

    levels = page.evaluate("document.querySelector(`[data-figure='levels']`).layout.yaxis.range")
    assert levels[1] > 0.5  # a one-design front: 0 to about 1, not 0 to 1e-12 ("0.5p / 1p")
    best = figure(page, "proj-f1w-f2d")[1]
    assert len(best["text"]) == len(set(best["customdata"]))  # one label per design, none over another

    page.get_by_label("Feasible designs only").check()
    page.wait_for_function("() => document.querySelector(`[data-figure='proj-f1w-f2d']`).data[0].x.length === 0")
    traces = figure(page, "proj-f1w-f2d")
    assert [len(t["x"]) for t in traces[:3]] == [0, 0, 0]  # designs, best, compromise: no infeasible marker
    assert traces[-1]["name"] == "nominal design"
    assert "feasible=1" in page.evaluate("location.hash")
    page.reload()
    wait_figure(page, "proj-f1w-f2d")
    expect(page.get_by_label("Feasible designs only")).to_be_checked()
    assert len(figure(page, "proj-f1w-f2d")[0]["x"]) == 0


def test_compare_gives_no_hypervolume_to_a_study_without_a_feasible_design(page, dashboard, no_feasible):
    job, _ = no_feasible
    other = finished(dashboard, "optimisations", {
        "name": "class D, no caps", "variables": VARIABLES, "objectives": ["f1w", "f2d:max"], "scenarios": CLASS_D[:1],
        "pop_size": 8, "n_gen": 3})
    page.goto(f"{dashboard.url}/#/compare?ids={job['id']},{other['id']}")
    expect(page.locator(f".compare-hv tr[data-study='{job['id']}'] td").first).to_have_text("none: no feasible design")
    cell = page.locator(f".compare-hv tr[data-study='{other['id']}'] td").first
    api = dashboard.http.get("/optimisations/compare", params={"ids": f"{job['id']},{other['id']}"}).json()
    assert api["studies"][0]["hypervolume"] is None
    assert float(cell.get_attribute("data-hypervolume")) == pytest.approx(api["studies"][1]["hypervolume"])


def test_minor_defects(page, dashboard, laden_run):
    page.goto(f"{dashboard.url}/#/new?from={'0' * 32}")
    expect(page.locator("[data-region=prefilled][role=alert]")).to_contain_text("There is no study")

    page.goto(f"{dashboard.url}/#/simulate/{laden_run['id']}")
    expect(page.locator("[data-region=simulation] .objectives-table")).to_be_visible(timeout=LONG)
    expect(page.locator(f".recent-list li[data-sim='{laden_run['id']}'] [data-status]")).to_have_text("succeeded")

    change = "async ([v, n]) => (await import('./js/nominal.js')).percentChange(v, n)"
    assert page.evaluate(change, [-0.03, -0.02]) == "+50 %"  # a sag that grows reads +, as any quantity
    assert page.evaluate(change, [0.01, 0.02]) == "-50 %"
    sense = "async ([v, n]) => (await import('./js/nominal.js')).changeSense(v, n)"
    assert page.evaluate(sense, [-0.01, -0.02]) == "better" and page.evaluate(sense, [3, 2]) == "worse"
    colors = page.evaluate("""async () => {  // design 1 selected, the brush around design 0 only
        const { projection } = await import('./js/figures.js');
        const columns = { f1: [1, 2], f2: [3, 4] };
        const model = { n: 2, objectives: ["f1", "f2"], variables: [], column: (n) => columns[n], feasible: [true, true], best: {}, nominal: null };
        const selection = { index: 1, brushed: new Set([0]), feasibleOnly: false, ranges: {} };
        return projection(model, selection, { axis: (n) => n, unit: () => "" }, { a: "f1", b: "f2", compromise: null }).data[0].marker.color;
    }""")
    assert colors == ["#3b6fb6", "#d62728"]  # the selected design stays red outside the brush


def test_constraints_name_their_scenarios_and_changes_are_coloured(page, dashboard, no_feasible):
    job, front = no_feasible
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    wait_figure(page, "proj-f1w-f2d")
    changes = page.locator(".tradeoff-table tbody tr").first.locator("[data-change]")
    sense = changes.first.get_attribute("data-change")
    assert sense in {"better", "worse"}
    expect(changes.first).to_have_class(re.compile(f"change-{sense}"))

    page.goto(f"{dashboard.url}/#/new")
    page.locator("[data-preset=engineering]").click()
    page.fill("#f-constraints-2-scenarios", "curb 5 cm, 80 kg; nowhere")
    page.get_by_role("button", name="Start study").click()
    expect(page.locator("#err-constraints-2-scenarios")).to_contain_text("nowhere")  # the API's 422, at the field
    page.fill("#f-constraints-2-scenarios", "curb 5 cm, 80 kg")
    page.fill("#f-pop_size", "8")
    page.fill("#f-n_gen", "2")
    page.get_by_role("button", name="Start study").click()
    page.wait_for_url("**/#/study/*")
    spec = dashboard.http.get(f"/optimisations/{page.url.rsplit('/', 1)[1]}").json()["spec"]
    assert spec["constraints"][2]["scenarios"] == ["curb 5 cm, 80 kg"] and "scenarios" not in spec["constraints"][3]
    assert spec["constraints"][0]["scenarios"] == ENGINEERING.constraints[0].scenarios  # the preset's, as it was


@pytest.fixture(scope="module")
def class_c(dashboard):
    """A class C road, empty and laden."""
    scenarios = [{**s, "road_class": "C"} for s in CLASS_D]
    job = finished(dashboard, "optimisations", {"name": "class C", "variables": VARIABLES, "objectives": ["f1w", "f2d:max"],
                                                 "constraints": CAPS[:1], "scenarios": scenarios, "pop_size": 8, "n_gen": 3})
    return job, dashboard.http.get(f"/optimisations/{job['id']}/front").json()


def test_simulate_this_design_shows_the_evaluator_at_once_and_runs_each_simulation_once(page, dashboard, class_c):
    job, front = class_c
    before = dashboard.http.get("/simulations/").json()["count"]
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    wait_figure(page, "proj-f1w-f2d")
    button = page.get_by_role("button", name="Simulate the suggested compromise")
    button.click()
    runs = page.locator("[data-region='simulation'] .scenario-run")
    expect(runs).to_have_count(2)
    i = front["compromise"]["index"]
    for k, name in enumerate(s["name"] for s in front["scenarios"]):  # the study's evaluator, before any run ends
        cell = runs.nth(k).locator("tr[data-metric='liftoff_f'] td").last
        assert float(cell.inner_text(timeout=5_000)) == pytest.approx(front["metrics"][name]["liftoff_f"][i], rel=1e-3)
    page.wait_for_function("() => document.querySelectorAll(`[data-region='simulation'] [data-history]`).length === 8", timeout=LONG)
    expect(runs.locator("[data-pending]")).to_have_count(0)
    ran = dashboard.http.get("/simulations/").json()
    assert ran["count"] == before + 4  # two designs in two scenarios

    page.reload()  # a new page: the same four requests, answered by the four runs there
    page.get_by_role("button", name="Simulate the suggested compromise").click()
    page.wait_for_function("() => document.querySelectorAll(`[data-region='simulation'] [data-history]`).length === 8", timeout=LONG)
    assert dashboard.http.get("/simulations/").json()["count"] == before + 4
    study_runs = [s for s in dashboard.http.get("/simulations/").json()["data"] if job["id"] in (s["label"] or "")]
    requests = [json.dumps(s["request"], sort_keys=True) for s in study_runs]
    assert len(requests) == 4 and len(set(requests)) == 4  # Recent simulations lists each run once


SIZES = [{"width": 1366, "height": 900}, {"width": 1024, "height": 768}, {"width": 390, "height": 844}]
TEXT_FITS = """sel => {  // a select shows its whole choice: its text is narrower than the box less the arrow
    const ctx = document.createElement('canvas').getContext('2d');
    ctx.font = getComputedStyle(sel).font;
    return ctx.measureText(sel.selectedOptions[0].text).width + 28 <= sel.clientWidth;
}"""


def test_layouts_at_1366_1024_and_390(browser, dashboard, no_feasible):
    job, _ = no_feasible
    running = dashboard.http.post("/optimisations/", json={  # long enough to be running while the list is looked at
        "name": "a long study", "variables": VARIABLES, "objectives": ["f1", "f2"], "pop_size": 40, "n_gen": 2000,
        "scenarios": [{**s, "duration": 4.0} for s in CLASS_D] + [{"kind": "curb", "curb_height": 0.05, "duration": 4.0}]})
    assert running.status_code == 202, running.text
    pages = {}
    try:
        for size in SIZES:
            page = pages[size["width"]] = browser.new_context(viewport=size).new_page()
            page.goto(f"{dashboard.url}/#/jobs")
            row = page.locator(f"tr[data-job='{running.json()['id']}']")
            expect(row.locator("[data-status]")).to_have_text("running", timeout=LONG)
            for part in (row.locator("[data-status]"), row.get_by_role("button", name="Cancel"), row.get_by_role("button", name="Delete")):
                expect(part).to_be_in_viewport(ratio=1)  # retried: the row is redrawn on every generation
            assert page.evaluate("() => [...document.querySelectorAll('.table-scroll')].every(el => el.scrollWidth <= el.clientWidth)"), size
            if size["width"] > 640:  # a table: the scenario column in a few lines
                cell = row.locator("td").nth(1)
                lines = cell.evaluate("""td => { const range = document.createRange(); range.selectNodeContents(td);
                    return new Set([...range.getClientRects()].map(r => Math.round(r.top))).size; }""")
                assert 1 <= lines <= (3 if size["width"] >= 1366 else 4), (size, lines)  # it was 9 at 1366 px
            assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth"), size
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=ARTIFACTS / f"issue20-jobs-{size['width']}.png", full_page=True)
    finally:
        dashboard.http.post(f"/optimisations/{running.json()['id']}/cancel")

    for size in SIZES:
        page = pages[size["width"]]
        page.goto(f"{dashboard.url}/#/new")
        page.locator("[data-preset=engineering]").click()
        selects = page.locator("fieldset.constraint select, #f-termination")
        assert all(selects.nth(k).evaluate(TEXT_FITS) for k in range(selects.count())), size  # not "max over ", "≤ (at most"

        page.goto(f"{dashboard.url}/#/study/{job['id']}")
        wait_figure(page, "levels")
        columns = page.evaluate("document.querySelector(`[data-figure='levels']`).layout.grid.columns")
        assert columns == (1 if size["width"] < 560 else 4), (size, columns)  # one panel a row on a phone
        page.screenshot(path=ARTIFACTS / f"issue20-study-{size['width']}.png", full_page=True)
        page.context.close()
