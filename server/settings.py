"""The service's settings: one class, read from EVONAV_* environment variables (or given explicitly in tests)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, SecretStr, field_validator, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from learners.running.worker_start import default_start_method, start_method

SUPPORTED_DATABASES = (
    "use sqlite:///path/to/evonav.db (the default) or postgresql+psycopg://user:password@host:5432/database"
)


class Settings(BaseSettings):
    """Everything a deployment may change. Defaults are safe for one user on one machine."""

    model_config = SettingsConfigDict(env_prefix="EVONAV_", extra="ignore", frozen=True)

    data_dir: Path = Field(Path("data"), description="where the default SQLite database (and its lock) live")
    database_url: str = Field(
        "",
        description="SQLAlchemy URL: empty means sqlite:///<data_dir>/evonav.db; PostgreSQL is "
        "postgresql+psycopg://user:password@host:5432/database (pip install 'evonav[postgres]')",
    )
    host: str = Field("127.0.0.1", description="bind address; loopback by default, so nothing is exposed")
    port: int = Field(8000, ge=0, le=65535)
    workers: int = Field(2, ge=1, le=256, description="worker processes at once: at most this many runs train")
    worker_nice: int = Field(
        10, ge=0, le=19, description="scheduling niceness of workers: training yields the CPU to the API's requests"
    )
    worker_reuse_runs: int = Field(
        25, ge=1, le=10_000, description="runs one worker process trains, one after another (1: a fresh process each)"
    )
    worker_idle_s: float = Field(
        120.0, ge=0, le=86_400, description="a warm worker process left idle this many seconds exits"
    )
    worker_start: Literal["forkserver", "spawn"] = Field(
        default_factory=default_start_method,
        description="how a local worker process starts: forked from a forkserver that imported the simulator once "
        "(the default on Linux), or spawned as a fresh interpreter that imports it (the default elsewhere)",
    )
    live_port: int = Field(
        0, ge=0, le=65535, description="the live view's internal viser port on 127.0.0.1 (0: any free port)"
    )
    executor: Literal["local", "ray"] = Field(
        "local", description="where runs train: local worker processes, or Ray tasks (pip install 'evonav[ray]')"
    )
    ray_address: str = Field(
        "",
        description="with executor=ray, the Ray cluster to join (e.g. 'auto' or 'head-host:6379'); empty starts a "
        "local Ray on this machine with `workers` CPUs",
    )
    api_token: SecretStr | None = Field(
        None, description="when set, every request that changes something needs 'Authorization: Bearer <token>'"
    )

    # Limits: what one request may ask of the machine.
    max_episodes: int = Field(100_000, ge=1, le=1_000_000, description="episodes per run, at most")
    max_runs: int = Field(100, ge=1, le=10_000, description="runs per learner of one experiment, at most")
    max_queued_runs: int = Field(10_000, ge=1, description="runs waiting across the server, at most")
    max_study_points: int = Field(500, ge=1, le=100_000, description="points (experiments) of one study, at most")
    max_request_bytes: int = Field(1_048_576, ge=1024, description="request bodies larger than this get 413")

    # Durability.
    checkpoint_every: int = Field(100, ge=1, le=100_000, description="a run checkpoints every this many episodes")
    retry_limit: int = Field(3, ge=0, le=100, description="restarts after a worker dies before the run fails")
    cancel_grace_s: float = Field(5.0, gt=0, le=600, description="a cancelled worker is killed after this long")
    curve_batch: int = Field(25, ge=1, le=10_000, description="curve points per event from a worker")

    @field_validator("database_url")
    @classmethod
    def _supported_database(cls, url: str) -> str:
        if not url:
            return url
        from sqlalchemy.engine import make_url
        from sqlalchemy.exc import ArgumentError

        try:
            parsed = make_url(url)
        except ArgumentError:
            raise ValueError(f"{url!r} is not a database URL; {SUPPORTED_DATABASES}") from None
        backend, _, driver = parsed.drivername.partition("+")
        if backend == "sqlite":
            return url
        # A bare postgresql:// would mean psycopg2; evonav's driver is psycopg 3.
        if backend in ("postgresql", "postgres") and driver in ("", "psycopg"):
            return parsed.set(drivername="postgresql+psycopg").render_as_string(hide_password=False)
        raise ValueError(f"{parsed.drivername!r} databases are not supported; {SUPPORTED_DATABASES}")

    @field_validator("worker_start")
    @classmethod
    def _available_start(cls, method: str) -> str:
        return start_method(method)  # forkserver where the platform has none is an error that says what to use

    @model_validator(mode="after")
    def _default_database(self) -> Settings:
        if not self.database_url:
            path = (self.data_dir / "evonav.db").resolve()
            object.__setattr__(self, "database_url", f"sqlite:///{path}")
        return self

    @property
    def sqlite_path(self) -> Path | None:
        """The database file, when the URL names an SQLite file (not memory)."""
        prefix = "sqlite:///"
        if self.database_url.startswith(prefix) and ":memory:" not in self.database_url:
            return Path(self.database_url.removeprefix(prefix).split("?", 1)[0])
        return None

    def token(self) -> str | None:
        # An empty EVONAV_API_TOKEN means no token, not a token that is the empty string.
        return (self.api_token.get_secret_value() if self.api_token else "") or None
