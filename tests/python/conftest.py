"""Shared fixtures: the repository, the command-line binary (built with
cargo if missing), and helpers to compare solutions."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PROBLEMS = sorted((ROOT / "problems").glob("*.json"))


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `screwgrasp` binary of this checkout (release build)."""
    exe = pathlib.Path(os.environ.get("SCREWGRASP_BIN", ROOT / "target" / "release" / "screwgrasp"))
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "screwgrasp"], cwd=ROOT, check=True)
    return exe


def untimed(solution: dict) -> dict:
    """A solution without its wall time (the one field that differs between runs)."""
    s = json.loads(json.dumps(solution))
    s.get("solver", {}).pop("solve_time_s", None)
    return s
