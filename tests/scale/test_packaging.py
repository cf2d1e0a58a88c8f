"""A built wheel is all evonav: installed into a fresh virtual environment and run from another directory, it
migrates its database, serves the dashboard and the live view, and trains an experiment.

The wheel is built from a copy of this checkout's files (what git tracks, and new files it does not ignore, as
they are now: a build in the checkout itself would leave build/ there, whose stale files setuptools would
package next time), with pip wheel and setuptools from the package index as for any build. The
fresh environment gets the wheel alone (--no-deps); its dependencies come from this test environment's
site-packages through a .pth file, so nothing is downloaded twice and no file of the checkout is visible: not
through the working directory (another one), not through PYTHONPATH (unset), not through the editable install
(its finder lives in a .pth of the other environment, which a .pth-added directory does not run).
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import time
import venv
import zipfile
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = {"web": "server/web", "migrations": "server/migrations"}  # pyproject.toml's package-dir mapping


def tracked_files() -> list[str]:
    """The checkout's files that a wheel must carry, as paths inside the wheel."""
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "sim", "learners", "server",
                          *SHIPPED], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
    out = [p for p in out if (ROOT / p).is_file()]
    inside = []
    for path in out:
        top, _, rest = path.partition("/")
        inside.append(f"{SHIPPED[top]}/{rest}" if top in SHIPPED else path)
    return inside


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    source, out = tmp_path_factory.mktemp("source"), tmp_path_factory.mktemp("wheel")
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
    for name in files:
        if (ROOT / name).is_file():  # a file deleted in the working tree is still listed by --cached
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "--wheel-dir", str(out),
                            str(source)], capture_output=True, text=True, timeout=600)  # fmt: skip
    assert build.returncode == 0, build.stderr[-3000:]
    (found,) = out.glob("evonav-*.whl")
    return found


def test_the_wheel_carries_every_file_of_the_code_the_dashboard_and_the_migrations(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [p for p in tracked_files() if p not in names]
    assert not missing, (
        f"the wheel lacks {missing[:10]}: add their packages (or web/ directories) to [tool.setuptools] packages "
        "in pyproject.toml"
    )
    assert not [n for n in names if "__pycache__" in n or n.startswith(("tests/", "benchmarks/", "docker/"))]
    # The native engine's builds (sim/native/build.py): the baseline always, and on x86-64 the AVX2 one.
    builds = {n.split("/")[-1].split(".")[0] for n in names if n.startswith("sim/native/_engine")}
    assert builds == ({"_engine", "_engine_avx2"} if platform.machine() == "x86_64" else {"_engine"}), builds


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A fresh virtual environment with the wheel installed; yields its bin directory."""
    env_dir = tmp_path_factory.mktemp("fresh") / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    (Path(site) / "evonav-test-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = subprocess.run([str(python), "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)],
                             capture_output=True, text=True, timeout=300)  # fmt: skip
    assert install.returncode == 0, install.stderr[-3000:]
    yield env_dir / "bin"


def clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("EVONAV_", "PYTHON", "VIRTUAL_ENV"))}
    return env | extra


def test_the_installed_evonav_is_the_wheel_and_not_the_checkout(installed: Path, tmp_path: Path) -> None:
    probe = ("import server, sim, learners, server.assets as a; "
             "from learners.algorithms.version import evonav_version; "
             "print(server.__file__, sim.__file__, learners.__file__, a.web_dir(), a.migrations_dir(), "
             "evonav_version())")  # fmt: skip
    out = subprocess.run([str(installed / "python"), "-c", probe], cwd=tmp_path, env=clean_env(),
                         capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
    *paths, version = out
    assert all(not p.startswith(str(ROOT)) for p in paths), paths
    assert paths[3].endswith("server/web") and paths[4].endswith("server/migrations")
    assert version != "unknown"


def test_the_installed_service_migrates_serves_the_dashboard_and_the_live_view_and_trains(
    installed: Path, tmp_path: Path
) -> None:
    from server_harness import free_port

    port = free_port()
    log = (tmp_path / "serve.log").open("w")
    service = subprocess.Popen(
        [str(installed / "evonav"), "serve", "--port", str(port), "--workers", "1", "--data-dir", str(tmp_path / "d")],
        cwd=tmp_path, env=clean_env(), stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"{url}/api/health", timeout=2).status_code == 200:
                    break
            except httpx.TransportError:
                assert service.poll() is None, (tmp_path / "serve.log").read_text()
            time.sleep(0.3)
        health = httpx.get(f"{url}/api/health").json()
        assert health["status"] == "ok" and health["version"] != "unknown", health
        assert (tmp_path / "d" / "evonav.db").exists()  # migrated where it was told, not beside the code
        for path, needle in (("/", b"/web/app.js"), ("/web/app.js", b"import"), ("/web/css/style.css", b"--bg"),
                             ("/live/", b"watch.js"), ("/live/live.js", b"export"), ("/viser/", b"<html"),
                             ("/vendor/plotly.min.js", b"plotly")):  # fmt: skip
            r = httpx.get(url + path, timeout=30)
            assert r.status_code == 200 and needle in r.content[:200_000], (path, r.status_code)
        body = {"name": "from a wheel", "scenario": {"preset": "no-obstacles"}, "learners": [{"kind": "rule-based"}],
                "episodes": 3, "runs": 1, "eval_every": 0}  # fmt: skip
        exp = httpx.post(f"{url}/api/experiments", json=body).json()
        deadline = time.monotonic() + 120
        while (
            time.monotonic() < deadline and httpx.get(f"{url}/api/experiments/{exp['id']}").json()["status"] != "done"
        ):
            time.sleep(0.3)
        (run,) = httpx.get(f"{url}/api/experiments/{exp['id']}/runs").json()
        assert run["status"] == "done" and run["final_performance"] is not None, run
    finally:
        service.terminate()
        service.wait(30)
        log.close()
