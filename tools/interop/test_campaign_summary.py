"""A campaign archive as pandas and DuckDB see it: the summary's typed columns, and every
trajectory at once through hive partitioning."""
import duckdb
import pandas as pd
import pyarrow.parquet as pq


def test_smoke_campaign_archive(geardyn, tmp_path):
    out = tmp_path / "smoke"
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", out, "--quiet")
    summary = out / "summary.parquet"

    df = pd.read_parquet(summary)
    assert len(df) == 9
    assert df["run_id"].tolist() == [f"r{i:05d}" for i in range(9)]
    assert str(df["rho_stage1_um"].dtype) == "float64" and str(df["rho_stage2_um"].dtype) == "float64"
    assert set(df["status"]) == {"ok"} and df["error"].isna().all()
    for m in ["m1", "m2", "m3", "m4"]:
        for metric in ["peak_kv", "min_kv", "mean_kv", "rms_kv", "mean_force_n", "separation_fraction", "back_contact_fraction"]:
            assert str(df[f"{m}_{metric}"].dtype) == "float64", f"{m}_{metric}"
    assert str(df["steps"].dtype) == "int64" and str(df["wall_time_s"].dtype) == "float64"
    # The grid: first axis slowest.
    assert df["rho_stage1_um"].tolist() == [0.0] * 3 + [6.0] * 3 + [9.0] * 3
    assert pq.read_schema(summary).field("m1_mean_force_n").metadata[b"unit"] == b"N"

    con = duckdb.connect()
    types = dict(con.execute(f"SELECT column_name, column_type FROM (DESCRIBE SELECT * FROM read_parquet('{summary}'))").fetchall())
    assert types["run_id"] == "VARCHAR" and types["rho_stage1_um"] == "DOUBLE" and types["m3_peak_kv"] == "DOUBLE"
    best = con.execute(f"SELECT rho_stage1_um FROM read_parquet('{summary}') ORDER BY m1_peak_kv LIMIT 1").fetchone()[0]
    assert best > 0.0, "modification lowers the stage-1 peak"

    # All trajectories in one query; run_id from the folder names joins the summary.
    glob = f"{out}/runs/*/trajectory.parquet"
    rows = con.execute(f"""
        SELECT t.run_id, count(*) AS n, max(t.m1_kv) AS kv
        FROM read_parquet('{glob}', hive_partitioning = true) t
        GROUP BY t.run_id ORDER BY t.run_id""").fetchall()
    assert [r[0] for r in rows] == df["run_id"].tolist()
    assert all(r[1] == 27 * 100 for r in rows)
    joined = con.execute(f"""
        SELECT count(*) FROM read_parquet('{glob}', hive_partitioning = true) t
        JOIN read_parquet('{summary}') s USING (run_id)""").fetchone()[0]
    assert joined == 9 * 27 * 100
    for (rid, _, kv), peak in zip(rows, df["m1_peak_kv"]):
        assert kv <= peak + 1e-12, rid


def test_sections_read_in_duckdb_and_polars(geardyn, tmp_path):
    """sections.parquet: every ok run's Poincaré section points with its run id and axis
    values; one query gives a bifurcation diagram, and a join gives the response class."""
    import polars as pl

    out = tmp_path / "smoke"
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", out, "--quiet")
    sections = out / "sections.parquet"
    con = duckdb.connect()
    types = dict(con.execute(f"SELECT column_name, column_type FROM (DESCRIBE SELECT * FROM read_parquet('{sections}'))").fetchall())
    assert types["run_id"] == "VARCHAR" and types["period"] == "BIGINT" and types["m1_deflection"] == "DOUBLE"
    assert types["rho_stage1_um"] == "DOUBLE"
    # 27 recorded cycles, under T_e = 54: one point per run (the record's start), and every
    # run undetermined.
    rows = con.execute(f"""
        SELECT s.run_id, count(*), any_value(r.response)
        FROM read_parquet('{sections}') s JOIN read_parquet('{out / "summary.parquet"}') r USING (run_id)
        GROUP BY s.run_id ORDER BY s.run_id""").fetchall()
    assert [r[1] for r in rows] == [1] * 9
    assert {r[2] for r in rows} == {"undetermined"}
    assert pq.read_schema(sections).field("m1_deflection_rate").metadata[b"unit"] == b"m/s"
    # The run's own section.parquet is the same points.
    per_run = pl.read_parquet(out / "runs" / "run_id=r00004" / "section.parquet")
    merged = pl.read_parquet(sections).filter(pl.col("run_id") == "r00004")
    assert per_run["m3_deflection"].to_list() == merged["m3_deflection"].to_list()
