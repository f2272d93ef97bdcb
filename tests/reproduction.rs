//! The paper's qualitative conclusions on a reduced Fig. 5 grid (calibrated set, full standard
//! window): each stage's peak Kv depends mostly on its own stage's modification amount, and the
//! best amount lowers the peak well below rho = 0.

use crate::common;

use geardyn::campaign::{Campaign, CampaignOptions, run_campaign};

const RHO: [f64; 3] = [0.0, 8.0, 16.0];

#[test]
fn own_stage_dominates_and_modification_helps() {
    let text = "[campaign]\nname = \"fig5-reduced\"\nbase = \"calibrated.toml\"\n[output]\nformats = []\n\
        [[axis]]\nname = \"rho1\"\nkeys = [\"meshes.m1.modification.rho_um\", \"meshes.m2.modification.rho_um\"]\nvalues = [0.0, 8.0, 16.0]\n\
        [[axis]]\nname = \"rho2\"\nkeys = [\"meshes.m3.modification.rho_um\", \"meshes.m4.modification.rho_um\"]\nvalues = [0.0, 8.0, 16.0]\n";
    let c = Campaign::from_str(
        text,
        "fig5-reduced.toml",
        &common::repo().join("runs/dong2016"),
    )
    .unwrap();
    let out = std::env::temp_dir().join(format!("geardyn-repro-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let r = run_campaign(
        &c,
        &CampaignOptions {
            out: out.clone(),
            jobs: 0,
            resume: false,
            quiet: true,
            shard: geardyn::campaign::Shard::ALL,
            live: None,
        },
    )
    .unwrap();
    assert_eq!(r.counts.ok, 9);
    let t = geardyn::archive::read_table(&out.join("summary.parquet")).unwrap();
    // peak[stage][i1][i2]: the larger peak of the stage's two meshes.
    let col = |n: &str| t.column(n).unwrap();
    let mut peak = [[[0.0; 3]; 3]; 2];
    for row in 0..t.rows() {
        let i1 = RHO
            .iter()
            .position(|&v| v == col("rho1").f64(row).unwrap())
            .unwrap();
        let i2 = RHO
            .iter()
            .position(|&v| v == col("rho2").f64(row).unwrap())
            .unwrap();
        let p = |m: &str| col(&format!("{m}_peak_kv")).f64(row).unwrap();
        peak[0][i1][i2] = p("m1").max(p("m2"));
        peak[1][i1][i2] = p("m3").max(p("m4"));
    }
    let range = |v: [f64; 3]| {
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    for stage in 0..2 {
        // Mean change of the stage's peak along its own axis vs along the other stage's axis.
        let own: f64 = (0..3)
            .map(|k| {
                range(if stage == 0 {
                    [peak[0][0][k], peak[0][1][k], peak[0][2][k]]
                } else {
                    peak[1][k]
                })
            })
            .sum::<f64>()
            / 3.0;
        let other: f64 = (0..3)
            .map(|k| {
                range(if stage == 0 {
                    peak[0][k]
                } else {
                    [peak[1][0][k], peak[1][1][k], peak[1][2][k]]
                })
            })
            .sum::<f64>()
            / 3.0;
        // Conclusion 1 of the paper. Factor 2: the measured ratios are about 4 (stage 1) and 13
        // (stage 2); at rho1 = 0 the separating stage 1 is sensitive to everything.
        assert!(
            own > 2.0 * other,
            "stage {}: own-axis change {own:.3} vs other-axis change {other:.3}",
            stage + 1
        );
        // The best modification amount cuts the peak well below rho = 0 (paper, Fig. 4: 3.6 ->
        // 1.6 and 2.1 -> 1.5). Measured here about 40 % (stage 1) and 22 % (stage 2): at least 15 %.
        let at = |i: usize, j: usize| {
            if stage == 0 {
                peak[0][i][j]
            } else {
                peak[1][j][i]
            }
        };
        for k in 0..3 {
            let unmodified = at(0, k);
            let best = (0..3).map(|i| at(i, k)).fold(f64::INFINITY, f64::min);
            assert!(
                best < 0.85 * unmodified,
                "stage {}: best {best:.3} vs rho = 0 {unmodified:.3}",
                stage + 1
            );
        }
    }
}
