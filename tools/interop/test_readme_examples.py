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


def sql_blocks(root):
    return re.findall(r"```sql\n(.*?)```", (root / "README.md").read_text(), re.S)


def run_block(code, cwd):
    r = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"README example failed:\n{code}\n{r.stderr}"


def test_file_examples_run(root, outputs):
    blocks = [b for b in python_blocks(root) if "out/reference/" in b]
    assert len(blocks) == 3, "Parquet, MCAP and Rerun examples"
    for code in blocks:
        run_block(code, outputs)


def test_campaign_dataset_examples_run(root, outputs):
    """pandas, pyarrow and Polars read the campaign's trajectories/ tree whole, with run_id."""
    blocks = [b for b in python_blocks(root) if "out/smoke/trajectories" in b]
    assert len(blocks) == 3, "pandas, pyarrow and Polars examples"
    ids = [f"r{k:05}" for k in range(9)]  # the smoke campaign: 3 x 3 runs of 2700 rows
    checks = {
        "pd.read_parquet": "assert len(table) == 9 and table['m1_kv_max'].gt(1.0).all(), table",
        "ds.dataset": f"assert t.num_rows == 9 * 2700 and sorted(set(t['run_id'].to_pylist())) == {ids}",
        "pl.scan_parquet": f"assert q.collect()['run_id'].to_list() == {ids}",
    }
    for code in blocks:
        [check] = [c for k, c in checks.items() if k in code]
        run_block(code + "\n" + check + "\n", outputs)


def test_sql_examples_run_in_duckdb(root, outputs):
    """Every DuckDB example over the outputs the fixture makes runs and returns rows."""
    import duckdb

    blocks = [b for b in sql_blocks(root) if "out/sweep" not in b]
    assert len(blocks) == 2, "the run's and the campaign's DuckDB examples"
    con = duckdb.connect()
    con.execute(f"SET file_search_path = '{outputs}'")
    for block in blocks:
        code = "\n".join(line for line in block.splitlines() if not line.lstrip().startswith("--"))
        for stmt in [x for x in code.split(";") if x.strip()]:
            rows = con.sql(stmt).fetchall()
            assert rows, f"no rows from:\n{stmt}"


def test_catalog_example_runs(geardyn, root, outputs):
    [code] = [b for b in python_blocks(root) if "CatalogClient" in b]
    port = free_port()
    code = code.replace("127.0.0.1:51234", f"127.0.0.1:{port}")
    args = [geardyn.exe, "view", outputs / "out/smoke", "--no-viewer", "--port", str(port), "--rerun", rerun_cli()]
    with process_group([str(a) for a in args]) as proc:
        wait_for_catalog(f"rerun+http://127.0.0.1:{port}", proc)
        run_block(code + "\nassert len(ids) == 3 and len(kv) == 3 * 2700, (ids, len(kv))\n", outputs)
