"""The dashboard in Chromium against a real API and worker: the study form and its errors, live progress,
the linked front views, "simulate this design", the jobs list, the simulation page.

Plotly's figures are read through their graph divs (`gd.data`), clicks go to the SVG 2-D projection.
"""

import math
import os
import re
import shutil
from pathlib import Path

import numpy as np
from playwright.sync_api import expect

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "test-artifacts"
DOCS_SCREENSHOT = REPO / "docs" / "study-page.png"  # README's picture: written when missing or UPDATE_DOCS_SCREENSHOT=1

WIDE = {"width": 1920, "height": 1080}
LONG = 90_000  # ms: a study or a simulation, with the worker's first numba/JIT warm-up
DIMMED = "#c9d1db"  # colour of designs outside the brush (COLORS.dimmed in frontend/js/plots.js)


def figure(page, name):
    """gd.data of the figure marked data-figure=name."""
    return page.evaluate("n => document.querySelector(`[data-figure='${n}']`).data", name)


def wait_figure(page, name, timeout=LONG):
    page.wait_for_function("n => document.querySelector(`[data-figure='${n}']`)?.data?.length > 0", arg=name, timeout=timeout)


def no_horizontal_scroll(page):
    return page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")


def shoot(page, name):
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / name
    page.screenshot(path=path, full_page=True)
    return path


def click_design(page, name, x, y):
    """A real mouse click on the point (x, y), in data units, of the 2-D figure `name`."""
    page.locator(f"[data-figure='{name}']").scroll_into_view_if_needed()
    px, py = page.evaluate(
        """([n, x, y]) => {
            const gd = document.querySelector(`[data-figure='${n}']`);
            const { xaxis, yaxis } = gd._fullLayout;
            const box = gd.getBoundingClientRect();
            return [box.left + xaxis._offset + xaxis.l2p(x), box.top + yaxis._offset + yaxis.l2p(y)];
        }""",
        [name, x, y],
    )
    page.mouse.click(px, py)


def drag_on_axis(page, k, vmin, vmax, v_from, v_to):
    """A real mouse drag along parallel axis k, from value v_from to v_to (axis drawn from vmin to vmax)."""
    page.locator("[data-figure='parcoords']").scroll_into_view_if_needed()
    x, top, width, height = page.evaluate(
        """k => { const r = document.querySelectorAll(`[data-figure='parcoords'] .axis-brush`)[k].getBoundingClientRect();
                  return [r.left, r.top, r.width, r.height]; }""",
        k,
    )
    def at(v):
        return top + (vmax - v) / (vmax - vmin) * height
    page.mouse.move(x + width / 2, at(v_from))
    page.mouse.down()
    page.mouse.move(x + width / 2, at(v_to), steps=8)
    page.mouse.up()


def isolated_design(F):
    """The design farthest (normalised f1-f2 plane) from every other one: a click on it is unambiguous."""
    P = np.asarray(F)[:, :2]
    P = (P - P.min(0)) / np.where(np.ptp(P, 0) > 0, np.ptp(P, 0), 1)
    D = np.linalg.norm(P[:, None] - P[None], axis=2) + np.eye(len(P)) * 1e9
    return int(np.argmax(D.min(1)))


def test_invalid_form_shows_errors_next_to_the_fields(page, dashboard):
    posts = []
    page.on("request", lambda r: r.method == "POST" and posts.append(r.url))
    page.goto(f"{dashboard.url}/#/new")
    start = page.get_by_role("button", name="Start study")

    # Lower bound above upper bound: caught in the browser, nothing sent.
    page.fill("#f-variables-K_s-lb", "30000")
    page.fill("#f-variables-K_s-ub", "20000")
    start.click()
    expect(page.locator("#err-variables-K_s")).to_contain_text("must be below upper bound")
    expect(page.locator("#f-variables-K_s-lb")).to_have_attribute("aria-invalid", "true")
    expect(page.locator(".form-summary")).to_contain_text("K")
    page.fill("#f-scenarios-0-speed_kmh", "0")
    page.locator("#f-scenarios-0-speed_kmh").press("Tab")  # its message appears now, not while the next click moves the form
    page.locator("#f-objectives-f2").uncheck()
    page.locator("#f-objectives-f3").uncheck()
    start.click()
    expect(page.locator("#err-scenarios-0-speed_kmh")).to_contain_text("must be > 0")
    expect(page.locator("#err-objectives")).to_contain_text("choose 2 to 3 objectives")
    assert posts == [] and page.url.endswith("#/new")

    # Rules only the API knows (K_s's physical range, f1 with f1w): its 422s land next to the same fields.
    page.fill("#f-variables-K_s-lb", "500")
    page.fill("#f-scenarios-0-speed_kmh", "8")
    page.locator("#f-scenarios-0-speed_kmh").press("Tab")
    page.locator("#f-objectives-f2").check()
    start.click()
    expect(page.locator("#err-variables-K_s")).to_contain_text("physical limits [1000, 200000]")
    expect(page.locator("#err-scenarios-0-speed_kmh")).to_be_empty()
    expect(page.locator("#err-objectives")).to_be_empty()
    page.fill("#f-variables-K_s-lb", "10000")
    page.locator("#f-objectives-f1w").check()
    start.click()
    expect(page.locator("#err-objectives")).to_contain_text("f1w is the ISO-weighted alternative to f1")
    expect(page.locator("#err-variables-K_s")).to_be_empty()
    assert len(posts) == 2 and page.url.endswith("#/new")
    shoot(page, "new-study-errors.png")


def test_study_from_the_form_live_to_linked_views_and_simulation(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.fill("#f-name", "e2e small study")
    page.fill("#f-scenarios-0-duration", "1")
    page.fill("#f-pop_size", "12")
    page.fill("#f-n_gen", "5")
    for name in ("m_c", "m_ft", "m_rt", "c_zf", "c_zr"):
        page.locator(f"#f-variables-{name}-use").uncheck()
    page.get_by_role("button", name="Start study").click()
    page.wait_for_url(re.compile(r"#/study/\w+$"))
    job_id = page.url.rsplit("/", 1)[1]

    bar = page.get_by_role("progressbar", name="study progress")
    expect(bar).to_have_attribute("aria-valuenow", "100", timeout=LONG)
    expect(page.locator("h1 [data-status]")).to_have_text("succeeded")
    wait_figure(page, "levels")

    front = dashboard.http.get(f"/optimisations/{job_id}/front").json()
    n, variables, objectives = len(front["X"]), front["variables"], front["objectives"]
    assert (variables, objectives) == (["m_s", "K_s", "N_s"], ["f1", "f2", "f3"]) and n > 0
    F = np.array(front["F"])

    # Hypervolume per generation
    assert figure(page, "hypervolume")[0]["x"] == [1, 2, 3, 4, 5]
    # 3-D front and its projections: every design, the compromise (star) and the best per objective.
    front3d = figure(page, "front3d")
    assert len(front3d[0]["x"]) == len(front3d[0]["z"]) == n
    assert np.allclose(front3d[0]["z"], F[:, 2])
    assert front3d[2]["customdata"] == [front["compromise"]["index"]] and front3d[2]["text"] == ["★"]
    assert front3d[1]["customdata"] == list(dict.fromkeys(front["best"][o]["index"] for o in objectives))  # one marker per design
    for a, b in (("f1", "f2"), ("f1", "f3"), ("f2", "f3")):
        data = figure(page, f"proj-{a}-{b}")
        assert len(data[0]["x"]) == n and data[2]["marker"]["symbol"] == "star"
    # Parallel coordinates: variables then objectives, units in the labels, n lines and the nominal design's.
    dims = figure(page, "parcoords")[0]["dimensions"]
    assert [d["label"] for d in dims] == ["m_s (kg)", "K_s (N/m)", "N_s (N·s/m)", "f1 (m/s²)", "f2 (N)", "f3 (m)"]
    assert all(len(d["values"]) == n + 1 for d in dims)
    # Level diagrams: a panel per objective and per variable (5 traces each: designs, best, compromise,
    # selected, nominal), y = the 2-norm from the API.
    levels = figure(page, "levels")
    assert len(levels) == 5 * 6
    for panel in levels[0::5]:
        assert len(panel["x"]) == n and np.allclose(panel["y"], front["norms"]["2"])
    # Tab. 8: compromise and best per objective.
    expect(page.locator(".tradeoff-table thead th")).to_contain_text(["", "compromise", "best f1", "best f2", "best f3"])

    # Click a design in the f1-f2 projection (SVG): highlighted in all views.
    i = isolated_design(F)
    click_design(page, "proj-f1-f2", F[i, 0], F[i, 1])
    page.wait_for_function("i => document.querySelector(`[data-figure='front3d']`).data[3].customdata[0] === i", arg=i)
    front3d = figure(page, "front3d")
    assert front3d[3]["customdata"] == [i] and np.allclose([front3d[3][k][0] for k in "xyz"], F[i])
    for name in ("proj-f1-f3", "proj-f2-f3"):
        assert figure(page, name)[3]["customdata"] == [i]
    assert all(trace["customdata"] == [i] for trace in figure(page, "levels")[3::5])
    colors = figure(page, "parcoords")[0]["line"]["color"]
    assert colors[i] == 1 and colors.count(1) == 1
    expect(page.locator("#design-picker")).to_have_value(str(i))
    expect(page.locator(".tradeoff-table td.is-selected").first).to_be_visible()

    # Another norm: level diagrams' y and the suggested compromise follow it.
    page.select_option("#norm-select", "inf")
    inf = front["norms"]["inf"]
    page.wait_for_function("y0 => document.querySelector(`[data-figure='levels']`).data[0].y[0] === y0", arg=inf[0])
    assert figure(page, "front3d")[2]["customdata"] == [int(np.argmin(inf))]
    page.select_option("#norm-select", "2")
    # Pair norms are named by their objectives; the labels read those names, not column positions.
    options = page.locator("#norm-select option")
    assert options.evaluate_all("os => os.map(o => o.value)") == list(front["norms"])
    expect(page.locator("#norm-select option[value=f2f3]")).to_have_text("pair f̂(f2)² + f̂(f3)²")
    label = "async ([k, o]) => (await import('./js/figures.js')).normLabel(k, o).text"
    assert page.evaluate(label, ["f2f3", ["f2", "f3"]]) == "pair f̂(f2)² + f̂(f3)²"  # a study of (f2, f3)
    assert page.evaluate(label, ["f1wf3", ["f1w", "f2", "f3"]]) == "pair f̂(f1w)² + f̂(f3)²"

    # Brush m_s around design i on its parallel axis (a real drag): designs outside turn grey everywhere.
    m_s = np.array(front["X"])[:, 0]
    lo, hi = m_s[i] - 0.05 * np.ptp(m_s), m_s[i] + 0.05 * np.ptp(m_s)
    drag_on_axis(page, 0, m_s.min(), m_s.max(), hi, lo)
    page.wait_for_function("() => document.querySelector(`[data-figure='parcoords']`).data[0].dimensions[0].constraintrange")
    c_lo, c_hi = figure(page, "parcoords")[0]["dimensions"][0]["constraintrange"]
    inside = {k for k in range(n) if c_lo <= m_s[k] <= c_hi}
    assert i in inside and len(inside) < n
    for name in ("front3d", "proj-f2-f3"):
        colors = figure(page, name)[0]["marker"]["color"]
        assert {k for k, c in enumerate(colors) if c != DIMMED} == inside, name
    assert {k for k, c in enumerate(figure(page, "levels")[5]["marker"]["color"]) if c != DIMMED} == inside
    page.get_by_role("button", name="Clear brush").click()
    page.wait_for_function("d => document.querySelector(`[data-figure='front3d']`).data[0].marker.color.every(c => c !== d)", arg=DIMMED)
    assert page.evaluate("() => document.querySelector(`[data-figure='parcoords']`)._fullData[0].dimensions[0].constraintrange") is None

    # Keyboard: the design list selects too (and Escape clears).
    page.focus("#design-picker")
    page.keyboard.press("ArrowDown")
    picked = int(page.input_value("#design-picker"))
    assert picked != i
    page.wait_for_function("k => document.querySelector(`[data-figure='proj-f1-f3']`).data[3].customdata[0] === k", arg=picked)
    page.keyboard.press("Escape")
    expect(page.locator("#design-picker")).to_have_value("")
    assert figure(page, "front3d")[3]["customdata"] == []
    click_design(page, "proj-f1-f2", F[i, 0], F[i, 1])
    expect(page.locator("#design-picker")).to_have_value(str(i))

    # Export: the links download the stored front.
    def href(name):
        return dashboard.url + page.get_by_role("link", name=name).get_attribute("href")

    csv = page.request.get(href("Export front (CSV)"))
    rows = [line for line in csv.text().strip().splitlines() if not line.startswith("#")]  # '#': the study's settings
    assert csv.ok and csv.headers["content-type"].startswith("text/csv") and len(rows) == n + 2  # header, nominal
    assert rows[-1].startswith("nominal,")
    exported = page.request.get(href("Export front (JSON)")).json()
    assert exported["X"] == front["X"]

    # Simulate the selected design against the nominal one on the study's scenario.
    page.get_by_role("button", name="Simulate this design").click()
    page.wait_for_function(
        "() => [...document.querySelectorAll('[data-region=simulation] [data-history]')].filter(el => el.data?.length === 2).length === 4",
        timeout=LONG,
    )
    for key in ("zdd", "F_zf", "F_zr", "spring_deformation"):
        traces = page.evaluate("k => document.querySelector(`[data-region=simulation] [data-history='${k}']`).data", key)
        assert [t["name"] for t in traces] == ["nominal design", f"design #{i}"]
        assert all(len(t["x"]) == len(t["y"]) > 100 for t in traces)
        assert not np.allclose(traces[0]["y"], traces[1]["y"])
    expect(page.locator("[data-comfort]")).to_have_count(2)
    for cell in page.locator("[data-comfort]").all():
        assert cell.inner_text() not in {"", "–"}
    sims = dashboard.http.get("/simulations/").json()["data"]
    overrides = [s["request"]["overrides"] for s in sims]
    assert {} in overrides
    assert dict(zip(variables, front["X"][i])) in overrides  # the design's variables, as parameter overrides
    assert all(s["request"]["scenario"]["duration"] == 1.0 for s in sims)

    assert no_horizontal_scroll(page)
    shoot(page, "study-page-1366.png")
    if os.environ.get("UPDATE_DOCS_SCREENSHOT") == "1" or not DOCS_SCREENSHOT.exists():
        DOCS_SCREENSHOT.parent.mkdir(exist_ok=True)
        shutil.copy(ARTIFACTS / "study-page-1366.png", DOCS_SCREENSHOT)
    page.set_viewport_size(WIDE)
    page.wait_for_function("() => document.querySelector(`[data-figure='levels']`)._fullLayout.width > 1500")
    assert no_horizontal_scroll(page)
    shoot(page, "study-page-1920.png")


def test_jobs_list_and_study_page_follow_a_running_study_cancel_and_delete(page, dashboard):
    streams = []
    page.on("request", lambda r: "/events" in r.url and streams.append(r.url))
    long_job = dashboard.http.post("/optimisations/", json={
        "name": "e2e long study", "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]}, "scenarios": [{"duration": 10.0}],
        "pop_size": 40, "n_gen": 2000,  # 8 s and more on the fastest machine yet (4 ms a generation): running throughout
    }).json()
    job_id = long_job["id"]
    page.goto(f"{dashboard.url}/#/jobs")
    row = page.locator(f"tr[data-job='{job_id}']")
    expect(row.locator("[data-status]")).to_have_text("running", timeout=LONG)
    generation = "id => +(document.querySelector(`tr[data-job='${id}'] .progress + div`).textContent.match(/generation (\\d+)/) || [0, 0])[1]"
    page.wait_for_function(f"id => ({generation})(id) >= 1", arg=job_id, timeout=LONG)
    first = page.evaluate(f"id => ({generation})(id)", job_id)
    page.wait_for_function(f"([id, g]) => ({generation})(id) >= g + 5", arg=[job_id, first])  # moves, no reload
    assert any(job_id in url for url in streams)  # followed by Server-Sent Events
    assert 0 <= int(row.get_by_role("progressbar").get_attribute("aria-valuenow")) < 100
    shoot(page, "jobs-running.png")

    # Its page while it runs: the live front, hypervolume growing one generation at a time.
    row.get_by_role("link", name="Open").click()
    expect(page.locator(".notice")).to_contain_text("Live: the current non-dominated set", timeout=LONG)
    wait_figure(page, "front3d")
    hv = "() => document.querySelector(`[data-figure='hypervolume']`).data[0].x"
    start = len(page.evaluate(hv))
    page.wait_for_function(f"n => ({hv})().length >= n + 5", arg=start)
    x = page.evaluate(hv)
    assert x == list(range(x[0], x[0] + len(x)))  # each generation once, in order
    assert not page.locator("[data-figure=levels]").is_visible()  # norms come with the final front

    # Cancel there: it stops at the next generation and keeps its front, which gets the decision support.
    dialogs = []
    page.once("dialog", lambda dialog: (dialogs.append(dialog.message), dialog.accept()))  # Cancel asks first
    page.get_by_role("button", name="Cancel").click()
    expect(page.locator("h1 [data-status]")).to_have_text("cancelled", timeout=LONG)
    assert dialogs and "Cancel this study?" in dialogs[0]
    expect(page.locator("[data-field=stop-reason]")).to_contain_text("cancelled after")
    wait_figure(page, "levels")
    expect(page.locator(".notice")).to_be_hidden()
    front = dashboard.http.get(f"/optimisations/{job_id}/front").json()
    assert front["stopped"] and len(figure(page, "front3d")[0]["x"]) == len(front["X"])

    page.goto(f"{dashboard.url}/#/jobs")
    expect(row.locator("[data-status]")).to_have_text("cancelled")
    expect(row.get_by_role("button", name="Cancel")).to_be_hidden()
    page.once("dialog", lambda dialog: dialog.accept())
    row.get_by_role("button", name="Delete").click()
    expect(row).to_have_count(0)
    assert dashboard.http.get(f"/optimisations/{job_id}").status_code == 404


def test_study_page_falls_back_to_polling_without_event_source(page, dashboard):
    requests = []
    page.on("request", lambda r: requests.append(r.url))
    page.add_init_script("delete window.EventSource")
    job = dashboard.http.post("/optimisations/", json={
        "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]}, "objectives": ["f1", "f2"],
        "scenarios": [{"kind": "bump"}], "pop_size": 8, "n_gen": 6,
    }).json()
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    expect(page.get_by_role("progressbar", name="study progress")).to_have_attribute("aria-valuenow", "100", timeout=LONG)
    wait_figure(page, "levels")
    n = len(dashboard.http.get(f"/optimisations/{job['id']}/front").json()["X"])
    # Two objectives: one 2-D front, no 3-D view; level diagrams have 2 + 2 panels.
    assert page.locator("[data-figure=front3d]").count() == 0
    assert len(figure(page, "proj-f1-f2")[0]["x"]) == n
    assert len(figure(page, "levels")) == 4 * 5  # 4 panels of 5 traces (designs, best, compromise, selected, nominal)
    assert not any("/events" in url for url in requests)
    assert any(f"/optimisations/{job['id']}/progress" in url for url in requests)


def test_simulation_page_runs_one_design_and_maps_parameter_errors(page, dashboard):
    page.goto(f"{dashboard.url}/#/simulate")
    page.select_option("#f-scenario-kind", "bump")
    expect(page.locator("#f-scenario-speed_kmh")).to_be_hidden()  # the actuator bump has no speed
    page.fill("#f-overrides-m_s", "-5")
    page.get_by_role("button", name="Run simulation").click()
    expect(page.locator("#err-overrides-m_s")).to_contain_text("must be > 0")  # the model's ParameterError, via 422

    page.fill("#f-overrides-m_s", "")
    page.fill("#f-overrides-K_s", "15000")
    page.get_by_role("button", name="Run simulation").click()
    page.wait_for_url(re.compile(r"#/simulate/\w+$"))
    page.wait_for_function(
        "() => [...document.querySelectorAll('[data-region=simulation] [data-history]')].filter(el => el.data?.length === 1).length === 10",
        timeout=LONG,
    )
    sim_id = page.url.rsplit("/", 1)[1]
    sim = dashboard.http.get(f"/simulations/{sim_id}").json()
    assert sim["request"]["overrides"] == {"K_s": 15000.0} and sim["request"]["scenario"]["kind"] == "bump"
    zdd = page.evaluate("() => document.querySelector(`[data-history='zdd']`).data[0]")
    assert zdd["x"][0] == 0 and math.isclose(zdd["x"][-1], sim["summary"]["scenario"]["run_time"])
    expect(page.locator(".objectives-table")).to_contain_text(f"{sim['summary']['objectives']['f1']:.4g}"[:4])
    expect(page.locator("#f-overrides-K_s")).to_have_value("15000")  # the form shows what was run
    assert no_horizontal_scroll(page)
    shoot(page, "simulation-page.png")
