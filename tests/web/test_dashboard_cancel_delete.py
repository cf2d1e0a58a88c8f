"""Cancel and delete from the experiment page: the buttons ask first, then the API does it."""

from __future__ import annotations

from gates import Gate
from server_harness import LiveServer, experiment_body

HOLD = 10  # both runs are held in flight there (the module's gate) until the cancel is through


def test_cancel_then_delete(server: LiveServer, module_gate: Gate, page) -> None:  # noqa: ANN001
    with module_gate.holding(HOLD):
        exp = server.create(experiment_body(name="long one", learners=[{"kind": "policy-gradient"}], episodes=40))
        module_gate.wait_held(HOLD, count=2)  # the harness's 2 workers: both runs
        page.goto(f"{server.url}/experiments/{exp['id']}")
        cancel = page.get_by_role("button", name="Cancel")
        page.wait_for_function("() => document.querySelector('.page-head .actions button')?.disabled === false")
        questions: list[str] = []
        page.once("dialog", lambda d: (questions.append(d.message), d.dismiss()))
        cancel.click()  # dismissed: nothing happens
        assert questions and server.experiment(exp["id"])["status"] == "running"
        page.once("dialog", lambda d: d.accept())
        cancel.click()
        page.locator(".page-head .badge", has_text="cancelled").wait_for()
    assert server.experiment(exp["id"])["status"] == "cancelled"
    runs = server.runs(exp["id"])
    assert [(r["status"], r["episodes_done"]) for r in runs] == [("cancelled", HOLD)] * 2, runs
    page.once("dialog", lambda d: d.accept())
    page.get_by_role("button", name="Delete").click()
    page.wait_for_url(f"{server.url}/")
    assert server.get(f"/api/experiments/{exp['id']}").status_code == 404
    assert page.locator(f"tr[data-id='{exp['id']}']").count() == 0
