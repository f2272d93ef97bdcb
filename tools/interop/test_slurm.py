"""The smoke campaign on a real Slurm cluster (tools/slurm/slurm-up.sh, started by .ci/run):
`geardyn campaign slurm --submit` with 4 array tasks and the dependent merge job must leave the
same archive as a single process. Enabled by GEARDYN_SLURM=1."""
import json
import os
import re
import subprocess
import time

import pandas as pd
import pytest

pytestmark = pytest.mark.skipif(os.environ.get("GEARDYN_SLURM") != "1", reason="needs a Slurm cluster (GEARDYN_SLURM=1)")


def wait_for(job_ids, timeout_s=600):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        q = subprocess.run(["squeue", "-h", "-j", ",".join(job_ids), "-o", "%i %T"], capture_output=True, text=True)
        if q.returncode == 0 and not q.stdout.strip():
            return
        time.sleep(1)
    raise AssertionError(f"jobs {job_ids} still queued after {timeout_s} s: {q.stdout}")


def summary_without_wall_time(d):
    return pd.read_parquet(d / "summary.parquet").drop(columns=["wall_time_s"])


def test_slurm_array_equals_single_process(geardyn, tmp_path):
    single = tmp_path / "single"
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", single, "--quiet")

    cluster = tmp_path / "cluster"
    out = geardyn("campaign", "slurm", "runs/dong2016/smoke.toml", "--out", cluster, "--tasks", "4", "--submit").stdout
    m = re.search(r"submitted array job (\d+) \(4 tasks\) and merge job (\d+) \(afterok:(\d+)\)", out)
    assert m, out
    array_id, merge_id = m.group(1), m.group(2)
    assert m.group(3) == array_id
    wait_for([array_id, merge_id])

    logs = sorted((cluster / "slurm" / "logs").iterdir())
    assert len([p for p in logs if p.name.startswith("array-")]) == 4, logs
    merge_log = next(p for p in logs if p.name.startswith("merge-")).read_text()
    assert "merged" in merge_log and "0 missing" in merge_log, merge_log

    manifest = json.loads((cluster / "manifest.json").read_text())
    assert manifest["status"] == {"ok": 9, "failed": 0, "missing": 0} and manifest["ended"]
    pd.testing.assert_frame_equal(summary_without_wall_time(single), summary_without_wall_time(cluster))
    for run in sorted((single / "runs").iterdir()):
        for f in ["trajectory.parquet", "run.mcap"]:
            assert (run / f).read_bytes() == (cluster / "runs" / run.name / f).read_bytes(), f"{run.name}/{f}"
        assert (cluster / "runs" / run.name / "run.rrd").exists()
