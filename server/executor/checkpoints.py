"""Is a stored checkpoint one this run can resume from? Checked before a run is given to a worker.

A checkpoint can be unusable: cut short (a truncated row, JSON that does not parse), damaged, or written by
another version of evonav whose learner keeps other state. Resuming from it would fail the run (or worse, train
on from garbage), and a run that fails the same way at every start would loop. So the recorder checks it when
it claims the run: it must parse, say an episode of this run, and have exactly the shape of the state a fresh
learner of this run's kind and parameters keeps (the same keys, lists of the same lengths), and the learner must
load it. Only the latest checkpoint of a run is stored, so a bad one means starting over from episode 0; the
recorder notes that on the run (its incidents) and deletes the checkpoint, so it is tried once, never again.
"""

from __future__ import annotations

import json
from typing import Any

from learners.algorithms.registry import learner_params, make_learner
from learners.running.training import RunSpec, learner_rng


def check(spec: RunSpec, raw: str | None) -> tuple[dict[str, Any] | None, str | None]:
    """(the checkpoint, None) when `raw` (the stored JSON) can resume `spec`; (None, why not) otherwise."""
    try:
        state = json.loads(raw) if raw is not None else None
    except ValueError as e:
        return None, f"it is not readable JSON ({e})"
    if not isinstance(state, dict) or set(state) != {"episode", "learner"}:
        keys = sorted(state) if isinstance(state, dict) else type(state).__name__
        return None, f"it is not a checkpoint (it has {keys}; a checkpoint has episode and learner)"
    episode = state["episode"]
    if type(episode) is not int or not 0 < episode <= spec.episodes:
        return None, f"its episode {episode!r} is not one of this run's (1 to {spec.episodes})"
    fresh = make_learner(spec.learner, learner_params(spec.learner, spec.learner_params), learner_rng(spec.seed))
    mismatch = _mismatch(fresh.state_dict(), state["learner"], "learner")
    if mismatch is not None:
        return None, f"its {mismatch} (another version's checkpoint, or a damaged one)"
    try:
        fresh.load_state_dict(state["learner"])
    except Exception as e:  # anything the learner's own loading refuses
        return None, f"the {spec.learner} learner cannot load it ({type(e).__name__}: {e})"
    return state, None


def _mismatch(expected: Any, found: Any, where: str) -> str | None:
    """Where `found` differs in shape from `expected` (None: the same keys, lengths and kinds of value)."""
    if expected is None or found is None:
        return None  # optional state (a mutant not drawn yet, an unevaluated fitness) may be either
    if isinstance(expected, dict):
        if not isinstance(found, dict):
            return f"{where} is not an object"
        if set(expected) != set(found):
            missing, extra = sorted(set(expected) - set(found)), sorted(set(found) - set(expected))
            return f"{where} has other fields (missing {missing}, unknown {extra})"
        for key in expected:
            m = _mismatch(expected[key], found[key], f"{where}.{key}")
            if m is not None:
                return m
        return None
    if isinstance(expected, list):
        if not isinstance(found, list):
            return f"{where} is not a list"
        if len(expected) != len(found):
            return f"{where} has {len(found)} entries, not {len(expected)}"
        for i, (e, f) in enumerate(zip(expected, found, strict=True)):
            m = _mismatch(e, f, f"{where}[{i}]")
            if m is not None:
                return m
        return None
    number = (int, float)
    if isinstance(expected, number) and not isinstance(expected, bool):
        ok = isinstance(found, number) and not isinstance(found, bool)
    else:
        ok = type(found) is type(expected)
    return None if ok else f"{where} is {type(found).__name__}, not {type(expected).__name__}"
