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

/// The reproduction page (runs/dong2016/README.md) cannot go stale: every campaign behind it is
/// run again here, and every table, optimum and class list it quotes from
/// runs/dong2016/figures/*.txt must be what the code computes today, and must be quoted on the
/// page as it is in its file; the speed table's peaks must be today's to the digits printed.
#[test]
fn the_reproduction_page_is_what_the_code_computes() {
    let t = common::TempDir::new("reproduction_page");
    let figures = common::dong_dir().join("figures");
    let page = std::fs::read_to_string(common::dong_dir().join("README.md")).unwrap();
    let run = |campaign: &str| {
        let out = t.join(campaign);
        let file = common::dong_dir().join(format!("{campaign}.toml"));
        common::ok(&common::geardyn(&[
            "campaign",
            "run",
            &file.display().to_string(),
            "--out",
            &out.display().to_string(),
            "--quiet",
        ]));
        out.display().to_string()
    };
    let query = |args: &[&str]| common::ok(&common::geardyn(&[&["query"], args].concat()));
    let committed = |name: &str| std::fs::read_to_string(figures.join(name)).unwrap();
    let check = |name: &str, today: &str, quoted: bool| {
        assert_eq!(
            today,
            committed(name),
            "runs/dong2016/figures/{name} is stale: run tools/reproduce.sh --paper"
        );
        if quoted {
            assert!(
                page.contains(today),
                "the page does not quote figures/{name} as it is"
            );
        }
    };
    let fig4 = run("fig4");
    check("fig4_peak_kv.txt", &query(&["peak-kv", &fig4]), true);
    let window = run("fig4_window");
    check("fig4_window_max.txt", &query(&["peak-kv", &window]), true);
    check(
        "fig4_window_p95.txt",
        &query(&["peak-kv", &window, "--stat", "p95"]),
        true,
    );
    for fig in ["fig5", "fig6"] {
        let dir = run(fig);
        let table = query(&["peak-kv", &dir, "--sort", "stage1_peak_kv"]);
        let lines: Vec<&str> = table.lines().collect();
        let optimum = lines[lines.len() - 2..].join("\n") + "\n";
        check(&format!("{fig}_optimum.txt"), &optimum, true);
    }
    let sweep = t.join("bifurcation").display().to_string();
    common::ok(&common::geardyn(&[
        "sweep",
        "runs/dong2016/calibrated.toml",
        "--speed",
        "1000:12000:50",
        "--both",
        "--record-periods",
        "10",
        "--continued-discard-cycles",
        "108",
        "--set",
        "meshes.*.modification.rho_um=0",
        "--out",
        &sweep,
        "--quiet",
    ]));
    check(
        "bifurcation_responses.txt",
        &query(&["responses", &sweep]),
        true,
    );
    speed_table_is_today(&run("speed"), &page);
}

/// The rows of the page's speed table (`| 1720 | 5.46 / 4.07 | 4.34 / 3.18 | ... |`): the up
/// sweep's stage peaks at rho = 0 and 8 um, to the digits printed (3 significant).
fn speed_table_is_today(dir: &str, page: &str) {
    let summary = common::summary_rows(std::path::Path::new(dir));
    let col = |n: &str| summary.column(n).unwrap_or_else(|| panic!("{n}"));
    let (speed, rho, direction) = (col("input_speed_rpm"), col("rho_um"), col("direction"));
    let stage_peak = |row: usize, stage: &str| {
        (1..=2)
            .map(|k| {
                col(&format!(
                    "m{}_peak_kv",
                    if stage == "1" { k } else { k + 2 }
                ))
                .f64(row)
                .unwrap()
            })
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let printed = |v: f64| {
        if v < 10.0 {
            format!("{v:.2}")
        } else {
            format!("{v:.1}")
        }
    };
    let mut rows = 0;
    for line in page
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains(" / "))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let Ok(rpm) = cells[1].parse::<f64>() else {
            continue;
        };
        for (cell, r) in [(cells[2], 0.0), (cells[3], 8.0)] {
            let i = (0..summary.rows())
                .find(|&i| {
                    speed.f64(i) == Some(rpm) && rho.f64(i) == Some(r) && direction.text(i) == "up"
                })
                .unwrap_or_else(|| panic!("no run at {rpm} rpm, rho {r}"));
            let today = format!(
                "{} / {}",
                printed(stage_peak(i, "1")),
                printed(stage_peak(i, "2"))
            );
            assert_eq!(
                cell, today,
                "speed table at {rpm} rpm, rho = {r} um: the page is stale"
            );
        }
        rows += 1;
    }
    assert_eq!(rows, 5, "the speed table's rows were found");
}
