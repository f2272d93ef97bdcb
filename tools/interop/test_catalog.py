"""A campaign is a Rerun dataset: `geardyn view DIR --no-viewer` serves every complete run as
one segment, and rerun-sdk's catalog client filters them by their typed properties and reads a
run's values back equal to its Parquet trajectory."""
import numpy as np
import pyarrow.parquet as pq
import pytest
from datafusion import col, functions as F, lit

from rerun_util import free_port, process_group, rerun_cli, wait_for_catalog

# Four runs zipped: run 1 diverges (a deflection bound below the static deflection), so 3 are
# complete.
CAMPAIGN = """
[campaign]
name = "cat"
base = "{base}"
combine = "zip"

[set]
"solver.discard_cycles" = 20
"solver.record_cycles" = 6

[[axis]]
name = "speed_rpm"
keys = ["operating.input_speed_rpm"]
values = [5500.0, 500.0, 5500.0, 5500.0]

[[axis]]
name = "steps_per_period"
keys = ["solver.steps_per_mesh_period"]
values = [100, 8, 100, 100]

[[axis]]
name = "rho_um"
keys = ["meshes.m1.modification.rho_um"]
values = [0.0, 6.0, 6.0, 9.0]

[[axis]]
name = "bound_m"
keys = ["solver.max_deflection_m"]
values = [1e-3, 1e-9, 1e-3, 1e-3]

[output]
formats = ["parquet", "rrd"]
"""


@pytest.fixture(scope="module")
def campaign(geardyn, root, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("catalog")
    (tmp / "cat.toml").write_text(CAMPAIGN.format(base=root / "runs/dong2016/calibrated.toml"))
    out = tmp / "out"
    r = geardyn("campaign", "run", tmp / "cat.toml", "--out", out, "--quiet", check=False)
    assert r.returncode == 1, r.stderr  # one run failed, as designed
    return out


@pytest.fixture(scope="module")
def dataset(geardyn, campaign):
    port = free_port()
    url = f"rerun+http://127.0.0.1:{port}"
    args = [geardyn.exe, "view", campaign, "--no-viewer", "--port", str(port), "--rerun", rerun_cli()]
    with process_group([str(a) for a in args]) as proc:
        client = wait_for_catalog(url, proc)
        yield client.get_dataset("cat")


def rho(_table):
    return F.array_element(col("property:params:rho_um"), lit(1))


def test_one_segment_per_complete_run(dataset):
    t = dataset.segment_table().to_pandas()
    assert sorted(t["rerun_segment_id"]) == ["cat_r00000", "cat_r00002", "cat_r00003"]
    assert sorted(r[0] for r in t["property:run:run_id"]) == ["r00000", "r00002", "r00003"]
    names = {r[0] for r in t["property:RecordingInfo:name"]}
    assert "cat r00002 speed_rpm=5500 steps_per_period=100 rho_um=6 bound_m=0.001" in names, names


def test_axis_values_are_typed_property_columns(dataset):
    t = dataset.segment_table()
    schema = {f.name: f.type for f in t.schema()}
    assert str(schema["property:params:rho_um"]) == "list<item: double>"
    assert str(schema["property:params:steps_per_period"]) == "list<item: int64>"
    assert "property:results:m1_peak_kv" in schema and "property:run:input_torque_Nm" in schema


def test_filter_on_one_axis_returns_the_matching_runs(dataset):
    t = dataset.segment_table()
    six = t.filter(rho(t) == lit(6.0)).select("rerun_segment_id").to_pandas()
    assert six["rerun_segment_id"].tolist() == ["cat_r00002"]  # r00001 also has 6 but failed
    kv = F.array_element(col("property:results:m1_peak_kv"), lit(1))
    by_kv = t.select(col("rerun_segment_id"), kv.alias("kv")).sort(col("kv")).to_pandas()
    assert len(by_kv) == 3 and by_kv["kv"].is_monotonic_increasing and by_kv["kv"].gt(1.0).all()


def test_a_runs_kv_equals_its_parquet(dataset, campaign):
    df = dataset.filter_segments(["cat_r00003"]).filter_contents(["/meshes/kv"]).reader(index="sim_time").to_pandas()
    parquet = pq.read_table(campaign / "runs/run_id=r00003/trajectory.parquet").to_pandas()
    cells = np.stack(df["/meshes/kv:Scalars:scalars"].to_numpy())
    assert cells.shape == (len(parquet), 4)
    for k, m in enumerate(["m1", "m2", "m3", "m4"]):
        assert np.array_equal(cells[:, k], parquet[f"{m}_kv"].to_numpy()), m
