"""Holding runs before a chosen episode until released: how the test suite keeps a run in flight.

A test that needs a run to be training while it acts (cancels it, kills its worker, fills the disk under it,
watches it) cannot count on the run being long: each time the engine got faster, a "long enough" episode count
stopped being long enough on some machine. So the suite holds the run instead. With `EVONAV_TEST_GATE_DIR`
naming a directory, every run, in every runner (the service's workers and Ray tasks, which the command line
drives too: all train through learners.running.training.execute), looks there before each episode:

- a file `hold-K` there holds every run before its episode K (0-based: after K episodes have been trained)
  until the file is removed. A run resumed from a checkpoint before K is held at K again while the file stays;
- a held run has first reported every episode before K (its events are sent, not kept back), so what a test
  sees of a held run is exact. It takes no checkpoint of its own: a run killed while held resumes from its last
  regular checkpoint and trains again what came after it, as any killed run does;
- while it is held, the run keeps a file `held-K-<pid>` in the directory (pid: its process's id), removed
  when it goes on, so a test can wait until a run is held;
- a held run still stops when asked (a cancel, the server's shutdown, an orphaned worker), as an unheld one
  does before each episode;
- a file `pace` there, holding a number of seconds, makes every run wait that long before each episode: a run
  that trains slowly but steadily, for a test that watches episodes go by. Removing it restores full speed.

Only the timing is held: the code paths under test are the real ones, and a held run's episodes are those of
an unheld one. The variable is the test harness's (tests/gates.py); unset, as in every deployment, `execute`
has no gate and pays nothing for it.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

ENV = "EVONAV_TEST_GATE_DIR"
POLL_S = 0.02  # how often a held run looks whether it was released or asked to stop


class EpisodeGate:
    """The holds in one directory (see the module's docstring)."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory

    @classmethod
    def from_environment(cls) -> EpisodeGate | None:
        value = os.environ.get(ENV, "")
        return cls(Path(value)) if value else None

    def before_episode(self, episode: int, should_stop: Callable[[], bool], report: Callable[[], None]) -> None:
        """What a run does before `episode`: wait out the pace, and while a hold stands there, `report` (send every
        episode trained so far) and wait."""
        pace = self.pace()
        if pace > 0:
            time.sleep(pace)
        if self.holds(episode):
            report()
            self.wait(episode, should_stop)

    def pace(self) -> float:
        """The seconds a run waits before each episode (0: none, or an unreadable file)."""
        try:
            return max(0.0, float((self.directory / "pace").read_text()))
        except (OSError, ValueError):
            return 0.0

    def holds(self, episode: int) -> bool:
        """Whether a run is to be held before episode `episode` (one stat of a file: cheap enough per episode)."""
        return (self.directory / f"hold-{episode}").exists()

    def wait(self, episode: int, should_stop: Callable[[], bool]) -> None:
        """Wait while the hold before `episode` stands, or until `should_stop` says to stop."""
        hold = self.directory / f"hold-{episode}"
        held = self.directory / f"held-{episode}-{os.getpid()}"
        held.touch()
        try:
            while hold.exists() and not should_stop():
                time.sleep(POLL_S)
        finally:
            held.unlink(missing_ok=True)
