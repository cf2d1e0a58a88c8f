"""The Python tree's imports run one way: no module imports, through any chain, a module that imports it.

Every import counts, wherever it stands: at the top, inside a function (a lazy import is still a dependency, and
one made lazy to dodge a loop hides the loop), and under `if TYPE_CHECKING:` (a type is part of the contract
between two modules). The graph is read from the source with `ast`, so nothing is imported to build it.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("sim", "learners", "server", "migrations")

# The loops known today, each with what will end it. The test fails when a loop is added, and also when one of these
# ends, so that its line here goes with it.
KNOWN_LOOPS: set[frozenset[str]] = set()


def modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project's modules that module `name` imports, anywhere in it."""

    def resolve(dotted: str) -> str | None:
        while dotted and dotted not in known:
            dotted = dotted.rpartition(".")[0]
        return dotted or None

    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [resolve(alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, *([node.module] if node.module else [])])
            # `from package import module` names a module; `from module import name`, the module itself
            targets = [resolve(f"{base}.{alias.name}") or resolve(base) for alias in node.names]
        else:
            continue
        out |= {t for t in targets if t is not None and t != name}
    return out


def loops(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, without recursion)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(frozenset(component))
    return found


def test_no_module_imports_itself_through_another() -> None:
    known = modules()
    graph = {name: imports(name, path, known) for name, path in known.items()}
    assert len(graph) > 150 and "learners.running.training" in graph["server.executor.worker"]  # the graph was read
    found = set(loops(graph))
    new = [sorted(loop) for loop in found - KNOWN_LOOPS]
    ended = [sorted(loop) for loop in KNOWN_LOOPS - found]
    assert not new, f"import loops: {new}; break each (move what both need into a module of its own)"
    assert not ended, f"these loops are gone: remove them from KNOWN_LOOPS: {ended}"


def test_the_loop_finder_finds_loops() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}, "f": set()}
    assert loops(graph) == [frozenset({"a", "b", "c"})]
    assert loops({"x": {"y"}, "y": {"x"}, "z": {"x"}}) == [frozenset({"x", "y"})]


# The floors, lowest first: a module imports only modules of its own floor or a lower one. Inside learners/ the
# algorithms are the ground, one run of a learner stands on them, and the analysis of runs on both.
FLOORS = ["sim", "learners.algorithms", "learners.running", "learners.analysis", "server"]


def floor(module: str) -> int | None:
    matches = [i for i, f in enumerate(FLOORS) if module == f or module.startswith(f"{f}.")]
    return max(matches) if matches else None


def test_imports_go_down_the_floors_only() -> None:
    known = modules()
    upward = []
    for name, path in known.items():
        mine = floor(name)
        if mine is None:
            continue
        for target in imports(name, path, known):
            theirs = floor(target)
            if theirs is not None and theirs > mine:
                upward.append(f"{name} ({FLOORS[mine]}) imports {target} ({FLOORS[theirs]})")
    assert not upward, "imports up a floor:\n" + "\n".join(sorted(upward))
    assert {floor(name) for name in known} >= set(range(len(FLOORS))), "every floor has modules"
