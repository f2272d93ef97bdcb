"""Shared fixtures: the geardyn binary and the repository root."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def geardyn():
    exe = os.environ.get("GEARDYN_BIN")
    if not exe:
        target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
        exe = os.path.join(target, "release", "geardyn")
    assert os.path.exists(exe), f"{exe} missing: build with `cargo build --release` or set GEARDYN_BIN"

    def run(*args, check=True):
        return subprocess.run([exe, *map(str, args)], cwd=ROOT, check=check, capture_output=True, text=True)

    run.exe = exe
    return run


@pytest.fixture(scope="session")
def root():
    return ROOT
