"""A worker's events go to the server several at a time (server/executor/outbox.py): held, never lost or reordered.

An `Outbox` sends what it holds at every checkpoint and at a run's end, and when the oldest event has waited its
time; whatever it sends, in order, is exactly what `execute` reported. Through the local executor the server
still sees one event at a time, and a worker killed with events held resumes with every episode stored once
(tests/server/test_durability.py kills workers mid-run too).
"""

from __future__ import annotations

import time

from test_local_executor import make_executor, run_spec, until  # noqa: F401 (a fixture)

from learners.running.curve_arrays import CurveArrays
from learners.running.events import Checkpoint, CurvePoints, Done, EpisodePoint, EpisodeReplay, EvaluationPoint
from learners.running.training import RunSpec, execute
from server.executor.events import Exited, Started
from server.executor.outbox import Outbox, StopCheck
from sim.presets import load_preset


def points(first: int, n: int = 5) -> CurvePoints:
    pts = tuple(EpisodePoint(k, -1.0, False, 1.0, 1.0, 0.0, 0.0) for k in range(first, first + n))
    return CurvePoints(pts, tuple(EpisodeReplay(k, [0.5, float(k)], None) for k in range(first, first + n)))


def plain(events: list) -> list:
    """Events as comparable text, each curve point on its own (repr: a NaN equals a NaN), whether it came in a
    `CurvePoints` or, as the outbox sends it, in a `CurveArrays` of several."""
    out = []
    for e in events:
        if isinstance(e, (CurvePoints, CurveArrays)):
            out += [repr((p, r)) for p, r in zip(e.points, e.replays, strict=True)]
        else:
            out.append(repr(e))
    return out


def test_events_are_held_until_a_checkpoint_or_the_end_and_sent_in_order() -> None:
    sent: list[list] = []
    outbox = Outbox(sent.append, every_s=60.0)
    outbox(points(0))
    assert [plain(m) for m in sent] == [plain([points(0)])]  # a run's first event goes at once
    outbox(EvaluationPoint(5, -1.0, 0.0, 0.0))
    outbox(points(5))
    assert len(sent) == 1  # nothing is due yet
    outbox(Checkpoint(10, {"episode": 10}))
    assert plain(sent[1]) == plain([EvaluationPoint(5, -1.0, 0.0, 0.0), points(5), Checkpoint(10, {"episode": 10})])
    outbox(points(10))
    outbox(Done(15, None))
    assert plain(sent[2]) == plain([points(10), Done(15, None)])
    assert all(
        isinstance(e, CurveArrays) for m in sent for e in m if not isinstance(e, (EvaluationPoint, Checkpoint, Done))
    )
    outbox.flush()
    assert len(sent) == 3  # nothing held: nothing (not an empty list) is sent


def test_events_go_with_the_first_that_comes_long_enough_after_the_last_send() -> None:
    sent: list[list] = []
    outbox = Outbox(sent.append, every_s=0.05)
    outbox(points(0))
    outbox(points(5))
    assert [plain(m) for m in sent] == [plain([points(0)])]
    time.sleep(0.06)
    outbox(points(10))  # the wait is over: it takes what was held with it
    assert plain(sent[1]) == plain([points(5), points(10)]) and len(sent[1]) == 1  # one CurveArrays of both
    time.sleep(0.06)
    outbox(points(15))  # a slow learner's events, further apart than every_s, each go at once
    assert [plain(m) for m in sent[2:]] == [plain([points(15)])]
    outbox(points(20))
    outbox.flush()  # what a stopped run's worker does before it says Stopped
    assert [plain(m) for m in sent[3:]] == [plain([points(20)])]


def test_what_the_outbox_sends_is_exactly_what_execute_reported() -> None:
    spec = RunSpec(learner="neuroevolution", scenario=load_preset("dense"), episodes=230, seed=3, eval_every=20,
                   checkpoint_every=50)  # fmt: skip
    direct: list = []
    execute(spec, direct.append, batch=7)
    sent: list[list] = []
    outbox = Outbox(sent.append, every_s=60.0)
    execute(spec, outbox, batch=7)
    outbox.flush()
    assert plain([e for message in sent for e in message]) == plain(direct)
    # Curve points travel as arrays, a run of consecutive CurvePoints as one CurveArrays, in their place.
    assert not any(isinstance(e, CurvePoints) for message in sent for e in message)
    # After the first, every message but the last ends with a checkpoint: none is held back from its points.
    assert all(isinstance(message[-1], Checkpoint) for message in sent[1:-1])
    assert isinstance(sent[-1][-1], Done) and len(sent) == 1 + 230 // 50 + 1


class FakeServer:
    def __init__(self) -> None:
        self.alive, self.asked = True, 0

    def is_alive(self) -> bool:
        self.asked += 1
        return self.alive


class FakeFlag:
    def __init__(self) -> None:
        self.set = False

    def is_set(self) -> bool:
        return self.set


def test_stop_check_sees_the_flag_at_once_and_a_dead_server_within_its_period() -> None:
    flag, server = FakeFlag(), FakeServer()
    check = StopCheck(flag, server, every_s=0.05)  # type: ignore[arg-type]
    assert not any(check() for _ in range(1000))
    assert server.asked == 1  # the sentinel was polled once, not once an episode
    flag.set = True
    assert check()
    flag.set, server.alive = False, False
    deadline = time.monotonic() + 2.0
    while not check():
        assert time.monotonic() < deadline, "a dead server was never noticed"
    assert StopCheck(FakeFlag(), None)() is False  # a worker with no parent process to watch  # type: ignore[arg-type]


def test_the_executor_hands_the_supervisor_one_event_at_a_time(make_executor) -> None:  # noqa: F811
    executor = make_executor()
    executor.submit(1, run_spec(episodes=12), None)
    seen = [e for _, e in until(executor, 1, Exited)]
    assert isinstance(seen[0], Started) and isinstance(seen[-2], Done) and isinstance(seen[-1], Exited)
    curve = [p.episode for e in seen if isinstance(e, CurveArrays) for p in e.points]
    assert curve == list(range(12))
