"""No module reads another's underscore names: what a module keeps to itself can change without breaking others.

Read from the source with `ast`: an import of an underscore name, and any `something._name` whose `something`
is not the module's own `self` or `cls`. The third-party internals evonav cannot do without are each behind the
one adapter named below, which checks them where it starts (and in its test), so an upgrade that moves one
fails there, saying what moved.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("sim", "learners", "server", "migrations")

# Public names that start with an underscore: os._exit, and namedtuple's documented methods and fields.
PUBLIC = {"_exit", "_asdict", "_replace", "_fields", "_make", "_field_defaults"}
ADAPTERS = {
    # pymunk's cffi binding (and, by getattr, the Chipmunk handles the native engine steps), checked at import and
    # in tests/sim/test_chipmunk.py
    "sim/chipmunk.py": {"_chipmunk"},
    # viser's websocket server: sharing off, a client's request path, garbage collection (test_viser_adapter.py)
    "server/live/viser_adapter.py": {
        "_messages",
        "_websock_server",
        "_run_garbage_collector",
        "_incoming_handlers",
        "_live_connections",
    },
    # multiprocessing has no public way to stop this process's forkserver (stop_forkserver says how it is used)
    "learners/running/worker_start.py": {
        "_forkserver",
        "_lock",
        "_forkserver_pid",
        "_forkserver_alive_fd",
        "_forkserver_address",
    },
}


def private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__") and name not in PUBLIC


def reads(path: Path) -> list[str]:
    """Every underscore name `path` reads from elsewhere, as 'line: what'."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            found += [f"{node.lineno}: from {node.module} import {a.name}" for a in node.names if private(a.name)]
        elif isinstance(node, ast.Import):
            found += [f"{node.lineno}: import {a.name}" for a in node.names if any(map(private, a.name.split(".")))]
        elif isinstance(node, ast.Attribute) and private(node.attr):
            owner = node.value
            if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
                continue
            found.append(f"{node.lineno}: {ast.unparse(owner)}.{node.attr}")
    return found


def names(found: list[str]) -> set[str]:
    return {line.rsplit(".", 1)[-1].rsplit(" ", 1)[-1] for line in found}


def test_no_module_reads_another_modules_underscore_names() -> None:
    problems = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            found = reads(path)
            allowed = ADAPTERS.get(rel, set())
            problems += [f"{rel}:{line}" for line in found if names([line]) - allowed]
    assert not problems, "underscore names read from another module:\n" + "\n".join(problems)


def test_each_adapter_still_needs_what_it_is_allowed() -> None:
    # An allowance whose use has gone goes with it, so the list above stays the truth.
    for rel, allowed in ADAPTERS.items():
        used = names(reads(ROOT / rel))
        assert allowed <= used, f"{rel} no longer reads {sorted(allowed - used)}: take them out of ADAPTERS"
