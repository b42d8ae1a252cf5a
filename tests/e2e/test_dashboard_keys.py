"""The dashboard against a service with API_KEYS set: the key box, Bearer requests, polling instead of SSE
(EventSource sends no headers), exports as authenticated downloads, and each key seeing its own studies."""

from playwright.sync_api import expect


def bearer(service, owner):
    return {"Authorization": f"Bearer {service.keys[owner]}"}


def test_a_key_is_asked_for_kept_and_sent(page, keyed_dashboard):
    keyed = keyed_dashboard
    requests = []
    page.on("request", lambda r: requests.append(r))
    theirs = keyed.http.post("/optimisations/", headers=bearer(keyed, "bob"), json={
        "name": "bob's study", "variables": {"K_s": [10000, 20000]}, "scenarios": [{"duration": 1.0}], "pop_size": 8, "n_gen": 3,
    })
    assert theirs.status_code == 202

    page.goto(f"{keyed.url}/#/jobs")
    expect(page.locator("#banner")).to_contain_text("asks for an API key")
    expect(page.locator("#api-key-input")).to_be_focused()
    page.fill("#api-key-input", keyed.keys["alice"])
    page.get_by_role("button", name="Save").click()
    expect(page.get_by_role("heading", name="Studies")).to_be_visible()
    expect(page.locator("#banner")).to_be_hidden()
    expect(page.locator("#api-key summary")).to_have_text("API key ✓")
    expect(page.locator("tr[data-job]")).to_have_count(0)  # bob's study is not alice's

    mine = keyed.http.post("/optimisations/", headers=bearer(keyed, "alice"), json={
        "name": "alice's study", "variables": {"K_s": [10000, 20000], "N_s": [1000, 2500]},
        "scenarios": [{"duration": 1.0}], "pop_size": 8, "n_gen": 4,
    }).json()
    page.reload()  # the key survives a reload (localStorage)
    page.get_by_role("link", name="alice's study").click()
    expect(page.get_by_role("progressbar", name="study progress")).to_have_attribute("aria-valuenow", "100", timeout=90_000)
    page.wait_for_function("() => document.querySelector(`[data-figure='levels']`)?.data?.length > 0")

    api_calls = [r for r in requests if "/api/v1/" in r.url and "/openapi.json" not in r.url and "/health" not in r.url]
    after_key = api_calls[next(i for i, r in enumerate(api_calls) if r.headers.get("authorization")):]
    assert all(r.headers.get("authorization") == f"Bearer {keyed.keys['alice']}" for r in after_key)
    assert not any("/events" in r.url for r in requests)  # polled: EventSource cannot send the key
    assert any(f"/optimisations/{mine['id']}/progress" in r.url for r in requests)

    n = len(keyed.http.get(f"/optimisations/{mine['id']}/front", headers=bearer(keyed, "alice")).json()["X"])
    with page.expect_download() as download:
        page.get_by_role("link", name="Export front (CSV)").click()
    assert download.value.suggested_filename == "front-alice-s-study.csv"  # the study's name, sanitised
    lines = open(download.value.path()).read().strip().splitlines()
    assert lines[0] == "# study: alice's study" and len([x for x in lines if not x.startswith("#")]) == n + 2  # header, nominal

    page.locator("#api-key summary").click()
    page.get_by_role("button", name="Forget").click()
    expect(page.locator("#banner")).to_contain_text("asks for an API key")
