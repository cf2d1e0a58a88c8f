"""The test harness's gate (learners/running/gate.py) in learners.running.training.execute: a held run has reported
everything before the hold, waits until released or asked to stop, and trains the episodes an unheld run trains."""

from __future__ import annotations

import os
import threading
import time

import pytest
from gates import Gate

from learners.running.events import Checkpoint, CurvePoints, Done
from learners.running.training import RunSpec, execute
from sim.presets import load_preset

SPEC = RunSpec(learner="neuroevolution", scenario=load_preset("no-obstacles"), episodes=30, seed=4, eval_every=0,
               checkpoint_every=10)  # fmt: skip


class Emit:
    """An emit that keeps events back until flushed, as the worker's Outbox does."""

    def __init__(self) -> None:
        self.kept: list = []
        self.sent: list = []

    def __call__(self, event) -> None:  # noqa: ANN001
        self.kept.append(event)

    def flush(self) -> None:
        self.sent += self.kept
        self.kept = []


def objectives(events: list) -> list[float]:
    return [p.objective for e in events if isinstance(e, CurvePoints) for p in e.points]


def trained(events: list) -> int:
    return sum(len(e.points) for e in events if isinstance(e, CurvePoints))


def test_a_held_run_reports_what_came_before_waits_and_goes_on_as_an_unheld_one(
    gate: Gate, monkeypatch: pytest.MonkeyPatch
) -> None:
    unheld: list = []
    execute(SPEC, unheld.append)
    monkeypatch.setenv(*gate.env.popitem())
    emit = Emit()
    seen: dict[str, object] = {}

    def look_then_release() -> None:
        seen["held"] = gate.wait_held(15, timeout=60)
        seen["sent"] = trained(emit.sent)  # what the run had sent when it was seen held
        time.sleep(0.3)
        seen["still"] = trained(emit.sent + emit.kept)  # it trained nothing while held
        gate.release(15)

    looker = threading.Thread(target=look_then_release)
    looker.start()
    gate.hold(15)
    assert execute(SPEC, emit, batch=4)
    looker.join()
    emit.flush()
    assert seen == {"held": [os.getpid()], "sent": 15, "still": 15}
    assert not list(gate.directory.glob("held-*"))  # its marker went with the hold
    assert objectives(emit.sent) == objectives(unheld)  # only the timing was held
    # no checkpoint of the gate's own: only the regular ones, at 10 and 20
    assert [e.episode for e in emit.sent if isinstance(e, Checkpoint)] == [10, 20]


def test_a_held_run_still_stops_when_asked(gate: Gate, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(*gate.env.popitem())
    gate.hold(5)
    stop = threading.Event()
    threading.Timer(0.3, stop.set).start()
    events: list = []
    t0 = time.monotonic()
    assert execute(SPEC, events.append, should_stop=stop.is_set) is False
    assert time.monotonic() - t0 < 10
    assert trained(events) == 5
    assert isinstance(events[-1], Checkpoint) and events[-1].episode == 5  # a stop checkpoints, as always
    assert not any(isinstance(e, Done) for e in events)


def test_a_pace_slows_every_episode_and_its_removal_restores_full_speed(
    gate: Gate, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(*gate.env.popitem())
    gate.pace(0.05)
    t0 = time.monotonic()
    execute(SPEC.model_copy(update={"episodes": 10}), lambda e: None)
    assert time.monotonic() - t0 >= 10 * 0.05  # a lower bound, whatever the machine
    gate.pace(0)
    assert not (gate.directory / "pace").exists()
