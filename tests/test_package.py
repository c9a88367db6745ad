"""The package as a user gets it: a wheel and an sdist built from this checkout carry the models, scenarios and
campaigns, and the wheel, installed with the lock into a fresh virtual environment, runs from an empty folder
with no checkout in sight. And the lock: exact pins only, covering everything this environment installed."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tarfile
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
LOCK = ROOT / "constraints.txt"
SHIPPED = ("models", "scenarios", "campaigns")


def _canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _locked() -> dict[str, str]:
    pins = {}
    for line in LOCK.read_text().splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            name, version = line.split("==")
            pins[_canonical(name)] = version
    return pins


def _run(*cmd: str | Path, cwd: Path | None = None, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{cmd}: exit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    return proc


def _repository_files(folder: str) -> set[str]:
    """The tracked files of a top-level folder (what a clone has), relative to the repository."""
    listed = _run("git", "ls-files", folder, cwd=ROOT).stdout.split()
    return {f for f in listed if (ROOT / f).is_file()}


def test_the_lock_pins_exact_versions_and_nothing_of_one_machine() -> None:
    for n, line in enumerate(LOCK.read_text().splitlines(), 1):
        assert not line.strip() or line.lstrip().startswith("#") or re.fullmatch(r"[A-Za-z0-9_.-]+==[^ ;@/]+", line), (
            f"constraints.txt:{n}: {line!r} is not a name==version pin or a comment"
        )
    assert "mujoco" in _locked() and "hatchling" in _locked()


def test_the_lock_covers_every_installed_distribution() -> None:
    """What ``make test`` installed (``pip freeze`` of this environment) is in the lock at the same version;
    only the project itself is not."""
    pins = _locked()
    installed = {_canonical(d.metadata["Name"]): d.version for d in metadata.distributions()}
    project = _canonical("qgv-twin")
    assert project in installed
    off = {n: (v, pins.get(n)) for n, v in installed.items() if n != project and pins.get(n) != v}
    assert not off, f"installed (version, locked version) not matching constraints.txt: {off}"


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel and the sdist of this checkout, built by the locked backend without build isolation."""
    out = tmp_path_factory.mktemp("dist")
    _run(sys.executable, "-m", "build", "--no-isolation", "--outdir", out, ROOT)
    return out


@pytest.mark.parametrize("folder", SHIPPED)
def test_the_wheel_and_the_sdist_carry_every_shipped_file(dist: Path, folder: str) -> None:
    (wheel,) = dist.glob("*.whl")
    (sdist,) = dist.glob("*.tar.gz")
    files = _repository_files(folder)
    assert any(f.endswith(".stl") for f in files) or folder != "models"
    in_wheel = {n.removeprefix("twin/data/") for n in zipfile.ZipFile(wheel).namelist() if n.startswith("twin/data/")}
    with tarfile.open(sdist) as tar:
        in_sdist = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    assert files <= in_wheel, sorted(files - in_wheel)
    assert files <= in_sdist, sorted(files - in_sdist)


@pytest.fixture(scope="module")
def installed(dist: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``bin/`` of a fresh virtual environment with the wheel installed, every dependency at the lock."""
    venv = tmp_path_factory.mktemp("venv")
    _run(sys.executable, "-m", "venv", venv)
    (wheel,) = dist.glob("*.whl")
    _run(venv / "bin" / "python", "-m", "pip", "install", "--quiet", "-c", LOCK, wheel)
    return venv / "bin"


def _twin(bin_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``twin ARGS`` as a user runs it: the installed script, in ``cwd``, with no path to the checkout."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"MPLBACKEND": "Agg", "PATH": f"{bin_dir}:/usr/bin:/bin"}
    return subprocess.run([str(bin_dir / "twin"), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_the_installed_wheel_runs_from_an_empty_folder(installed: Path, tmp_path: Path) -> None:
    """``twin list``, ``twin run ch3_sim1_infinity --duration 3 --video`` and a user's scenario with
    ``base: ch3_exp1_infinity`` all work from an empty folder, their output in that folder, the models and
    scenarios read from the installed package (none of the checkout's paths in the run's files)."""
    work = tmp_path / "empty"
    work.mkdir()
    listed = _twin(installed, work, "list")
    assert listed.returncode == 0, listed.stderr
    ids = [line.split()[0] for line in listed.stdout.splitlines()]
    assert ids == sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))
    version = _twin(installed, work, "--version")
    assert version.stdout.strip() == f"twin {metadata.version('qgv-twin')}"

    run = _twin(installed, work, "run", "ch3_sim1_infinity", "--duration", "3", "--video")
    assert run.returncode == 0, run.stderr
    run_dir = work / "runs" / "ch3_sim1_infinity"
    assert json.loads((run_dir / "metrics.json").read_text())["status"] == "ok"
    assert (run_dir / "video.mp4").stat().st_size > 10_000
    assert str(ROOT) not in (run_dir / "scene.xml").read_text()

    (work / "mine.yaml").write_text("base: ch3_exp1_infinity\nid: my_infinity\nduration_s: 2\n")
    mine = _twin(installed, work, "run", "mine.yaml", "--no-plots")
    assert mine.returncode == 0, mine.stderr
    mine_dir = work / "runs" / "my_infinity"
    assert json.loads((mine_dir / "metrics.json").read_text())["status"] == "ok"
    resolved = yaml.safe_load((mine_dir / "scenario.yaml").read_text())
    assert resolved["sensors"] == "lab" and resolved["duration_s"] == 2.0  # the base's lab profile, this file's time
    assert sorted(p.name for p in work.iterdir()) == ["mine.yaml", "runs"]
