"""A real browser: the watch page, Watch, and viser's 3D canvas drawing the run (WebGL, pixels that change).

Chromium from the system (/usr/bin/chromium, a Debian package; never a downloaded browser build). Skipped
when it is missing, unless EVONAV_REQUIRE_BROWSER=1.
"""

from __future__ import annotations

import io
import time
from typing import Any

import numpy as np
from gates import Gate
from server_harness import LiveServer, wait_until

# A run watched while it trains is paced by the test's gate (tests/gates.py): PACE s before each episode, so that it
# trains for at least EPISODES x PACE s (longer than every wait of the watching together), slowly enough that its
# worker records episodes for the viewer all along, and it is held before its last episode, so that it is still
# training whatever the page took, until the test releases it.
PACE = 0.2
EPISODES = 1500


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def canvas_drawing(page: Any, frame_selector: str, replay: bool = False) -> None:
    """viser's canvas inside the viewer's iframe is WebGL and draws a scene that moves; the page said it was
    loading until the canvas had drawn (its note lies over the viewer, so the screenshots wait for it to go).
    Chromium draws no frame of an iframe out of view, so the viewer is scrolled into view first.

    A replay plays its episode once and then holds the last frame; on a loaded machine the software renderer
    can take longer to draw its first frame than the episode lasts, so a replay is started again from its
    first step with the viewer's own "Play again" button before the pixels are compared."""
    page.locator(frame_selector).scroll_into_view_if_needed()
    wait_until(
        lambda: page.locator(".live-viewer-box[data-loading]").count() == 0, 90, "the viewer to say it has drawn"
    )
    assert page.locator(".live-viewer-box .live-loading").is_hidden()
    frame = page.frame_locator(frame_selector)
    canvas = frame.locator("canvas").first
    canvas.wait_for(state="visible", timeout=60_000)
    inner = next(f for f in page.frames if "/viser/" in f.url)
    webgl = inner.evaluate(
        "() => [...document.querySelectorAll('canvas')].some(c => !!(c.getContext('webgl2') || c.getContext('webgl')))"
    )
    assert webgl, "no WebGL canvas in the viewer"

    def scene_drawn() -> list[np.ndarray]:
        shot = pixels(canvas.screenshot())
        # More than a blank background: the floor, walls, obstacles and robot give many distinct colours.
        colours = len(np.unique(shot.reshape(-1, 3) // 8, axis=0))
        return [shot] if colours > 40 else []

    (first,) = wait_until(scene_drawn, 60, "the viewer's canvas to draw the scene", interval=1.0)
    if replay:
        frame.get_by_role("button", name="Play again").click()
        time.sleep(1.0)
        first = pixels(canvas.screenshot())
    # The scene moves: within a few seconds (an episode that ends with the robot pressed against an obstacle
    # moves little until the next one starts), enough of the canvas changes.
    changed = 0.0
    deadline = time.monotonic() + 15.0
    while changed <= 0.0005 and time.monotonic() < deadline:
        time.sleep(1.0)
        later = pixels(canvas.screenshot())
        changed = np.mean(np.any(np.abs(later - first) > 24, axis=2))
    assert changed > 0.0005, f"the scene did not move in 15 s ({changed:.5f} of the pixels changed)"


def click_curve(page: Any, chart_id: str, role: str, index: str) -> float:
    """Click point `index` (a JS expression of `trace`) of the plotly trace whose meta.role is `role`; wait for
    the viewer to replay an episode. Returns the point's episode (its x). While a run trains the chart redraws
    and its axis refits, so a point can move between finding it and the click: as a user would, click again
    where it is now, until the replay starts."""
    locate = f"""() => {{
        const gd = document.getElementById("{chart_id}");
        const trace = gd._fullData.find((t) => t.meta && t.meta.role === "{role}");
        const i = {index};
        const box = gd.querySelector(".nsewdrag").getBoundingClientRect();
        const fl = gd._fullLayout;
        return [box.left + fl.xaxis.l2p(trace.x[i]), box.top + fl.yaxis.l2p(trace.y[i]), trace.x[i]];
    }}"""
    replaying = lambda: "/episode/" in (page.locator("iframe.live-viewer").get_attribute("src") or "")  # noqa: E731
    deadline = time.monotonic() + 30
    while True:
        where = page.evaluate(locate)
        page.mouse.move(where[0], where[1])
        page.mouse.click(where[0], where[1])
        try:
            wait_until(replaying, 5, "the click to replay an episode")
            return where[2]
        except AssertionError:
            if time.monotonic() > deadline:
                raise


def test_the_watch_page_watches_a_run_in_3d(trained: tuple[LiveServer, dict], browser: Any) -> None:
    server, exp = trained
    run = next(r for r in server.runs(exp["id"]) if r["kind"] == "neuroevolution")
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    try:
        page.goto(f"{server.url}/live/?experiment={exp['id']}")
        page.locator("#live-run option").first.wait_for(state="attached", timeout=30_000)
        page.select_option("#live-learner", "neuroevolution")
        page.select_option("#live-run", str(run["id"]))
        page.click("#live-watch")
        assert page.locator("iframe.live-viewer").get_attribute("src") == f"/viser/run/{run['id']}/"
        assert page.locator(".live-viewer-box .live-loading").is_visible()  # until viser's first frames
        canvas_drawing(page, "iframe.live-viewer")
        # The learning curve is a chart with axes (plotly, as on the dashboard); a click on it replays that
        # episode, with its downloads.
        chart = page.locator("#live-curve")
        chart.locator(".main-svg").first.wait_for(timeout=30_000)
        wait_until(lambda: int(chart.get_attribute("data-draws") or 0) >= 1, 30, "the curve to draw")
        assert chart.locator(".xtitle").text_content() == "episode" and chart.locator(".ytitle").text_content()
        assert chart.locator(".xtick").count() > 1 and chart.locator(".ytick").count() > 1
        chart.scroll_into_view_if_needed()
        click_curve(page, "live-curve", "run", "trace.x.length - 1")
        src = page.locator("iframe.live-viewer").get_attribute("src")
        assert src.startswith(f"/viser/run/{run['id']}/episode/"), src
        href = page.locator("#live-downloads a").first.get_attribute("href")
        assert server.get(href).status_code == 200
    finally:
        page.close()


def test_the_experiment_page_watches_a_training_run_and_a_curve_click_replays_its_episode(
    live_server, gate: Gate, browser: Any
) -> None:
    server: LiveServer = live_server(test_gate_dir=gate.pace(PACE).hold(EPISODES - 1).directory)
    exp = server.create(
        {
            "name": "browser: watch while it trains",
            "scenario": {"preset": "dense"},
            "learners": [{"kind": "neuroevolution"}],
            "episodes": EPISODES,
            "runs": 1,
            "seed": 1,
            "eval_every": 0,
        }
    )
    run = wait_until(
        lambda: next((r for r in server.runs(exp["id"]) if r["status"] == "running"), None), 60, "the run to start"
    )
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    try:
        page.goto(f"{server.url}/experiments/{exp['id']}")
        page.locator("#live-run option").first.wait_for(state="attached", timeout=30_000)
        page.select_option("#live-run", str(run["id"]))
        page.click("#live-watch")
        assert page.locator("iframe.live-viewer").get_attribute("src") == f"/viser/run/{run['id']}/"
        canvas_drawing(page, "iframe.live-viewer")
        wait_until(lambda: server.get("/api/live").json()["watched_runs"] == [run["id"]], 30, "the run watched")
        assert server.experiment(exp["id"])["status"] == "running"

        # A click on a point of the dashboard's learning curve replays that episode of the picked run.
        chart = page.locator("#curves-chart")
        chart.locator(".main-svg").first.wait_for(timeout=30_000)
        wait_until(lambda: int(chart.get_attribute("data-draws") or 0) >= 1, 30, "the curve to draw")
        page.wait_for_function(  # the point clicked below is drawn (the chart redraws as the run trains)
            "() => document.getElementById('curves-chart').data.find(t => t.meta.role === 'mean')?.x.length > 1",
            timeout=30_000,
        )
        chart.scroll_into_view_if_needed()  # the viewer's screenshots scrolled the page down to it
        # An early episode: long enough to be seen moving (a trained robot is home in 10 s).
        clicked = click_curve(page, "curves-chart", "mean", "1")
        src = page.locator("iframe.live-viewer").get_attribute("src")
        episode = int(src.rstrip("/").rsplit("/", 1)[1])
        assert src == f"/viser/run/{run['id']}/episode/{episode}/"
        assert abs(episode - clicked) <= 1 + server.experiment(exp["id"])["episodes"] // 400
        canvas_drawing(page, "iframe.live-viewer", replay=True)
        # Leaving the page leaves nothing behind.
        page.goto(f"{server.url}/")
        wait_until(lambda: server.get("/api/live").json()["viewers"] == 0, 30, "the viewers to go")
        assert server.get("/api/live").json()["watched_runs"] == []
    finally:
        page.close()
    # Released, the watched run trains to its end as any run does.
    gate.release()
    assert server.wait_status(exp["id"], {"done", "failed"}, timeout=120)["status"] == "done"
    (run,) = server.runs(exp["id"])
    assert run["episodes_done"] == EPISODES and run["attempts"] == 1
