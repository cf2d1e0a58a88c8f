"""pymunk's internals, behind sim/chipmunk.py: present in the installed pymunk, and a clear failure when one moves.

The adapter's check runs when sim.chipmunk is imported; here it runs again against the installed pymunk, and
against a pymunk made to look moved, one thing at a time, to show that each is noticed and named. The native
engine compares its own copy of cpContactPointSet with pymunk's when it is built.
"""

from __future__ import annotations

import pytest

from sim import chipmunk, native
from sim.chipmunk import ChipmunkInternalsMoved
from sim.episode import Simulator
from sim.presets import load_preset


def test_the_installed_pymunk_has_what_the_engines_use() -> None:
    chipmunk.check()
    assert set(chipmunk.addresses()) == set(chipmunk.ENGINE_FUNCTIONS)
    assert all(address > 0 for address in chipmunk.addresses().values())


def test_another_major_version_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(chipmunk, "PYMUNK_VERSION", "8.0.0")
    with pytest.raises(ChipmunkInternalsMoved, match="pymunk 7.x"):
        chipmunk.check()


def test_a_function_of_another_type_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    functions = dict(chipmunk.ENGINE_FUNCTIONS, cpBodyGetAngle="float(*)(struct cpBody *)")
    monkeypatch.setattr(chipmunk, "ENGINE_FUNCTIONS", functions)
    with pytest.raises(ChipmunkInternalsMoved, match=r"cpBodyGetAngle is not where.*double\(\*\)\(struct cpBody \*\)"):
        chipmunk.check()


def test_a_missing_function_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(chipmunk, "ENGINE_FUNCTIONS", dict(chipmunk.ENGINE_FUNCTIONS, cpNoSuchThing="void(*)(void)"))
    with pytest.raises(ChipmunkInternalsMoved, match="cpNoSuchThing .*absent"):
        chipmunk.check()


def test_a_moved_handle_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    import pymunk

    handles = dict(chipmunk.HANDLES)
    handles[pymunk.Body] = ("_cp_body", "cpBody *")
    monkeypatch.setattr(chipmunk, "HANDLES", handles)
    with pytest.raises(ChipmunkInternalsMoved, match="Body._cp_body .*absent"):
        chipmunk.check()


@pytest.mark.skipif(not native.available(), reason=f"native engine not built: {native.unavailable_reason()}")
@pytest.mark.parametrize("field", ["size", "points", "point_distance"])
def test_the_native_engine_refuses_a_contact_point_set_laid_out_otherwise(
    field: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    layout = chipmunk.contact_point_set_layout()
    moved = dict(layout, **{field: layout[field] + 8})
    monkeypatch.setattr(chipmunk, "contact_point_set_layout", lambda: moved)
    with pytest.raises(RuntimeError, match=f"cpContactPointSet: engine.h's copy has {field} {layout[field]}"):
        Simulator(load_preset("dense"), engine="native")
