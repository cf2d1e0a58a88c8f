"""Bad values: the page checks ranges itself and sends nothing; what only the server can judge comes back as a
422 whose message appears beside the field its loc names. Either way no experiment is created."""

from __future__ import annotations

import json

from server_harness import LiveServer


def _total(server: LiveServer) -> int:
    return server.get("/api/experiments").json()["total"]


def _open_form(server: LiveServer, page) -> list[str]:  # noqa: ANN001
    posts: list[str] = []
    creates = f"{server.url}/api/experiments"
    page.on("request", lambda r: posts.append(r.url) if r.method == "POST" and r.url == creates else None)
    page.goto(f"{server.url}/new")
    page.get_by_label("preset", exact=True).select_option("no-obstacles")
    page.get_by_label("episodes", exact=True).fill("5")
    page.get_by_label("runs", exact=True).fill("1")
    return posts


def _message(page, field) -> str:  # noqa: ANN001
    """The error beside a field: the element its aria-describedby names after the hint (waited for: the page may
    still be drawing the form again when the test asks)."""
    from playwright.sync_api import expect

    message = page.locator("#" + field.get_attribute("aria-describedby").split()[1])
    expect(message).not_to_be_empty()
    return message.inner_text()


def test_the_servers_message_appears_beside_its_field(server: LiveServer, page) -> None:  # noqa: ANN001
    before = _total(server)
    posts = _open_form(server, page)
    # Inside the schema's range (0 to 100 m), outside this arena: only the server knows.
    destination = page.get_by_role("group", name="destination")
    destination.get_by_label("x", exact=True).fill("6")
    page.get_by_role("button", name="Launch experiment").click()
    error = destination.locator(":scope > .field-error")
    error.wait_for()
    assert "destination: (6.0, 4.25) is outside the 5.0 x 5.0 m arena" in error.inner_text()
    assert "outside the 5.0 x 5.0 m arena" in page.locator(".error-summary").inner_text()
    assert page.url == f"{server.url}/new" and len(posts) == 1
    assert _total(server) == before

    # Two learners with one label: the server names learners.3.label, shown on the fourth learner.
    destination.get_by_label("x", exact=True).fill("2.5")
    for _ in range(2):
        page.get_by_label("learner kind").select_option("random")
        page.get_by_role("button", name="Add learner").click()
    page.get_by_role("button", name="Launch experiment").click()
    fourth = page.get_by_role("group", name="Learner 4: random")
    label_error = fourth.get_by_role("textbox", name="label").locator("xpath=..").locator(".field-error")
    label_error.wait_for()
    assert "label 'random' is used twice" in label_error.inner_text()
    assert _total(server) == before


def test_the_page_checks_ranges_before_sending(server: LiveServer, page) -> None:  # noqa: ANN001
    before = _total(server)
    posts = _open_form(server, page)
    epsilon = page.get_by_role("group", name="Learner 1: neuroevolution").get_by_label("epsilon", exact=True)
    epsilon.fill("1.5")
    page.get_by_label("runs", exact=True).fill("0")
    page.get_by_role("button", name="Launch experiment").click()
    assert epsilon.get_attribute("aria-invalid") == "true"
    assert _message(page, epsilon) == "1.5 is out of range; allowed: 0 to 1"
    assert _message(page, page.get_by_label("runs", exact=True)) == "0 is out of range; allowed: 1 to 100"
    # The first bad field has the focus, so a keyboard user lands on it.
    assert page.evaluate("() => document.activeElement.closest('.field').querySelector('label').textContent") == "runs"
    assert posts == [] and _total(server) == before


def test_the_dashboard_works_from_the_keyboard(server: LiveServer, page) -> None:  # noqa: ANN001
    page.goto(server.url)
    page.keyboard.press("Tab")
    assert page.evaluate("() => document.activeElement.textContent") == "Skip to content"
    for _ in range(10):  # past the skip link and the brand, to the navigation's New experiment
        page.keyboard.press("Tab")
        if page.evaluate("() => document.activeElement.textContent") == "New experiment":
            break
    outline = page.evaluate("() => getComputedStyle(document.activeElement).outlineStyle")
    assert outline != "none", "the focused link shows no focus ring"
    page.keyboard.press("Enter")
    page.wait_for_url(f"{server.url}/new")
    page.get_by_label("preset", exact=True).focus()
    page.keyboard.press("ArrowDown")  # a native select: the keyboard changes the preset
    assert page.get_by_label("preset", exact=True).input_value() != "no-obstacles"
    page.get_by_label("runs", exact=True).focus()
    page.keyboard.press("Control+A")
    page.keyboard.type("0")
    page.keyboard.press("Enter")  # submits the form, which refuses and says why beside the field
    assert _message(page, page.get_by_label("runs", exact=True)).startswith("0 is out of range")


def test_a_preset_parameter_redraws_the_world_and_is_sent_as_such(server: LiveServer, page) -> None:  # noqa: ANN001
    _open_form(server, page)
    page.get_by_label("preset", exact=True).select_option("density")
    obstacles = page.get_by_label("obstacles", exact=True)
    layout = page.get_by_label("obstacles (JSON list)", exact=True)
    page.wait_for_function("() => document.querySelector('#preset').value === 'density'")
    from playwright.sync_api import expect

    expect(obstacles).to_have_value("15")  # the density form is drawn after its preset's defaults arrive
    obstacles.fill("21")
    obstacles.dispatch_event("change")
    assert _message(page, obstacles) == "21 is out of range; allowed: 0 to 20"
    page.get_by_role("group", name="noise").get_by_label("level", exact=True).fill("0.1")
    obstacles.fill("4")
    obstacles.dispatch_event("change")  # the world of density with 4 obstacles, the noise change kept
    page.wait_for_function("(el) => JSON.parse(el.value || '[]').length === 4", arg=layout.element_handle())
    assert page.get_by_role("group", name="noise").get_by_label("level", exact=True).input_value() == "0.1"
    assert len(json.loads(layout.input_value())) == 4
    page.get_by_role("button", name="Launch experiment").click()
    page.wait_for_url(f"{server.url}/experiments/*")
    created = server.experiment(int(page.url.rsplit("/", 1)[1]))
    assert created["config"]["scenario_request"] == {
        "preset": "density", "parameters": {"obstacles": 4}, "noise": {"level": 0.1}
    }  # fmt: skip
    assert len(created["config"]["scenario"]["obstacles"]) == 4
    server.post(f"/api/experiments/{created['id']}/cancel")


def test_a_change_made_while_a_preset_parameter_loads_is_kept(server: LiveServer, page) -> None:  # noqa: ANN001
    # The preview of a new parameter takes a moment (here 1.5 s, as on a busy server); a field changed meanwhile
    # must stay changed when the new world arrives, not be put back to what it was when the preview was asked.
    import time

    from playwright.sync_api import expect

    _open_form(server, page)
    page.get_by_label("preset", exact=True).select_option("density")
    obstacles = page.get_by_label("obstacles", exact=True)
    layout = page.get_by_label("obstacles (JSON list)", exact=True)
    page.wait_for_function("(el) => JSON.parse(el.value || '[]').length === 15", arg=layout.element_handle())

    def slowly(route) -> None:  # noqa: ANN001
        time.sleep(1.5)
        route.continue_()

    page.route("**/api/scenario-preview", slowly)
    obstacles.fill("4")
    obstacles.dispatch_event("change")  # asks for the world of density with 4 obstacles
    level = page.get_by_role("group", name="noise").get_by_label("level", exact=True)
    level.fill("0.1")  # while it is on its way
    level.dispatch_event("change")
    page.wait_for_function("(el) => JSON.parse(el.value || '[]').length === 4", arg=layout.element_handle())
    expect(level).to_have_value("0.1")


def test_hints_show_limits_as_they_are_and_code_as_code(server: LiveServer, page) -> None:  # noqa: ANN001
    _open_form(server, page)
    page.locator("#main details").evaluate_all("ds => ds.forEach(d => d.open = true)")  # every field's hint shown
    # 2^63 is exact in a double, but its shortest decimal is not: the page prints the schema's limit digit for digit.
    seed = page.get_by_label("seed", exact=True)
    hint = page.locator(f"#{seed.get_attribute('aria-describedby').split()[0]}").inner_text()
    assert "less than 9223372036854775808" in hint, hint
    hints = page.locator(".hint").all_inner_texts()
    assert hints and not [h for h in hints if "`" in h], "a schema's `code` shows as code, not as backticks"
    assert page.locator(".hint code").count() > 0
