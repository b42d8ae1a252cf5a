"""Issue 20's robustness view in Chromium against a real API and worker: the chosen design and the nominal chair
evaluated on a matrix the user picks, each metric's spread side by side, the sensitivity chart, a 422 at its field."""

import time

from playwright.sync_api import expect

LONG = 120_000


def test_the_chosen_designs_robustness_and_sensitivity(page, dashboard):
    body = {"variables": {"K_s": [10_000, 20_000], "N_s": [1_000, 2_500]}, "pop_size": 6, "n_gen": 1,
            "scenarios": [{"kind": "random", "duration": 1.0}]}
    study_id = dashboard.http.post("/optimisations/", json=body).json()["id"]
    for _ in range(900):
        if dashboard.http.get(f"/optimisations/{study_id}").json()["status"] in {"succeeded", "failed"}:
            break
        time.sleep(0.2)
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
