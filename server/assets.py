"""Where the files that ship beside the code are: the dashboard (web/) and the database's migrations (migrations/).

In the repository both are top-level directories. A built wheel carries them inside the `server` package
(pyproject.toml maps web/ to `server.web` and migrations/ to `server.migrations`), so an installed evonav finds
them through the import system, from any working directory, with no source tree around. An editable install
(`make run`, `make test`) maps only the code's packages, so there they are found where they are: beside
`server/`, in the checkout itself.
"""

from __future__ import annotations

import importlib
from functools import cache
from pathlib import Path

import server

CHECKOUT = Path(server.__file__).resolve().parent.parent


class AssetsMissing(RuntimeError):
    pass


@cache
def shipped(name: str) -> Path:
    """The directory of `name` ("web" or "migrations"): the installed package data, or the checkout's own."""
    try:
        package = importlib.import_module(f"server.{name}")
    except ModuleNotFoundError:
        package = None  # not installed as package data: an editable install or a plain checkout
    for location in getattr(package, "__path__", ()):
        if Path(location).is_dir():
            return Path(location)
    beside = CHECKOUT / name
    if beside.is_dir():
        return beside
    raise AssetsMissing(
        f"evonav's {name}/ is missing: it is neither installed as the package data server.{name} nor at {beside}; "
        "reinstall evonav (pip install evonav, or pip install -e . in a checkout)"
    )


def web_dir() -> Path:
    """The dashboard: index.html, its ES modules and CSS, and the live view's page (live/)."""
    return shipped("web")


def migrations_dir() -> Path:
    """Alembic's script directory: env.py and versions/."""
    return shipped("migrations")
