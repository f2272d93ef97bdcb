"""The README's Python examples run as written, against the outputs the README's commands make
(out/reference, out/smoke) in a scratch folder: a renamed column, topic or entity breaks this."""
import re
import subprocess
import sys

import pytest

from rerun_util import free_port, process_group, rerun_cli, wait_for_catalog


def python_blocks(root):
    return re.findall(r"```python\n(.*?)```", (root / "README.md").read_text(), re.S)


@pytest.fixture(scope="module")
def outputs(geardyn, root, tmp_path_factory):
    work = tmp_path_factory.mktemp("readme")
    geardyn("run", "runs/dong2016/reference.toml", "--set", "solver.record_cycles=10", "--out", work / "out/reference")
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", work / "out/smoke", "--quiet")
    return work


def run_block(code, cwd):
    r = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"README example failed:\n{code}\n{r.stderr}"


def test_file_examples_run(root, outputs):
    blocks = [b for b in python_blocks(root) if "out/reference/" in b]
    assert len(blocks) == 3, "Parquet, MCAP and Rerun examples"
    for code in blocks:
        run_block(code, outputs)


def test_catalog_example_runs(geardyn, root, outputs):
    [code] = [b for b in python_blocks(root) if "CatalogClient" in b]
    port = free_port()
    code = code.replace("127.0.0.1:51234", f"127.0.0.1:{port}")
    args = [geardyn.exe, "view", outputs / "out/smoke", "--no-viewer", "--port", str(port), "--rerun", rerun_cli()]
    with process_group([str(a) for a in args]) as proc:
        wait_for_catalog(f"rerun+http://127.0.0.1:{port}", proc)
        run_block(code + "\nassert len(ids) == 3 and len(kv) == 3 * 2700, (ids, len(kv))\n", outputs)
