"""Shared fixtures: the repository root, the `gfmswing` binary to compare with, a CLI runner."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[3]


def _binary() -> Path:
    env = os.environ.get("GFMSWING_BIN")
    if env:
        return Path(env)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "gfmswing"
        if p.exists():
            return p
    return target / "debug" / "gfmswing"


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Run the `gfmswing` binary from the repository root (GFMSWING_BIN, else
    target/{release,debug}/gfmswing; `cargo build -p gfmswing` makes it)."""
    exe = _binary()
    if not exe.exists():
        pytest.fail(f"the gfmswing binary is needed to compare with the CLI: {exe} is missing "
                    "(cargo build -p gfmswing, or set GFMSWING_BIN)")

    def run(*args: str) -> subprocess.CompletedProcess:
        p = subprocess.run([str(exe), *map(str, args)], cwd=REPO, capture_output=True, text=True,
                           env={**os.environ, "NO_COLOR": "1"})
        if p.returncode != 0:
            raise AssertionError(f"gfmswing {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
        return p

    return run


@pytest.fixture
def in_repo(monkeypatch):
    """Work from the repository root, as the CLI runs, so both name files the same way."""
    monkeypatch.chdir(REPO)
    return REPO


def read_json(path: Path):
    return json.loads(Path(path).read_text())
