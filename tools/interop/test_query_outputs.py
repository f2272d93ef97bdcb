"""Query results written as CSV and Parquet read back in pandas and DuckDB."""
import io

import duckdb
import pandas as pd


def test_peak_kv_csv_and_parquet(geardyn, tmp_path):
    camp = tmp_path / "smoke"
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", camp, "--quiet", "--formats", "parquet")
    csv = geardyn("query", "peak-kv", camp, "--format", "csv").stdout
    df = pd.read_csv(io.StringIO(csv))
    assert len(df) == 9 and df["run_id"].tolist()[0] == "r00000"
    assert {"rho_stage1_um", "rho_stage2_um", "m1_peak_kv", "stage1_peak_kv", "stage2_peak_kv"} <= set(df.columns)
    assert (df["stage1_peak_kv"] >= df[["m1_peak_kv", "m2_peak_kv"]].max(axis=1) - 1e-12).all()

    out = tmp_path / "peaks.parquet"
    geardyn("query", "peak-kv", camp, "--format", "parquet", "--out", out)
    pq = pd.read_parquet(out)
    assert pq["run_id"].tolist() == df["run_id"].tolist()
    assert abs(pq["m3_peak_kv"] - df["m3_peak_kv"]).max() < 1e-6  # CSV prints 6+ digits
    best = duckdb.connect().execute(f"SELECT run_id FROM read_parquet('{out}') ORDER BY stage1_peak_kv LIMIT 1").fetchone()[0]
    assert best == pq.sort_values("stage1_peak_kv")["run_id"].iloc[0]


def test_spectrum_parquet_and_csv(geardyn, tmp_path):
    camp = tmp_path / "smoke"
    geardyn("campaign", "run", "runs/dong2016/smoke.toml", "--out", camp, "--quiet", "--formats", "parquet")
    run = camp / "runs" / "run_id=r00004"
    out = tmp_path / "spectrum.parquet"
    geardyn("query", "spectrum", run, "--signal", "m1_kv", "m3_kv", "--format", "parquet", "--out", out)
    s = duckdb.connect().execute(f"SELECT * FROM read_parquet('{out}')").df()
    assert list(s.columns) == ["frequency_hz", "order", "m1_kv", "m3_kv"]
    # The stage-1 mesh line (order 27) is a local maximum of m1's spectrum.
    k = (s["order"] - 27.0).abs().idxmin()
    assert abs(s["order"][k] - 27.0) < 1e-6 and s["m1_kv"][k] > s["m1_kv"][k - 2] and s["m1_kv"][k] > s["m1_kv"][k + 2]
    csv = pd.read_csv(io.StringIO(geardyn("query", "spectrum", run, "--signal", "m1_kv", "--format", "csv").stdout))
    assert len(csv) == len(s) and abs(csv["m1_kv"] - s["m1_kv"]).max() < 1e-9
