"""Alembic, driven from code: the service upgrades its database to the newest revision when it starts.

The migrations are found by server/assets.py (the checkout's migrations/, or a wheel's package data), so an
installed evonav migrates from any working directory. Everything Alembic needs is set here; alembic.ini, in a
checkout only, is for running Alembic by hand (and is read, when there, for its logging and hooks).
"""

from __future__ import annotations

from alembic import command
from alembic.config import Config

from server.assets import CHECKOUT, migrations_dir


def alembic_config(url: str) -> Config:
    """The project's Alembic configuration, pointed at `url`."""
    scripts = migrations_dir()
    ini = CHECKOUT / "alembic.ini"
    in_checkout = ini.exists() and scripts == CHECKOUT / "migrations"
    cfg = Config(str(ini)) if in_checkout else Config()
    cfg.set_main_option("script_location", str(scripts))
    # configparser interpolates '%': a URL with an escaped character (a password, say) must survive it.
    cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    cfg.attributes["configure_logging"] = False  # the service configures logging; Alembic must not reset it
    return cfg


def upgrade(url: str, revision: str = "head") -> None:
    command.upgrade(alembic_config(url), revision)


def downgrade(url: str, revision: str = "base") -> None:
    command.downgrade(alembic_config(url), revision)
