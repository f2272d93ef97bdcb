"""Live viewing: `geardyn run --connect URL` streams the run into a Rerun viewer (here a
`rerun --save` sink standing in for it) while still writing its files, and what arrives equals
the Parquet trajectory to the bit."""
import os
import signal

import numpy as np
import pyarrow.parquet as pq
import rerun as rr

from rerun_util import free_port, process_group, rerun_cli, wait_for_port, wait_until_stable

# The saving viewer flushes what it received within a second of the sender disconnecting.
FLUSH_LIMIT_S = 30.0


def test_run_streams_to_a_viewer_and_still_writes_files(geardyn, tmp_path):
    port = free_port()
    live = tmp_path / "live.rrd"
    with process_group([rerun_cli(), "--port", str(port), "--save", str(live)], env=dict(os.environ, RERUN_ANALYTICS="0")) as viewer:
        wait_for_port(port, viewer)
        out = tmp_path / "r"
        geardyn("run", "runs/dong2016/reference.toml", "--set", "solver.record_cycles=20", "--out", out,
                "--connect", f"rerun+http://127.0.0.1:{port}/proxy")
        wait_until_stable(live, 100_000, FLUSH_LIMIT_S)
        os.killpg(viewer.pid, signal.SIGINT)
        viewer.wait(30)
    for f in ["trajectory.parquet", "run.mcap", "run.rrd", "summary.json"]:
        assert (out / f).exists(), f
    parquet = pq.read_table(out / "trajectory.parquet").to_pandas()
    with rr.server.Server(host="127.0.0.1", datasets={"live": [str(live)]}) as srv:
        ds = srv.client().get_dataset("live")
        df = ds.filter_contents(["/meshes/kv"]).reader(index="sim_time").to_pandas()
        segments = ds.segment_table().to_pandas()
    assert segments["rerun_segment_id"].tolist() == ["dong2016_reference"]
    cells = np.stack(df["/meshes/kv:Scalars:scalars"].to_numpy())
    assert cells.shape == (len(parquet), 4)
    assert np.array_equal(cells[:, 0], parquet["m1_kv"].to_numpy())
    # The peak-Kv properties are sent when the run ends.
    assert segments["property:results:m1_peak_kv"][0][0] > 1.0
