"""The trajectory Parquet as pyarrow, pandas and DuckDB see it: columns, units, row count,
provenance, and values consistent with summary.json."""
import json

import duckdb
import pandas as pd
import pyarrow.parquet as pq

GEARS = [f"g{i}" for i in range(1, 7)]
MESHES = [f"m{i}" for i in range(1, 5)]
GEAR_Q = {"x": "m", "y": "m", "z": "m", "theta": "rad", "vx": "m/s", "vy": "m/s", "vz": "m/s", "omega": "rad/s"}
MESH_Q = {"lambda": "m", "k": "N/m", "g": "m", "force": "N", "kv": "1", "contact": "1", "pairs": "1"}


def expected_columns():
    cols = {"t": "s"}
    for g in GEARS:
        cols.update({f"{g}_{q}": u for q, u in GEAR_Q.items()})
    for m in MESHES:
        cols.update({f"{m}_{q}": u for q, u in MESH_Q.items()})
        cols[f"{m}_lsc"] = "1"  # every mesh of the Dong train is a branch mesh
    return cols


def test_trajectory_reads_in_pyarrow_pandas_duckdb(geardyn, root, tmp_path):
    out = tmp_path / "r"
    geardyn("run", "runs/dong2016/reference.toml", "--set", "meshes.*.modification.rho_um=9", "--every", "4", "--out", out)
    path = out / "trajectory.parquet"
    summary = json.loads((out / "summary.json").read_text())

    table = pq.read_table(path)
    cols = expected_columns()
    assert table.column_names == list(cols), "column order: t, gears, meshes"
    for name, unit in cols.items():
        meta = table.schema.field(name).metadata
        assert meta[b"unit"].decode() == unit, name
        assert meta[b"meaning"], name
    assert table.num_rows == 108 * 100 // 4 == summary["output"]["rows_written"]
    assert str(table.schema.field("m1_contact").type) == "int8"
    kv = pq.read_metadata(path).metadata
    assert b"rho_um = 9" in kv[b"geardyn.scenario_toml"]

    df = table.to_pandas()
    dt = df["t"].diff().dropna()
    assert abs(dt.max() - dt.min()) < 1e-12, "uniform grid"
    metrics = summary["metrics"]["meshes"]
    # The metric table reads straight into pandas: one row per mesh.
    by_mesh = pd.DataFrame(metrics["rows"], columns=metrics["columns"]).set_index("id")
    for m in MESHES:
        peak = by_mesh.loc[m, "peak_kv"]
        # The file is decimated; the summary's peak is at full resolution and can only be higher.
        assert df[f"{m}_kv"].max() <= peak + 1e-12
        assert set(df[f"{m}_contact"].unique()) <= {-1, 0, 1}

    con = duckdb.connect()
    n, kv_max = con.execute(f"SELECT count(*), max(m1_kv) FROM read_parquet('{path}')").fetchone()
    assert n == table.num_rows and abs(kv_max - df["m1_kv"].max()) < 1e-15
    keys = {r[0] for r in con.execute(f"SELECT decode(key) FROM parquet_kv_metadata('{path}')").fetchall()}
    assert {"geardyn.scenario_toml", "geardyn.version"} <= keys
