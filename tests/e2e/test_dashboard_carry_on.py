"""Issue 11 in Chromium: carrying on from a study (URL state, "new study from this one", rename and notes), the
Simulate page (overlay, geometry, CSV, road profile), and the defects a new user met (layouts at 1024x768 and
390x844, contrast of the progress label, waiting message, confirmations, exports, form messages, recent runs)."""

import csv
import io
import re
from urllib.parse import parse_qs, urlsplit

import pytest
from playwright.sync_api import expect

LONG = 90_000
SMALL = {"variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]}, "scenarios": [{"kind": "step", "duration": 0.6}],
         "pop_size": 12, "n_gen": 3, "seed": 1}
# running while a test looks at it, even on the fastest machine yet (8 s and more there, 4 ms a generation), and
# cancelled at its end
LONG_RUN = SMALL | {"pop_size": 40, "n_gen": 2000, "scenarios": [{"kind": "random", "duration": 10.0}]}


def finished(dashboard, body):
    """A study run to its end through the API (the worker of the dashboard fixture)."""
    job = dashboard.http.post("/optimisations/", json=body).json()
    return dashboard.wait(f"/optimisations/{job['id']}", lambda b: b["status"] in {"succeeded", "failed", "cancelled"}, timeout=120)


def wait_figure(page, name):
    page.wait_for_function("n => document.querySelector(`[data-figure='${n}']`)?.data?.length > 0", arg=name, timeout=LONG)


def state_of(page):
    """design, norm and brush as the page's figures and controls show them."""
    return page.evaluate("""() => {
        const proj = [...document.querySelectorAll('[data-figure^=proj-]')][0];
        const selected = proj.data.find((t) => t.name === 'selected design');
        const dims = document.querySelector('[data-figure=parcoords]').data[0].dimensions;
        return { design: selected.customdata[0] ?? null, norm: document.getElementById('norm-select').value,
                 brushed: dims.map((d) => d.constraintrange ?? null) };
    }""")


def hash_query(page):
    return parse_qs(urlsplit(page.url).fragment.partition("?")[2])


def test_url_state_survives_a_reload_and_a_shared_link(page, browser, dashboard):
    job = finished(dashboard, SMALL | {"name": "e2e url state", "objectives": ["f1", "f2", "f3"]})
    front = dashboard.http.get(f"/optimisations/{job['id']}/front").json()
    K = [x[0] for x in front["X"]]
    lo, hi = sorted(K)[len(K) // 4], sorted(K)[-1]
    other = "ab" * 16
    page.goto(f"{dashboard.url}/#/study/{job['id']}?compare={other}")
    wait_figure(page, "levels")
    design = next(i for i in range(len(K)) if lo <= K[i] <= hi and i != front["compromise"]["index"])
    page.select_option("#design-picker", str(design))
    page.select_option("#norm-select", "inf")
    page.evaluate("""([lo, hi]) => Plotly.restyle(document.querySelector('[data-figure=parcoords]'),
                      {'dimensions[0].constraintrange': [[lo, hi]]})""", [lo, hi])  # one value per trace
    page.wait_for_function("() => location.hash.includes('brush=')")
    query = hash_query(page)
    assert query["design"] == [str(design)] and query["norm"] == ["inf"] and query["compare"] == [other]
    assert query["brush"][0].startswith("K_s:")
    before = state_of(page)
    assert before["design"] == design and before["norm"] == "inf" and before["brushed"][0] == pytest.approx([lo, hi])

    page.reload()
    wait_figure(page, "levels")
    page.wait_for_function("d => document.getElementById('design-picker').value === String(d)", arg=design)
    assert state_of(page) == before
    assert hash_query(page)["compare"] == [other]  # kept for the compare view
    greys = page.evaluate("() => document.querySelector('[data-figure^=proj-]').data[0].marker.color")
    inside = [lo <= k <= hi for k in K]
    assert [c != "#c9d1db" for c in greys] == inside  # the brush applied to every figure again

    shared = browser.new_context(viewport={"width": 1366, "height": 768}).new_page()  # a link sent to a colleague
    shared.goto(page.url)
    wait_figure(shared, "levels")
    shared.wait_for_function("d => document.getElementById('design-picker').value === String(d)", arg=design)
    assert state_of(shared) == before
    shared.context.close()


def test_new_study_from_this_one_prefills_the_form(page, dashboard):
    body = SMALL | {"name": "e2e source", "objectives": ["f1", "f3"], "seed": 7, "pop_size": 10,
                    "variables": {"K_s": [11000, 19000], "c_zf": [91000, 99000]},
                    "scenarios": [{"kind": "step", "duration": 0.5, "step_height": 0.07}],
                    "termination": "tolerance", "ftol": 0.2, "crossover_prob": 0.8}
    job = finished(dashboard, body)
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    page.get_by_role("link", name="New study from this one").click()
    expect(page.locator("[data-region=prefilled]")).to_contain_text("e2e source")
    assert "from=" + job["id"] in page.url
    expect(page.locator("#f-name")).to_have_value("e2e source (2)")
    expect(page.locator("#f-pop_size")).to_have_value("10")
    expect(page.locator("#f-seed")).to_have_value("7")
    expect(page.locator("#f-termination")).to_have_value("tolerance")
    expect(page.locator("#f-ftol")).to_have_value("0.2")
    expect(page.locator("#f-crossover_prob")).to_have_value("0.8")
    expect(page.locator("#f-scenarios-0-kind")).to_have_value("step")
    expect(page.locator("#f-scenarios-0-step_height")).to_have_value("0.07")
    expect(page.locator("#f-variables-K_s-lb")).to_have_value("11000")
    expect(page.locator("#f-variables-c_zf-ub")).to_have_value("99000")
    assert not page.locator("#f-variables-N_s-use").is_checked()
    assert page.locator("#f-objectives-f3").is_checked() and not page.locator("#f-objectives-f2").is_checked()
    page.get_by_role("button", name="Start study").click()
    page.wait_for_url(re.compile(r"#/study/\w+$"))
    new = dashboard.http.get(f"/optimisations/{page.url.rsplit('/', 1)[1]}").json()
    old = dashboard.http.get(f"/optimisations/{job['id']}").json()
    assert new["name"] == "e2e source (2)" and new["id"] != old["id"]
    assert new["spec"] == old["spec"]  # the same study, run again


def test_rename_and_notes(page, dashboard):
    job = finished(dashboard, SMALL | {"name": "e2e before"})
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    page.get_by_text("Name and notes", exact=True).click()
    page.fill("#study-name", "bad\tname")
    page.get_by_role("button", name="Save name and notes").click()
    expect(page.locator("#err-study-name")).to_contain_text("control characters")  # the API's 422, at its field
    page.fill("#study-name", "e2e renamed")
    page.fill("#study-notes", "K_s hits its upper bound.\nWiden it next time.")
    page.get_by_role("button", name="Save name and notes").click()
    expect(page.locator("h1")).to_contain_text("e2e renamed")
    read = dashboard.http.get(f"/optimisations/{job['id']}").json()
    assert read["name"] == "e2e renamed" and read["notes"] == "K_s hits its upper bound.\nWiden it next time."
    page.reload()
    expect(page.locator("#study-notes")).to_have_value("K_s hits its upper bound.\nWiden it next time.")
    page.goto(f"{dashboard.url}/#/jobs")
    expect(page.locator(f"tr[data-job='{job['id']}']")).to_contain_text("e2e renamed")


def test_exports_are_named_after_the_study_and_use_the_norm_on_screen(page, dashboard):
    job = finished(dashboard, SMALL | {"name": "e2e export: road C"})
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    wait_figure(page, "levels")
    page.select_option("#norm-select", "inf")
    with page.expect_download() as download:
        page.get_by_role("link", name="Export front (CSV)").click()
    assert download.value.suggested_filename == "front-e2e-export-road-C.csv"
    text = open(download.value.path()).read()
    assert "# compromise: minimum of the inf-norm" in text and text.startswith("# study: e2e export: road C")
    rows = list(csv.DictReader(line for line in io.StringIO(text) if not line.startswith("#")))
    *designs, nominal = rows  # the nominal design's row last
    assert "K_s [N/m]" in rows[0] and nominal["index"] == "nominal" and nominal["compromise"] == "0"
    front = dashboard.http.get(f"/optimisations/{job['id']}/front").json()
    chosen = min(range(len(designs)), key=lambda i: front["norms"]["inf"][i])
    assert [int(r["compromise"]) for r in designs] == [int(i == chosen) for i in range(len(designs))]


def test_waiting_message_cancel_confirmation_and_no_export_without_a_front(page, dashboard):
    blocker = dashboard.http.post("/optimisations/", json=LONG_RUN | {"name": "e2e blocker"}).json()
    dashboard.wait(f"/optimisations/{blocker['id']}", lambda b: b["generation"] >= 1, timeout=120)
    queued = dashboard.http.post("/optimisations/", json=SMALL | {"name": "e2e queued"}).json()
    page.goto(f"{dashboard.url}/#/study/{queued['id']}")
    expect(page.locator("[data-region=waiting]")).to_contain_text("Queued: waiting for a worker")
    expect(page.locator("[data-region=exports]")).to_be_hidden()  # nothing to export yet
    page.once("dialog", lambda dialog: dialog.dismiss())  # Cancel asks; "no" leaves the study alone
    page.get_by_role("button", name="Cancel").click()
    assert dashboard.http.get(f"/optimisations/{queued['id']}").json()["cancel_requested"] is False
    page.once("dialog", lambda dialog: dialog.accept())
    page.get_by_role("button", name="Cancel").click()
    expect(page.locator("h1 [data-status]")).to_have_text("cancelled")
    expect(page.locator("[data-field=stop-reason]")).to_have_text("cancelled before it started")
    expect(page.locator("[data-region=waiting]")).to_be_hidden()
    expect(page.locator("[data-region=exports]")).to_be_hidden()  # no header-only CSV on offer

    page.goto(f"{dashboard.url}/#/jobs")  # the list asks too
    row = page.locator(f"tr[data-job='{blocker['id']}']")
    messages = []
    page.once("dialog", lambda dialog: (messages.append(dialog.message), dialog.accept()))
    row.get_by_role("button", name="Cancel").click()
    expect(row.locator("[data-status]")).to_have_text("cancelled", timeout=LONG)
    assert "e2e blocker" in messages[0]
    expect(page.locator("[data-region=hypervolume-note]")).to_contain_text("own reference point")


def test_form_messages(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.fill("#f-pop_size", "abc")
    page.fill("#f-variables-K_s-lb", "30000")
    page.get_by_role("button", name="Start study").click()
    expect(page.locator("#err-pop_size")).to_have_text("enter a number")
    error = page.locator("#err-variables-K_s")
    expect(error).to_contain_text("must be below upper bound")
    font = page.evaluate("() => parseFloat(getComputedStyle(document.getElementById('err-variables-K_s')).fontSize)")
    assert error.bounding_box()["height"] < 3 * font  # one or two lines (about 1.2 font sizes each), not a word per line


def contrast(page, selector):
    """Contrast ratios of the label against the bar and the track of each progress bar under `selector`."""
    return page.evaluate("""sel => {
        const rgb = (c) => c.match(/[\\d.]+/g).slice(0, 3).map(Number);
        const lum = (c) => { const [r, g, b] = rgb(c).map((v) => { v /= 255; return v <= 0.04045 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; });
                             return 0.2126 * r + 0.7152 * g + 0.0722 * b; };
        const ratio = (a, b) => { const [x, y] = [lum(a), lum(b)].sort((p, q) => q - p); return (x + 0.05) / (y + 0.05); };
        const out = {};
        for (const status of ['running', 'succeeded', 'failed', 'cancelled', 'queued']) {
            const bar = document.querySelector(sel);
            bar.className = `progress ${status}`;
            const label = getComputedStyle(bar.querySelector('.label')).color;
            out[status] = [ratio(label, getComputedStyle(bar.querySelector('.bar')).backgroundColor),
                           ratio(label, getComputedStyle(bar).backgroundColor)];
        }
        return out;
    }""", selector)


def test_progress_label_contrast(page, dashboard):
    job = finished(dashboard, SMALL | {"name": "e2e contrast"})
    page.goto(f"{dashboard.url}/#/jobs")
    expect(page.locator(f"tr[data-job='{job['id']}'] [data-status]")).to_have_text("succeeded")
    ratios = contrast(page, f"tr[data-job='{job['id']}'] .progress")
    assert all(min(pair) >= 4.5 for pair in ratios.values()), ratios


def no_horizontal_scroll(page):
    return page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")


def overlapping(a, b):
    return not (a["x"] + a["width"] <= b["x"] or b["x"] + b["width"] <= a["x"]
                or a["y"] + a["height"] <= b["y"] or b["y"] + b["height"] <= a["y"])


def test_layout_at_1024_and_on_a_phone(browser, dashboard):
    job = finished(dashboard, SMALL | {"name": "e2e layout with a rather long name for the table", "objectives": ["f1", "f2", "f3"],
                                       "variables": {"m_s": [46, 80], "m_c": [0.9, 3.5], "m_ft": [2.5, 4.5], "m_rt": [5, 14],
                                                     "K_s": [10000, 20000], "N_s": [1000, 2500], "c_zf": [90000, 100000],
                                                     "c_zr": [90000, 100000]}})
    running = dashboard.http.post("/optimisations/", json=LONG_RUN | {"name": "e2e layout running"}).json()
    context = browser.new_context(viewport={"width": 1024, "height": 768})
    page = context.new_page()
    page.goto(f"{dashboard.url}/#/jobs")
    row = page.locator(f"tr[data-job='{running['id']}']")
    expect(row.get_by_role("button", name="Cancel")).to_be_visible(timeout=LONG)
    for name in ("Cancel", "Delete"):
        box = row.get_by_role("button", name=name).bounding_box()
        assert box["x"] + box["width"] <= 1024, (name, box)
    assert page.evaluate("() => [...document.querySelectorAll('.table-scroll')].every(el => el.scrollWidth <= el.clientWidth)")
    assert no_horizontal_scroll(page)
    expect(page.locator(f"tr[data-job='{job['id']}'] td").nth(5)).to_contain_text("m/s²·N·m")  # the hypervolume's unit
    page.screenshot(path="test-artifacts/jobs-1024.png", full_page=True)
    dashboard.http.post(f"/optimisations/{running['id']}/cancel")

    # plot titles clear of the toolbar, the 3-D scene inside its figure
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    wait_figure(page, "levels")
    for figure in ("front3d", "proj-f1-f2", "hypervolume"):
        el = page.locator(f"[data-figure='{figure}']")
        el.scroll_into_view_if_needed()
        title, bar = el.locator(".gtitle").first.bounding_box(), el.locator(".modebar").bounding_box()
        assert not overlapping(title, bar), (figure, title, bar)
    # readability: one number format per axis, the level diagrams' tick labels clear of each other
    dims = page.evaluate("() => document.querySelector('[data-figure=parcoords]').data[0].dimensions.map(d => d.tickformat)")
    assert set(dims) <= {".3~s", ".3~g"} and len(dims) == 11
    page.locator("[data-figure=levels]").scroll_into_view_if_needed()
    ticks = page.evaluate("""() => [...document.querySelectorAll('[data-figure=levels] .xaxislayer-above text, [data-figure=levels] .yaxislayer-above text')]
        .map(t => t.getBoundingClientRect()).filter(r => r.width > 0).map(r => ({x: r.x, y: r.y, width: r.width, height: r.height}))""")
    assert len(ticks) > 20
    clashes = [(a, b) for i, a in enumerate(ticks) for b in ticks[i + 1:] if overlapping(a, b)]
    assert not clashes, clashes[:3]
    page.screenshot(path="test-artifacts/study-1024.png", full_page=True)
    context.close()

    phone = browser.new_context(viewport={"width": 390, "height": 844}, is_mobile=True, has_touch=True)
    page = phone.new_page()
    for route in ("#/new", "#/simulate"):
        page.goto(f"{dashboard.url}/{route}")
        expect(page.locator("form.study-form")).to_be_visible()
        assert no_horizontal_scroll(page), route
        page.screenshot(path=f"test-artifacts/phone-{route[2:]}.png", full_page=True)
    page.goto(f"{dashboard.url}/#/study/{job['id']}")
    wait_figure(page, "parcoords")
    assert no_horizontal_scroll(page)
    axes = page.evaluate("() => document.querySelector('[data-figure=parcoords]').data[0].dimensions.length")
    width = page.evaluate("() => document.querySelector('[data-figure=parcoords]').getBoundingClientRect().width")
    assert axes == 11 and width >= 90 * axes  # scrolls sideways in its panel instead of squeezing the axes
    assert page.evaluate("() => document.querySelector('.parcoords-scroll').scrollWidth > document.querySelector('.parcoords-scroll').clientWidth")
    for figure in ("front3d", "proj-f1-f2", "hypervolume"):  # the title on a line of its own, under the toolbar
        el = page.locator(f"[data-figure='{figure}']")
        title, bar = el.locator(".gtitle").first.bounding_box(), el.locator(".modebar").bounding_box()
        assert not overlapping(title, bar), (figure, title, bar)
    page.screenshot(path="test-artifacts/phone-study.png", full_page=True)
    phone.close()


def test_simulate_geometry_overlay_csv_road_profile_and_recent_runs(page, dashboard):
    page.goto(f"{dashboard.url}/#/simulate")
    page.select_option("#f-scenario-kind", "step")
    expect(page.locator("#f-scenario-curb_height")).to_be_hidden()
    page.fill("#f-scenario-step_height", "0.08")
    page.fill("#f-scenario-duration", "2")
    page.fill("#f-overrides-K_s", "15000")
    page.get_by_role("button", name="Run simulation").click()
    page.wait_for_url(re.compile(r"#/simulate/\w+$"))
    sim_id = page.url.rsplit("/", 1)[1]
    wait_figure(page, "road-profile")
    sim = dashboard.http.get(f"/simulations/{sim_id}").json()
    assert sim["request"]["scenario"]["step_height"] == 0.08
    road = page.evaluate("() => document.querySelector('[data-figure=road-profile]').data")
    assert max(road[1]["y"]) == pytest.approx(0.08, abs=1e-6) and max(road[0]["y"]) == 0  # the rear actuator steps

    with page.expect_download() as download:
        page.get_by_role("link", name="Export time histories (CSV)").click()
    lines = open(download.value.path()).read().splitlines()
    header = next(line for line in lines if not line.startswith("#"))
    assert header.startswith("t [s],z [m],") and "zdd [m/s^2]" in header and "F_zf [N]" in header

    page.check("#overlay-nominal")
    page.wait_for_function("() => document.querySelector(`[data-history='zdd']`).data.length === 2", timeout=LONG)
    traces = page.evaluate("() => document.querySelector(`[data-history='zdd']`).data.map(t => t.name)")
    assert traces == ["nominal design", "this design"]  # this design on top
    nominal = next(s for s in dashboard.http.get("/simulations/").json()["data"] if s["id"] != sim_id)
    assert nominal["request"]["overrides"] == {} and nominal["request"]["scenario"] == sim["request"]["scenario"]
    assert nominal["label"] == f"nominal design for simulation {sim_id}"

    # an earlier run overlaid too; the recent list says what each run was and where it came from
    earlier = dashboard.http.post("/simulations/", json={"scenario": {"kind": "step", "duration": 2, "user_mass_kg": 60},
                                                         "overrides": {"N_s": 1200}, "label": f"study {'c' * 32}, design #4"}).json()
    dashboard.wait(f"/simulations/{earlier['id']}", lambda b: b["status"] == "succeeded", timeout=120)
    page.reload()
    wait_figure(page, "road-profile")
    item = page.locator(f".recent-list li[data-sim='{earlier['id']}']")
    expect(item).to_contain_text(earlier["id"])  # the full id
    expect(item).to_contain_text("user 60 kg")
    expect(item).to_contain_text(f"from study {'c' * 32}, design #4")
    page.check(f"#overlay-{earlier['id']}")
    page.wait_for_function("() => document.querySelector(`[data-history='zdd']`).data.length === 2", timeout=LONG)
    assert page.evaluate("() => document.querySelector(`[data-history='zdd']`).data[0].name") == f"run {earlier['id'][:8]}"
    assert no_horizontal_scroll(page)


def test_a_finished_study_stays_finished_whatever_answer_comes_late(page, dashboard):
    """The merge every view uses (live.js mergeJob): a cancel's answer read while the study still ran
    ("running", cancel requested) can arrive after the study's `end` event; the page must stay on the end's
    status. Once seen in CI: after Cancel the study page said "running" for 90 s with its stream closed."""
    page.goto(f"{dashboard.url}/#/jobs")
    merged = page.evaluate("""async () => {
        const { mergeJob } = await import('/js/live.js');
        const ended = { id: 'a', status: 'cancelled', generation: 12, cancel_requested: true };
        const late = { id: 'a', status: 'running', generation: 11, cancel_requested: true };
        return [mergeJob(ended, late), mergeJob({ id: 'a', status: 'running' }, { status: 'cancelled' }),
                mergeJob({ id: 'a', status: 'queued' }, { status: 'running', generation: 1 })];
    }""")
    assert merged[0]["status"] == "cancelled" and merged[0]["cancel_requested"] is True
    assert merged[1]["status"] == "cancelled"  # a finish is taken
    assert merged[2]["status"] == "running" and merged[2]["generation"] == 1  # and so is any news of a live job
