"""The layering the code promises, checked from its own text (tools/layers.py): no import circle
among the modules of either crate, no function of src over 80 lines, and a physics crate that
depends on nothing of the I/O stack."""

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_no_import_circles_and_no_long_functions():
    out = subprocess.run([sys.executable, str(ROOT / "tools/layers.py"), "--check"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_physics_crate_has_no_io_dependency():
    manifest = tomllib.loads((ROOT / "src/core/Cargo.toml").read_text())
    deps = set(manifest.get("dependencies", {}))
    io = {"arrow", "parquet", "rerun", "mcap", "plotters", "clap", "prost", "indicatif", "geardyn"}
    assert not deps & io, deps & io


def test_no_message_can_panic_on_a_closed_stderr(root):
    """`eprintln!`/`eprint!` panic when stderr is closed or full; geardyn writes its messages
    with `errln!` (lib.rs), which never fails."""
    import re
    offenders = []
    for path in sorted((root / "src").rglob("*.rs")):
        for k, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("//", 1)[0]
            if re.search(r"\beprintln!|\beprint!", code):
                offenders.append(f"{path.relative_to(root)}:{k}")
    assert not offenders, offenders
