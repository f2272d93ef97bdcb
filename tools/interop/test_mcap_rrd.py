"""MCAP and .rrd checked by the clients users have: the Python `mcap` library with
mcap-protobuf-support (what Foxglove's tooling uses) and rerun-sdk 0.36.3 (the viewer's own
reader). Values must equal the Parquet trajectory of the same run to f64 precision."""
import json
import os
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest
import rerun as rr
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

GEAR_Q = ["x", "y", "z", "theta", "vx", "vy", "vz", "omega"]
MESH_Q = ["lambda", "k", "g", "force", "kv", "contact", "pairs"]
GEARS = [f"g{i}" for i in range(1, 7)]
MESHES = [f"m{i}" for i in range(1, 5)]


@pytest.fixture(scope="module")
def run_dir(geardyn, tmp_path_factory):
    out = tmp_path_factory.mktemp("fmt") / "r"
    geardyn("run", "runs/dong2016/calibrated.toml", "--set", "meshes.*.modification.rho_um=6",
            "--set", "solver.discard_cycles=50", "--set", "solver.record_cycles=30", "--out", out)
    return out


@pytest.fixture(scope="module")
def parquet(run_dir):
    return pq.read_table(run_dir / "trajectory.parquet").to_pandas()


def test_mcap_messages_equal_parquet(run_dir, parquet):
    """Two topics, /gears and /meshes, one message per recorded step on each, holding every
    gear (mesh) in scenario order: values equal the Parquet trajectory to the bit."""
    with open(run_dir / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes, "summary section with chunk indexes"
        assert all(c.compression == "lz4" for c in summary.chunk_indexes)
        topics = {c.topic: i for i, c in summary.channels.items()}
        assert sorted(topics) == ["/gears", "/meshes"]
        for topic, cid in topics.items():
            assert summary.statistics.channel_message_counts[cid] == len(parquet), topic
        assert all(s.encoding == "protobuf" for s in summary.schemas.values())
        assert sorted(s.name for s in summary.schemas.values()) == ["geardyn.GearStates", "geardyn.MeshStates"]
        got = {t: [] for t in topics}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            assert message.log_time == message.publish_time == round(decoded.t * 1e9)
            got[channel.topic].append(decoded)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    t = parquet["t"].to_numpy()
    gears, meshes = got["/gears"], got["/meshes"]
    assert np.array_equal([m.t for m in gears], t) and np.array_equal([m.t for m in meshes], t)
    assert all([s.id for s in m.gears] == GEARS for m in gears)
    assert all([s.id for s in m.meshes] == MESHES for m in meshes)
    for k, g in enumerate(GEARS):
        for q in GEAR_Q:
            got_q = [getattr(m.gears[k], q) for m in gears]
            assert np.array_equal(got_q, parquet[f"{g}_{q}"].to_numpy()), f"{g}_{q}"
    for k, me in enumerate(MESHES):
        for q in MESH_Q:
            got_q = [getattr(m.meshes[k], q) for m in meshes]
            assert np.array_equal(got_q, parquet[f"{me}_{q}"].to_numpy()), f"{me}_{q}"
    # The branch meshes' load-sharing coefficient (the Dong train: every mesh is one), an
    # optional field: NaN before the first window closes, as in Parquet.
    for k, me in enumerate(MESHES):
        assert all(m.meshes[k].HasField("lsc") for m in meshes), me
        got_q = [m.meshes[k].lsc for m in meshes]
        assert np.array_equal(got_q, parquet[f"{me}_lsc"].to_numpy(), equal_nan=True), f"{me}_lsc"
    assert meta["geardyn.scenario"]["input_torque_Nm"] == "600"
    assert meta["geardyn.scenario"]["m1.rho_um"] == "6"
    stored = pq.read_metadata(run_dir / "trajectory.parquet").metadata[b"geardyn.scenario_toml"]
    assert attachments["scenario.toml"] == stored


def test_archive_sizes_stay_within_budget(geardyn, tmp_path):
    """Issue 12's size budget on the standard run (what `geardyn bench --formats` measures):
    MCAP at most 1.8x and .rrd at most 2x the Parquet trajectory. Sizes are deterministic for a
    given build, so this is a check, not a timing."""
    out = tmp_path / "std"
    geardyn("run", "runs/dong2016/reference.toml", "--out", out)
    parquet_b = (out / "trajectory.parquet").stat().st_size
    for name, budget in [("run.mcap", 1.8), ("run.rrd", 2.0)]:
        ratio = (out / name).stat().st_size / parquet_b
        assert ratio <= budget, f"{name} is {ratio:.2f}x the Parquet trajectory (budget {budget}x)"


def test_rrd_verifies_and_equals_parquet(run_dir, parquet):
    """One entity per quantity kind (/gears/<q>, /meshes/<q>) holding one series per gear or
    mesh, read through the catalog server: every value equals Parquet to the bit."""
    rerun_cli = os.path.join(os.path.dirname(sys.executable), "rerun")
    env = dict(os.environ, CI="1")
    subprocess.run([rerun_cli, "rrd", "verify", str(run_dir / "run.rrd")], check=True, env=env, capture_output=True)
    with rr.server.Server(host="127.0.0.1", datasets={"runs": [str(run_dir / "run.rrd")]}) as srv:
        ds = srv.client().get_dataset("runs")
        df = ds.filter_contents(["/meshes/**", "/gears/**"]).reader(index="sim_time").to_pandas()
        everything = ds.filter_contents(["/**"]).reader(index="sim_time").to_arrow_table().column_names
        segments = ds.segment_table().to_pandas()
    assert len(df) == len(parquet)
    sim_ns = df["sim_time"].astype("int64").to_numpy()
    assert np.array_equal(sim_ns, np.round(parquet["t"].to_numpy() * 1e9).astype("int64")), "sim_time timeline"
    # The load-sharing plot, one series per branch mesh, is logged where a window's value
    # changes (it is held between): there it equals Parquet, NaN included, and every change of
    # the Parquet columns is a logged row.
    lsc = df["/meshes/lsc:Scalars:scalars"]
    logged = lsc.notna().to_numpy()
    cells = np.stack(lsc[logged].to_numpy())
    cols = [f"{m}_lsc" for m in MESHES]
    assert np.array_equal(cells, parquet[cols].to_numpy()[logged], equal_nan=True), "lsc"
    values = parquet[cols].to_numpy()
    changed = np.r_[True, ~np.all((values[1:] == values[:-1]) | (np.isnan(values[1:]) & np.isnan(values[:-1])), axis=1)]
    assert np.array_equal(changed, logged), "a row where a window closed, and only there"
    for q in MESH_Q:
        if q == "pairs":
            continue  # drawn in the contact plot, checked below
        cells = np.stack(df[f"/meshes/{q}:Scalars:scalars"].to_numpy())
        if q == "contact":
            # The contact plot holds each mesh's side and its tooth-pair count, named so.
            names = list(df["/meshes/contact:SeriesLines:names"].dropna().iloc[0])
            assert names == [f"{m} [1]" if q2 == "contact" else f"{m} pairs [1]" for m in MESHES for q2 in ("contact", "pairs")], names
            for k, (m, q2) in enumerate((m, q2) for m in MESHES for q2 in ("contact", "pairs")):
                assert np.array_equal(cells[:, k], parquet[f"{m}_{q2}"].to_numpy().astype(float)), f"{m}_{q2}"
            continue
        assert cells.shape == (len(parquet), len(MESHES)), q
        for k, m in enumerate(MESHES):
            assert np.array_equal(cells[:, k], parquet[f"{m}_{q}"].to_numpy().astype(float)), f"{m}_{q}"
    for q in GEAR_Q:
        cells = np.stack(df[f"/gears/{q}:Scalars:scalars"].to_numpy())
        for k, g in enumerate(GEARS):
            assert np.array_equal(cells[:, k], parquet[f"{g}_{q}"].to_numpy()), f"{g}_{q}"
    names = df["/meshes/kv:SeriesLines:names"].dropna().iloc[0]
    assert list(names) == [f"{m} [1]" for m in MESHES], names
    cols = set(everything)
    for g in GEARS:
        assert f"/train/{g}:Transform3D:translation" in cols and f"/train/{g}:LineStrips3D:strips" in cols, g
    for m in MESHES:
        assert f"/spectra/{m}/kv:BarChart:values" in cols and f"/spectra/{m}/kv:BarChart:abscissa" in cols, m
        assert f"/train/forces/{m}:Arrows3D:vectors" in cols, m
    assert "/scenario:TextDocument:text" in cols
    # Typed recording properties, one row per segment.
    row = segments.iloc[0]
    assert row["property:RecordingInfo:name"][0] == "dong2016_calibrated"
    assert row["property:run:input_speed_rpm"][0] == 5500.0
    assert row["property:run:scenario"][0] == "dong2016_calibrated"
    summary = json.loads((run_dir / "summary.json").read_text())
    table = summary["metrics"]["meshes"]
    peak = table["columns"].index("peak_kv")
    for m, values in zip(MESHES, table["rows"]):
        assert values[0] == m and row[f"property:results:{m}_peak_kv"][0] == values[peak], m
    # The branch meshes' load-sharing coefficients, as summary.json has them.
    lsc = summary["metrics"]["load_sharing"]
    for values in lsc["rows"]:
        m = values[0]
        for stat in ("static", "mean", "max", "min"):
            v = values[lsc["columns"].index(stat)]
            assert row[f"property:results:{m}_lsc_{stat}"][0] == v, (m, stat)


def test_pair_forces_in_all_three_formats(geardyn, tmp_path):
    """`contact.pair_forces = true` on the per-pair example: the Parquet columns m1_pair<j>_force
    sum to m1_force; MCAP carries them as MeshState.pair_forces and the recording as the plot
    /meshes/pair_force, both equal to Parquet to the bit. Without the flag there is none."""
    out = tmp_path / "pf"
    geardyn("run", "runs/examples/spur_pair.toml", "--set", "meshes.m1.contact.pair_forces=true",
            "--set", "solver.discard_cycles=20", "--set", "solver.record_cycles=6", "--out", out)
    pq_df = pq.read_table(out / "trajectory.parquet").to_pandas()
    cols = [c for c in pq_df.columns if c.startswith("m1_pair") and c.endswith("_force")]
    assert cols == ["m1_pair0_force", "m1_pair1_force"], cols
    total = pq_df[cols].sum(axis=1).to_numpy()
    assert np.allclose(total, pq_df["m1_force"], rtol=1e-12, atol=0), "pair forces sum to the mesh force"
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        got = [list(d.meshes[0].pair_forces) for _, ch, _, d in reader.iter_decoded_messages() if ch.topic == "/meshes"]
    assert np.array_equal(np.array(got), pq_df[cols].to_numpy()), "MCAP pair_forces"
    with rr.server.Server(host="127.0.0.1", datasets={"runs": [str(out / "run.rrd")]}) as srv:
        client = srv.client()
        ds = client.get_dataset("runs")
        df = ds.filter_contents(["/meshes/**"]).reader(index="sim_time").to_pandas()
    names = list(df["/meshes/pair_force:SeriesLines:names"].dropna().iloc[0])
    assert names == ["m1 pair0 [N]", "m1 pair1 [N]"], names
    cells = np.stack(df["/meshes/pair_force:Scalars:scalars"].to_numpy())
    assert np.array_equal(cells, pq_df[cols].to_numpy()), "rrd pair forces"
    plain = tmp_path / "plain"
    geardyn("run", "runs/examples/spur_pair.toml", "--set", "solver.discard_cycles=20",
            "--set", "solver.record_cycles=6", "--formats", "parquet", "--out", plain)
    assert not any("pair0" in c for c in pq.read_schema(plain / "trajectory.parquet").names)


def test_helical_axial_forces_in_every_format(geardyn, tmp_path):
    """A train with a helical stage (runs/examples/helical_split.toml): the gears of its helical
    meshes and the meshes carry axial forces; MCAP has them as optional fields, present only
    there, the recording as the /gears/axial_force and /meshes/axial_force series, each equal
    to Parquet to the bit; summary.json's axial_forces table is their mean, min and max."""
    out = tmp_path / "h"
    geardyn("run", "runs/examples/helical_split.toml", "--set", "solver.discard_cycles=20",
            "--set", "solver.record_cycles=10", "--out", out)
    parquet = pq.read_table(out / "trajectory.parquet").to_pandas()
    axial_gears, axial_meshes = ["g1", "g2", "g4"], ["m1", "m2"]
    assert [c for c in parquet.columns if c.endswith("_axial_force")] == [f"{x}_axial_force" for x in axial_gears + axial_meshes]
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        got = {"/gears": [], "/meshes": []}
        for _, channel, _, decoded in reader.iter_decoded_messages():
            got[channel.topic].append(decoded)
    for topic, ids, field in [("/gears", GEARS, "gears"), ("/meshes", MESHES, "meshes")]:
        for k, i in enumerate(ids):
            present = [getattr(m, field)[k].HasField("axial_force") for m in got[topic]]
            assert all(present) == (i in axial_gears + axial_meshes) and (all(present) or not any(present)), i
            if all(present):
                values = [getattr(m, field)[k].axial_force for m in got[topic]]
                assert np.array_equal(values, parquet[f"{i}_axial_force"].to_numpy()), i
    with rr.server.Server(host="127.0.0.1", datasets={"runs": [str(out / "run.rrd")]}) as srv:
        ds = srv.client().get_dataset("runs")
        df = ds.filter_contents(["/gears/**", "/meshes/**"]).reader(index="sim_time").to_pandas()
    for entity, ids in [("/gears/axial_force", axial_gears), ("/meshes/axial_force", axial_meshes)]:
        cells = np.stack(df[f"{entity}:Scalars:scalars"].to_numpy())
        assert np.array_equal(cells, parquet[[f"{i}_axial_force" for i in ids]].to_numpy()), entity
    table = json.loads((out / "summary.json").read_text())["metrics"]["axial_forces"]
    assert table["columns"] == ["id", "owner", "mean_N", "min_N", "max_N"]
    for row in table["rows"]:
        col = parquet[f"{row[0]}_axial_force"]
        assert row[1] == ("gear" if row[0].startswith("g") else "mesh")
        assert abs(row[2] - col.mean()) <= 1e-9 * abs(col.mean()) and row[3] == col.min() and row[4] == col.max(), row
