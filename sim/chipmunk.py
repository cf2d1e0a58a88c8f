"""pymunk behind one module: the only place that uses what pymunk does not offer publicly, and the check that it
is still there.

Both engines call Chipmunk, pymunk's compiled physics, without pymunk's Python layers: the reference engine per
control step (sim/physics.py: the body's pose and velocity, a pairwise contact test), the native engine for the
whole episode (sim/native: the same functions through their addresses). That needs four things pymunk (7.x)
keeps private:

- `lib`, `ffi`: its cffi binding of Chipmunk (`pymunk._chipmunk`), whose functions the engines call;
- `handle`: the Chipmunk object under a pymunk Space, Body or Shape (`_space`, `_body`, `_shape`);
- `addresses`: where the functions the native engine calls are, with the C types it declares for them
  (sim/native/engine.h);
- `contact_point_set_layout`: the layout of cpContactPointSet, which engine.h copies by hand; the engine
  compares it with its own copy when it is built.

`check` tries each of them and raises `ChipmunkInternalsMoved`, naming what moved, in which pymunk, and what it
is for. It runs when this module is imported, so a pymunk that moved one fails at the first simulator, plainly,
instead of as a wrong number or a crash inside C; tests/sim/test_chipmunk.py runs it against the installed one.
"""

from __future__ import annotations

import pymunk

PYMUNK_VERSION = pymunk.version
SUPPORTED_MAJOR = 7  # pyproject.toml: pymunk>=7.0,<8
ADAPTER = "sim/chipmunk.py"

# The functions the native engine calls, each with the C type engine.h's Chipmunk struct declares for it.
ENGINE_FUNCTIONS = {
    "cpSpaceStep": "void(*)(struct cpSpace *, double)",
    "cpBodyGetAngle": "double(*)(struct cpBody *)",
    "cpBodySetVelocity": "void(*)(struct cpBody *, struct cpVect)",
    "cpBodySetAngularVelocity": "void(*)(struct cpBody *, double)",
    "cpBodyGetPosition": "struct cpVect(*)(struct cpBody *)",
    "cpShapesCollide": "struct cpContactPointSet(*)(struct cpShape *, struct cpShape *)",
    "cpSpaceShapeQuery": (
        "unsigned char(*)(struct cpSpace *, struct cpShape *, "
        "void(*)(struct cpShape *, struct cpContactPointSet *, void *), void *)"
    ),
    "cpShapeGetCollisionType": "uintptr_t(*)(struct cpShape *)",
}
# Where pymunk keeps each object's Chipmunk handle, and its C type.
HANDLES = {
    pymunk.Space: ("_space", "cpSpace *"),
    pymunk.Body: ("_body", "cpBody *"),
    pymunk.Shape: ("_shape", "cpShape *"),
}


class ChipmunkInternalsMoved(RuntimeError):
    """pymunk changed where evonav's engines reach into it; the message names what and why."""

    def __init__(self, what: str, purpose: str, detail: str) -> None:
        super().__init__(
            f"pymunk {PYMUNK_VERSION}: {what} is not where the episode engines expect it ({detail}); it is needed "
            f"to {purpose}. Adapt {ADAPTER} (the one module that uses pymunk's internals) and sim/native/engine.h "
            "to this pymunk, or install the pymunk pyproject.toml allows."
        )


def _binding():
    try:
        from pymunk import _chipmunk
    except ImportError as e:
        raise ChipmunkInternalsMoved("pymunk._chipmunk", "call Chipmunk without pymunk's Python layers", str(e)) from e
    return _chipmunk.ffi, _chipmunk.lib


ffi, lib = _binding()


def handle(obj: pymunk.Space | pymunk.Body | pymunk.Shape):
    """The Chipmunk object (cffi pointer) under a pymunk Space, Body or Shape."""
    for kind, (name, _) in HANDLES.items():
        if isinstance(obj, kind):
            return getattr(obj, name)
    raise TypeError(f"not a pymunk Space, Body or Shape: {type(obj).__name__}")


def address(pointer) -> int:
    """A cffi pointer (a handle, a function) as an integer, the form the native engine takes."""
    return int(ffi.cast("uintptr_t", pointer))


def addresses() -> dict[str, int]:
    """The address of each function the native engine calls, by name."""
    return {name: address(ffi.addressof(lib, name)) for name in ENGINE_FUNCTIONS}


def contact_point_set_layout() -> dict[str, int]:
    """cpContactPointSet's size and field offsets in bytes, as this pymunk's Chipmunk lays it out."""
    point = ffi.typeof("struct cpContactPointSet").fields[2][1].type.item
    return {
        "size": ffi.sizeof("cpContactPointSet"),
        "normal": ffi.offsetof("cpContactPointSet", "normal"),
        "points": ffi.offsetof("cpContactPointSet", "points"),
        "point_size": ffi.sizeof(point),
        "point_b": ffi.offsetof(point, "pointB"),
        "point_distance": ffi.offsetof(point, "distance"),
    }


def check() -> None:
    """Raise ChipmunkInternalsMoved unless everything the engines use of pymunk is where they expect it."""
    major = int(str(PYMUNK_VERSION).split(".")[0])
    if major != SUPPORTED_MAJOR:
        raise ChipmunkInternalsMoved(
            f"pymunk {SUPPORTED_MAJOR}.x", "use the Chipmunk binding this adapter was written for", f"found {major}"
        )
    for name, wanted in ENGINE_FUNCTIONS.items():
        found = getattr(lib, name, None)
        if found is None:
            raise ChipmunkInternalsMoved(name, "step the world and test contacts", "absent from pymunk._chipmunk")
        declared = ffi.getctype(ffi.typeof(found))
        if declared.replace(" ", "") != wanted.replace(" ", ""):
            raise ChipmunkInternalsMoved(name, "call it from the native engine", f"its type is {declared}")
    space = pymunk.Space()
    body = pymunk.Body(1.0, 1.0)
    for obj in (space, body, pymunk.Circle(body, 1.0)):
        name, ctype = next(v for k, v in HANDLES.items() if isinstance(obj, k))
        found = getattr(obj, name, None)
        if found is None or ffi.typeof(found) is not ffi.typeof(ctype):
            detail = "absent" if found is None else f"of type {ffi.getctype(ffi.typeof(found))}"
            raise ChipmunkInternalsMoved(f"{type(obj).__name__}.{name}", "hand its Chipmunk object to C", detail)
    try:
        contact_point_set_layout()
    except (AttributeError, IndexError, KeyError, TypeError, ValueError) as e:
        raise ChipmunkInternalsMoved("cpContactPointSet", "read a contact's points in C", str(e)) from e


check()
