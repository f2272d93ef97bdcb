//! Tolerance campaigns: random axes drawn together, stored and reproduced (single process and
//! shards), their refusals, the quantile query and the distribution plot.

use crate::common;

use common::{TempDir, dong_dir, geardyn, ok, refused, summary_rows, summary_text, write_campaign};
use geardyn::archive::{Distribution, RandomAxis};
use geardyn::campaign::Campaign;

/// A small tolerance campaign on the calibrated set: a fixed torque axis and two random axes
/// (a clocking error and a seat error of the upper lay shaft), 8 draws, short runs.
const CAMPAIGN: &str = r#"
[campaign]
name = "tol"
base = "calibrated.toml"

[set]
"solver.discard_cycles" = 20
"solver.record_cycles" = 20
"gears.g2.center_error_um" = [0.0, 0.0]
"gears.g3.center_error_um" = [0.0, 0.0]

[[axis]]
name = "torque_Nm"
keys = ["operating.input_torque_Nm"]
values = [400.0, 600.0]

[[axis]]
name = "clocking_rad"
keys = ["shafts.s23.clocking_error_rad"]
kind = "random"
distribution = "normal"
mean = -0.7e-3
std = 0.1e-3
samples = 8
seed = 7

[[axis]]
name = "seat_x_um"
keys = ["gears.g2.center_error_um.0", "gears.g3.center_error_um.0"]
kind = "random"
distribution = "uniform"
from = -10.0
to = 10.0
samples = 8
seed = 7

[output]
formats = []
"#;

fn run(file: &std::path::Path, out: &std::path::Path, extra: &[&str]) {
    ok(&common::campaign_run(file, out, extra));
}

/// The small campaign run once into a new folder: (its folder's owner, the campaign folder).
fn small_campaign(name: &str) -> (TempDir, std::path::PathBuf) {
    let tmp = TempDir::new(name);
    let file = write_campaign(tmp.path(), "tol", CAMPAIGN);
    let dir = tmp.join("c");
    run(&file, &dir, &[]);
    (tmp, dir)
}

fn floats(t: &geardyn::archive::Table, name: &str) -> Vec<f64> {
    let c = t.column(name).unwrap_or_else(|| panic!("no column {name}"));
    (0..t.rows()).map(|i| c.f64(i).unwrap()).collect()
}

#[test]
fn random_axes_are_drawn_together_stored_and_reproduced() {
    let tmp = TempDir::new("tolerance");
    let file = write_campaign(tmp.path(), "tol", CAMPAIGN);
    let single = tmp.join("single");
    run(&file, &single, &[]);

    // The manifest stores how each random axis was drawn and every drawn value; they are the
    // library's draws from the seed (on the axis's own stream).
    let m = geardyn::archive::read_manifest(&single).unwrap();
    let spec = RandomAxis {
        distribution: Distribution::Normal {
            mean: -0.7e-3,
            std: 0.1e-3,
        },
        samples: 8,
        seed: 7,
    };
    assert_eq!(m.axes[1].random, Some(spec));
    assert_eq!(m.axes[0].random, None);
    let drawn = geardyn::campaign::random::draw("clocking_rad", &spec).unwrap();
    let stored: Vec<f64> = m.axes[1]
        .values
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(stored, drawn);
    assert_ne!(
        m.axes[2].values, m.axes[1].values,
        "one seed, two axes: two streams"
    );

    // Draw i of every random axis makes run i of each point of the fixed axes: 2 x 8 runs,
    // not 2 x 8 x 8, and both torques see the same draws.
    let t = summary_rows(&single);
    assert_eq!(t.rows(), 16);
    let clocking = floats(&t, "clocking_rad");
    let seat = floats(&t, "seat_x_um");
    let seat_drawn: Vec<f64> = m.axes[2]
        .values
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for half in 0..2 {
        assert_eq!(&clocking[8 * half..8 * half + 8], &stored[..]);
        assert_eq!(&seat[8 * half..8 * half + 8], &seat_drawn[..]);
    }
    // The draws reached the runs: every draw shares the load differently.
    let mut lsc = floats(&t, "m1_lsc_static")[..8].to_vec();
    lsc.sort_by(f64::total_cmp);
    lsc.dedup();
    assert_eq!(lsc.len(), 8);

    // Two shards draw the same values and merge to the single-process table; a resume of the
    // finished campaign has nothing to do.
    let sharded = tmp.join("sharded");
    for k in ["0/2", "1/2"] {
        run(&file, &sharded, &["--shard", k]);
    }
    ok(&geardyn(&["campaign", "merge", sharded.to_str().unwrap()]));
    assert_eq!(summary_text(&single), summary_text(&sharded));
    run(&file, &single, &[]);
    assert_eq!(summary_text(&single), summary_text(&sharded));
}

#[test]
fn quantiles_and_the_distribution_plot() {
    let (tmp, dir) = small_campaign("tolerance-query");
    let d = dir.to_str().unwrap();
    let csv = ok(&geardyn(&[
        "query",
        "quantiles",
        d,
        "--metric",
        "stage1_lsc_static",
        "--q",
        "0.25,0.5",
        "--above",
        "1.0",
        "--format",
        "csv",
    ]));
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let header = &rows[0];
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert_eq!(rows.len(), 3, "a row per torque: {csv}");
    // Against the summary: stage 1's static coefficient is its worse branch's, the median
    // is the nearest-rank one of the 8 draws, p_above the fraction above 1.
    let t = summary_rows(&dir);
    let m1 = floats(&t, "m1_lsc_static");
    let m2 = floats(&t, "m2_lsc_static");
    for (g, row) in rows[1..].iter().enumerate() {
        let mut worst: Vec<f64> = (8 * g..8 * g + 8).map(|i| m1[i].max(m2[i])).collect();
        worst.sort_by(f64::total_cmp);
        assert_eq!(row[col("runs")], "8");
        let p50: f64 = row[col("p50")].parse().unwrap();
        assert_eq!(p50, worst[3], "nearest rank: the 4th of 8");
        let p25: f64 = row[col("p25")].parse().unwrap();
        assert_eq!(p25, worst[1]);
        let above = worst.iter().filter(|&&x| x > 1.0).count();
        assert_eq!(row[col("exceeding")], above.to_string());
        let p: f64 = row[col("p_above")].parse().unwrap();
        assert_eq!(p, above as f64 / 8.0);
        let lo: f64 = row[col("p_above_lo95")].parse().unwrap();
        let hi: f64 = row[col("p_above_hi95")].parse().unwrap();
        assert!(
            lo <= p && p <= hi && hi - lo > 0.1,
            "8 runs: a wide interval"
        );
    }
    for (metric, why) in [
        ("peak", "no numeric column"),
        ("stage7_lsc_max", "stage 7 has no branch meshes"),
    ] {
        refused(
            &geardyn(&["query", "quantiles", d, "--metric", metric]),
            why,
        );
    }
    refused(
        &geardyn(&[
            "query",
            "quantiles",
            d,
            "--metric",
            "m1_lsc_max",
            "--q",
            "1.5",
        ]),
        "in (0, 1)",
    );

    // The per-run table of `query load-sharing`: every branch mesh's four coefficients as the
    // summary has them, and each stage's most loaded branch.
    let csv = ok(&geardyn(&["query", "load-sharing", d, "--format", "csv"]));
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|h| *h == name).unwrap();
    assert_eq!(rows.len(), 17);
    let (m1_max, m2_max) = (floats(&t, "m1_lsc_max"), floats(&t, "m2_lsc_max"));
    for (i, row) in rows[1..].iter().enumerate() {
        let stage1: f64 = row[col("stage1_lsc_max")].parse().unwrap();
        assert_eq!(stage1, m1_max[i].max(m2_max[i]));
        let static_m1: f64 = row[col("m1_lsc_static")].parse().unwrap();
        assert_eq!(static_m1, m1[i]);
    }

    let png = tmp.join("dist.png");
    let out = geardyn(&[
        "plot",
        "distribution",
        d,
        "--metric",
        "stage1_lsc_max",
        "--limit",
        "1.05",
        "--out",
        png.to_str().unwrap(),
    ]);
    ok(&out);
    assert_eq!(common::png_size(&png), (1200, 700));
}

#[test]
fn campaigns_without_random_axes_have_no_distribution() {
    let tmp = TempDir::new("tolerance-none");
    let fixed = CAMPAIGN
        .split("[[axis]]\nname = \"clocking_rad\"")
        .next()
        .unwrap()
        .to_string()
        + "[output]\nformats = []\n";
    let file = write_campaign(tmp.path(), "fixed", &fixed);
    let dir = tmp.join("c");
    run(&file, &dir, &[]);
    refused(
        &geardyn(&[
            "query",
            "quantiles",
            dir.to_str().unwrap(),
            "--metric",
            "m1_lsc_max",
        ]),
        "no random axis",
    );
}

/// The campaign with `old` replaced by `new`: its first error's text.
fn refusal(old: &str, new: &str) -> String {
    assert!(CAMPAIGN.contains(old), "{old}");
    let text = CAMPAIGN.replacen(old, new, 1);
    let base = dong_dir().join("calibrated.toml");
    let text = text.replace("\"calibrated.toml\"", &format!("\"{}\"", base.display()));
    match Campaign::from_str(&text, "t.toml", &dong_dir()) {
        Ok(_) => panic!("accepted: {new}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_random_axes_are_refused_naming_the_field() {
    let cases = [
        ("std = 0.1e-3", "std = 0.0", "std > 0"),
        (
            "seed = 7\n\n[[axis]]\nname = \"seat_x_um\"",
            "\n[[axis]]\nname = \"seat_x_um\"",
            "needs a `seed`",
        ),
        (
            "samples = 8\nseed = 7\n\n[output]",
            "samples = 9\nseed = 7\n\n[output]",
            "need equal `samples`",
        ),
        (
            "from = -10.0",
            "mean = 0.0",
            "takes `from` and `to`, not `mean`",
        ),
        (
            "distribution = \"normal\"",
            "distribution = \"normal\"\nvalues = [1.0]",
            "remove `values`",
        ),
        (
            "kind = \"random\"\ndistribution = \"normal\"",
            "distribution = \"normal\"",
            "belongs to a random axis",
        ),
        (
            "distribution = \"uniform\"",
            "distribution = \"lognormal\"",
            "unknown variant",
        ),
        (
            "samples = 8\nseed = 7\n\n[[axis]]",
            "samples = 8\nseed = 7\ncontinuation = \"up\"\n\n[[axis]]",
            "cannot be a continuation axis",
        ),
        (
            "\"gears.g2.center_error_um.0\"",
            "\"gears.g2.center_error_um.2\"",
            "is an array of 2",
        ),
    ];
    for (old, new, want) in cases {
        let e = refusal(old, new);
        assert!(e.contains(want), "{new}: `{want}` not in {e}");
        assert!(e.contains("t.toml:"), "a position: {e}");
    }
}

/// The README's tolerance example is what the code computes: runs/dong2016/tolerance.toml run
/// again, its quantile tables equal runs/dong2016/figures/tolerance_quantiles.txt, and the
/// README quotes the stage1_lsc_max table as it is.
#[test]
fn the_readme_tolerance_example_is_today() {
    let tmp = TempDir::new("tolerance-readme");
    let dir = tmp.join("tolerance");
    let file = dong_dir().join("tolerance.toml");
    run(&file, &dir, &[]);
    let d = dir.to_str().unwrap();
    let today: String = ["stage1_lsc_max", "stage1_lsc_static"]
        .iter()
        .map(|m| {
            let q = ["--q", "0.05,0.5,0.95,0.99", "--above", "1.05"];
            ok(&geardyn(
                &[&["query", "quantiles", d, "--metric", m][..], &q].concat(),
            ))
        })
        .collect();
    let committed =
        std::fs::read_to_string(dong_dir().join("figures/tolerance_quantiles.txt")).unwrap();
    assert_eq!(
        today, committed,
        "figures/tolerance_quantiles.txt is stale: run tools/reproduce.sh --paper"
    );
    let readme = std::fs::read_to_string(common::repo().join("README.md")).unwrap();
    let table: String = today.lines().take(2).map(|l| format!("{l}\n")).collect();
    assert!(
        readme.contains(&table),
        "the README does not quote:\n{table}"
    );
}
