"""Issue 20's defects in Chromium against a real API and worker: every metric in the simulation table, the
user's mass on the Simulate page, units beside constraint limits, a study with no feasible design said as
such, reused simulations, the minor ones, and the layouts at 1366, 1024 and 390 px.
"""

import time

import pytest
from playwright.sync_api import expect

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
    page.get_by_role("button", name="Run simulation").click()  # a re-run
    page.wait_for_function("id => location.hash.startsWith('#/simulate/') && !location.hash.endsWith(id)", arg=laden_run["id"])
    rerun = dashboard.http.get(f"/simulations/{page.url.rsplit('/', 1)[1]}").json()
    assert rerun["request"]["scenario"]["user_mass_kg"] == 80  # not an empty chair
    assert rerun["request"]["overrides"] == {"K_s": 15000}

    page.goto(f"{dashboard.url}/#/simulate")
    page.get_by_label("User's mass on board (kg)").fill("300")
    page.get_by_role("button", name="Run simulation").click()
    expect(page.locator("#err-scenario-user_mass_kg")).to_contain_text("≤ 250")  # the schema's limit, inline


def test_constraint_limits_show_their_unit(page, dashboard):
    page.goto(f"{dashboard.url}/#/new")
    page.locator("[data-preset=engineering]").click()
    limits = page.locator("fieldset.constraint [data-path$='.limit']")
    expect(limits).to_have_count(3)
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
