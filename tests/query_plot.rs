//! Query and plot commands end to end: answers, figures, and clear errors for bad input.

use crate::common;

use common::{TempDir, geardyn, ok, refused};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A small campaign (the smoke grid) shared by the tests of this file.
fn campaign() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = TempDir::new("qp-smoke").keep().join("smoke");
        let smoke = common::repo().join("runs/dong2016/smoke.toml");
        let out = common::campaign_run(&smoke, &dir, &[]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    })
}

fn run_dir() -> PathBuf {
    campaign().join("runs/run_id=r00004")
}

#[test]
fn peak_kv_lists_runs_and_the_optimum() {
    let text = ok(&geardyn(&[
        "query",
        "peak-kv",
        campaign().to_str().unwrap(),
    ]));
    assert!(
        text.lines().next().unwrap().contains("stage1_peak_kv"),
        "{text}"
    );
    assert_eq!(text.lines().filter(|l| l.contains(" ok ")).count(), 9);
    assert!(
        text.contains("optimum stage 1: run r0000") && text.contains("optimum stage 2:"),
        "{text}"
    );
    let grouped = ok(&geardyn(&[
        "query",
        "peak-kv",
        campaign().to_str().unwrap(),
        "--by",
        "rho_stage1_um",
    ]));
    assert_eq!(
        grouped
            .lines()
            .filter(|l| l.trim_start().starts_with(['0', '6', '9']))
            .count(),
        3,
        "{grouped}"
    );
    let json = ok(&geardyn(&[
        "query",
        "peak-kv",
        run_dir().to_str().unwrap(),
        "--format",
        "json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v[0]["run_id"], "r00004");
    assert!(v[0]["m1_peak_kv"].as_f64().unwrap() > 1.0);
    // From trajectories: output resolution, never above the full-resolution summary value.
    let traj = ok(&geardyn(&[
        "query",
        "peak-kv",
        run_dir().to_str().unwrap(),
        "--from-trajectories",
        "--format",
        "json",
    ]));
    let t: serde_json::Value = serde_json::from_str(&traj).unwrap();
    assert!(t[0]["m1_peak_kv"].as_f64().unwrap() <= v[0]["m1_peak_kv"].as_f64().unwrap() + 1e-12);
}

#[test]
fn spectrum_reports_mesh_lines() {
    let text = ok(&geardyn(&[
        "query",
        "spectrum",
        run_dir().to_str().unwrap(),
        "--signal",
        "m1_kv",
    ]));
    assert!(
        text.contains("stage 1 mesh 2475.000 Hz (order 27.000)"),
        "{text}"
    );
    // Read at the line, not at the nearest 91.667 Hz bin (1191.667 Hz): the 27-cycle window is
    // half the excitation period.
    assert!(
        text.contains("stage 2 mesh 1145.833 Hz (order 12.500): 1x 1145.833 Hz: "),
        "{text}"
    );
    assert!(text.contains("strongest other peaks"), "{text}");
}

/// A PNG file of this size (what is drawn where is tested on the figures' geometry).
fn png_check(path: &Path, size: (u32, u32)) {
    assert_eq!(common::png_size(path), size, "{}", path.display());
}

#[test]
fn the_smoke_map_puts_cells_and_lines_where_the_data_are() {
    // The quick start's figure: the axes stop at the data (0..9, no cell at negative rho),
    // every contour vertex interpolates linearly between the grid values it lies between, and
    // the fill's value there is the vertex's level (colours and lines agree).
    use geardyn::plot::contour::ContourPlot;
    let (table, _) = geardyn::query::peak_kv::peak_kv(
        &[campaign().to_path_buf()],
        &geardyn::query::peak_kv::Options {
            by: vec![],
            from_trajectories: false,
            sort: None,
            stat: geardyn::vocab::PeakStat::Max,
        },
    )
    .unwrap();
    let col = |n: &str| table.column(n).unwrap();
    let (x, y, z) = (
        col("rho_stage1_um"),
        col("rho_stage2_um"),
        col("stage1_peak_kv"),
    );
    let pts: Vec<(f64, f64, f64)> = (0..table.rows())
        .map(|i| (x.f64(i).unwrap(), y.f64(i).unwrap(), z.f64(i).unwrap()))
        .collect();
    let plot = ContourPlot::from_points("t".into(), ["x".into(), "y".into(), "z".into()], &pts, 10)
        .unwrap();
    let g = plot.geometry().unwrap();
    assert_eq!((g.x_range, g.y_range), ((0.0, 9.0), (0.0, 9.0)));
    let at = |xv: f64, yv: f64| pts.iter().find(|p| p.0 == xv && p.1 == yv).unwrap().2;
    for (level, parts) in &g.lines {
        for &(px, py) in parts.iter().flatten() {
            // The vertex lies on a grid line; the field interpolated along it equals the level.
            let on_x = [0.0, 6.0, 9.0].iter().find(|v| (px - **v).abs() < 1e-9);
            let on_y = [0.0, 6.0, 9.0].iter().find(|v| (py - **v).abs() < 1e-9);
            let grid = [0.0, 6.0, 9.0];
            let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
            let value = match (on_x, on_y) {
                (Some(&gx), _) => {
                    let k = grid
                        .windows(2)
                        .position(|w| py >= w[0] - 1e-12 && py <= w[1] + 1e-12)
                        .unwrap();
                    let t = (py - grid[k]) / (grid[k + 1] - grid[k]);
                    lerp(at(gx, grid[k]), at(gx, grid[k + 1]), t)
                }
                (None, Some(&gy)) => {
                    let k = grid
                        .windows(2)
                        .position(|w| px >= w[0] - 1e-12 && px <= w[1] + 1e-12)
                        .unwrap();
                    let t = (px - grid[k]) / (grid[k + 1] - grid[k]);
                    lerp(at(grid[k], gy), at(grid[k + 1], gy), t)
                }
                (None, None) => panic!("vertex ({px}, {py}) is on no grid line"),
            };
            assert!(
                (value - level).abs() < 1e-9,
                "level {level} at ({px}, {py}) reads {value}"
            );
            let fill = plot.value_at(px, py).unwrap();
            assert!(
                (fill - level).abs() < 1e-9,
                "fill {fill} on the {level} line"
            );
        }
    }
}

#[test]
fn plots_are_drawn() {
    let tmp = TempDir::new("plots");
    let dir = tmp.path();
    let c = campaign().to_str().unwrap();
    let r = run_dir();
    let contour = dir.join("contour.png");
    ok(&geardyn(&[
        "plot",
        "contour",
        c,
        "--x",
        "rho_stage1_um",
        "--y",
        "rho_stage2_um",
        "--z",
        "stage1_peak_kv",
        "--out",
        contour.to_str().unwrap(),
        "--size",
        "900x600",
    ]));
    png_check(&contour, (900, 600));
    let series = dir.join("series.png");
    ok(&geardyn(&[
        "plot",
        "series",
        r.to_str().unwrap(),
        "--out",
        series.to_str().unwrap(),
        "--size",
        "1000x500",
    ]));
    png_check(&series, (1000, 500));
    let spectrum = dir.join("spectrum.png");
    ok(&geardyn(&[
        "plot",
        "spectrum",
        r.to_str().unwrap(),
        "--signal",
        "m1_kv",
        "m3_kv",
        "--out",
        spectrum.to_str().unwrap(),
    ]));
    png_check(&spectrum, (1200, 700));
    // Without a system font the embedded one draws; a bad GEARDYN_FONT is named.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args([
            "plot",
            "series",
            r.to_str().unwrap(),
            "--out",
            dir.join("f.png").to_str().unwrap(),
        ])
        .env("GEARDYN_FONT", "/nonexistent/font.ttf")
        .output()
        .unwrap();
    refused(&out, "GEARDYN_FONT=/nonexistent/font.ttf");
    let svg = dir.join("series.svg");
    ok(&geardyn(&[
        "plot",
        "series",
        r.to_str().unwrap(),
        "--signal",
        "m3_force",
        "--out",
        svg.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("<polyline"),
        "not a drawn SVG"
    );
}

/// A bad choice on a query's command line is said once, naming the flag, with no "invalid
/// input" header (that is for scenario files, whose errors carry file:line:col).
#[test]
fn a_bad_sort_column_is_said_once() {
    let c = campaign().to_str().unwrap();
    let err = refused(
        &geardyn(&["query", "peak-kv", c, "--sort", "bad"]),
        "--sort bad: no such column",
    );
    assert_eq!(err.matches("--sort bad").count(), 1, "{err}");
    assert!(!err.contains("invalid input"), "{err}");
}

#[test]
fn bad_input_gets_clear_errors() {
    let tmp = TempDir::new("bad");
    let dir = tmp.path();
    let d = dir.to_str().unwrap();
    // A directory that is no campaign and no run.
    refused(
        &geardyn(&["query", "peak-kv", d]),
        "neither a campaign directory",
    );
    refused(
        &geardyn(&[
            "plot",
            "contour",
            d,
            "--x",
            "a",
            "--y",
            "b",
            "--z",
            "c",
            "--out",
            "/tmp/x.png",
        ]),
        "neither a campaign directory",
    );
    // A missing path.
    refused(
        &geardyn(&["query", "spectrum", &format!("{d}/nothing")]),
        "no trajectory here",
    );
    // A truncated trajectory.
    let src = std::fs::read(run_dir().join("trajectory.parquet")).unwrap();
    let cut = dir.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::write(cut.join("trajectory.parquet"), &src[..src.len() / 2]).unwrap();
    refused(
        &geardyn(&["query", "spectrum", cut.to_str().unwrap()]),
        "truncated or corrupt",
    );
    refused(
        &geardyn(&[
            "plot",
            "series",
            cut.to_str().unwrap(),
            "--out",
            &format!("{d}/s.png"),
        ]),
        "trajectory.parquet",
    );
    // An unknown column.
    refused(
        &geardyn(&[
            "query",
            "spectrum",
            run_dir().to_str().unwrap(),
            "--signal",
            "m9_kv",
        ]),
        "no column `m9_kv`",
    );
    refused(
        &geardyn(&[
            "plot",
            "contour",
            campaign().to_str().unwrap(),
            "--x",
            "rho_stage1_um",
            "--y",
            "rho_stage2_um",
            "--z",
            "m1_peek_kv",
            "--out",
            &format!("{d}/c.png"),
        ]),
        "no column `m1_peek_kv`",
    );
    // An empty window.
    refused(
        &geardyn(&[
            "query",
            "spectrum",
            run_dir().to_str().unwrap(),
            "--from",
            "10",
            "--to",
            "11",
        ]),
        "holds 0 samples",
    );
    // An unknown --by axis, a bad image name.
    refused(
        &geardyn(&[
            "query",
            "peak-kv",
            campaign().to_str().unwrap(),
            "--by",
            "speed",
        ]),
        "no such axis",
    );
    refused(
        &geardyn(&[
            "plot",
            "series",
            run_dir().to_str().unwrap(),
            "--out",
            &format!("{d}/s.jpg"),
        ]),
        "must end in .png or .svg",
    );
    assert!(!dir.join("s.png").exists() && !dir.join("c.png").exists());
}

#[test]
fn peak_kv_takes_the_per_cycle_statistic_asked_for() {
    let dir = campaign().to_str().unwrap();
    let text = ok(&geardyn(&["query", "peak-kv", dir, "--stat", "p95"]));
    let header = text.lines().next().unwrap();
    assert!(
        header.contains("m1_peak_kv_p95") && header.contains("stage2_peak_kv_p95"),
        "{header}"
    );
    assert!(
        !header.contains("m1_peak_kv "),
        "only the statistic asked for: {header}"
    );
    assert!(
        text.contains("optimum stage 1: run r0000") && text.contains("p95 of the cycle peaks' Kv"),
        "{text}"
    );
    // Each run's p95 is at most its record peak (read from the same summary table).
    let csv = ok(&geardyn(&["query", "peak-kv", dir, "--format", "csv"]));
    let p95 = ok(&geardyn(&[
        "query", "peak-kv", dir, "--format", "csv", "--stat", "p95",
    ]));
    let col = |text: &str, name: &str| -> Vec<f64> {
        let mut lines = text.lines();
        let k = lines
            .next()
            .unwrap()
            .split(',')
            .position(|c| c == name)
            .unwrap();
        lines
            .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
            .collect()
    };
    let (max, p) = (col(&csv, "m2_peak_kv"), col(&p95, "m2_peak_kv_p95"));
    assert!(max.iter().zip(&p).all(|(a, b)| b <= a), "{max:?} {p:?}");
    // Only the record's peak can be recomputed from a trajectory.
    refused(
        &geardyn(&[
            "query",
            "peak-kv",
            dir,
            "--stat",
            "p95",
            "--from-trajectories",
        ]),
        "--from-trajectories recomputes the record's peak",
    );
}

/// Other peaks are local maxima above a floor (bins of 1e-16 were listed as 0.000000), a
/// harmonic beyond --harmonics is one of them (the spur pair's 4x was hidden), and amplitudes
/// keep their significant digits.
#[test]
fn other_peaks_are_real_and_amplitudes_keep_their_digits() {
    let t = TempDir::new("spectrum-peaks");
    let run = t.join("spur");
    ok(&geardyn(&[
        "run",
        common::example_path("spur_pair").to_str().unwrap(),
        "--formats",
        "parquet",
        "--out",
        run.to_str().unwrap(),
    ]));
    let text = ok(&geardyn(&["query", "spectrum", run.to_str().unwrap()]));
    let peaks = text
        .lines()
        .find(|l| l.contains("strongest other peaks"))
        .unwrap();
    assert!(peaks.contains("8000.000 Hz (order 80.000)"), "{peaks}");
    assert!(!text.contains("0.000000"), "{text}");
    assert!(text.contains("1x 2000.000 Hz: 7.374e-4"), "{text}");
    // Frequencies are multiples of 1 / (n dt) with the run's own step: 50 Hz is 50.0, not
    // 50.00000000000004 (the step measured from the time column).
    let json = ok(&geardyn(&[
        "query",
        "spectrum",
        run.to_str().unwrap(),
        "--format",
        "json",
    ]));
    let rows: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        rows[1]["frequency_hz"],
        serde_json::json!(50.0),
        "{}",
        rows[1]
    );
    // A campaign folder is not a run: say which to give.
    refused(
        &geardyn(&["query", "spectrum", campaign().to_str().unwrap()]),
        "is a campaign directory, not a run: give one of its runs",
    );
}

/// How far outside its plot area a series' stroke may reach: half the 2 px line width, rounded
/// up, where a line runs along the area's edge.
const STROKE_OVERHANG_PX: i32 = 2;

/// A PNG's pixels as RGB rows.
fn rgb_pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Pixels of the colours of its `n` series inside and outside every plot area (grown by the
/// stroke's overhang) of a figure. (Only theirs: anti-aliased black text has greys of its own.)
fn series_pixels(path: &Path, drawn: &geardyn::plot::Drawn, n: usize) -> (usize, Vec<(u32, u32)>) {
    let colours = &geardyn::palette::SERIES[..n];
    let (w, h, px) = rgb_pixels(path);
    let inside = |x: i32, y: i32| {
        drawn.plot_areas.iter().any(|b| {
            let o = STROKE_OVERHANG_PX;
            x >= b.x.0 - o && x < b.x.1 + o && y >= b.y.0 - o && y < b.y.1 + o
        })
    };
    let (mut n_in, mut stray) = (0, Vec::new());
    for y in 0..h {
        for x in 0..w {
            let i = 3 * (y * w + x) as usize;
            let rgb = [px[i], px[i + 1], px[i + 2]];
            if colours.contains(&rgb) {
                if inside(x as i32, y as i32) {
                    n_in += 1;
                } else {
                    stray.push((x, y));
                }
            }
        }
    }
    (n_in, stray)
}

/// plotters #549: a wide line's acute joints (the sharp Kv peaks of Fig. 4 at rho = 0) drew
/// strokes out of the plot area, up through the title. No series colour may be outside the
/// plot areas, in a Kv series, a spectrum and the STE figure; and the lines are drawn (many
/// series pixels inside).
#[test]
fn no_series_line_leaves_its_plot_area() {
    use geardyn::plot::{render, series::SeriesPlot};
    let t = TempDir::new("qp-stray");
    let fig4 = t.join("fig4");
    ok(&geardyn(&[
        "campaign".as_ref(),
        "run".as_ref(),
        common::dong_dir().join("fig4.toml").as_os_str(),
        "--out".as_ref(),
        fig4.as_os_str(),
        "--quiet".as_ref(),
    ]));
    let traj = fig4.join("runs/run_id=r00000/trajectory.parquet");
    let signals = geardyn::archive::read_signals(
        &traj,
        &["m1_kv".to_string(), "m2_kv".to_string()],
        geardyn::archive::Window {
            from_s: Some(0.2003),
            to_s: Some(0.2053),
        },
    )
    .unwrap();
    let png = t.join("fig4.png");
    let plot = SeriesPlot {
        title: "Fig. 4".into(),
        signals,
    };
    let drawn = render(&png, (1100, 450), &plot).unwrap();
    assert_eq!(drawn.plot_areas.len(), 1);
    let (n_in, stray) = series_pixels(&png, &drawn, 2);
    assert!(
        n_in > 5000,
        "only {n_in} line pixels: the lines were not drawn"
    );
    assert!(
        stray.is_empty(),
        "{} stray pixels, first {:?}",
        stray.len(),
        &stray[..stray.len().min(5)]
    );
    // The stage-2 panel draws m3 and m4 in their own fixed colours, not the first two.
    let signals = geardyn::archive::read_signals(
        &traj,
        &["m3_kv".to_string(), "m4_kv".to_string()],
        geardyn::archive::Window::default(),
    )
    .unwrap();
    let png = t.join("stage2.png");
    render(
        &png,
        (1100, 450),
        &SeriesPlot {
            title: "2".into(),
            signals,
        },
    )
    .unwrap();
    let (w, h, px) = rgb_pixels(&png);
    let count = |c: [u8; 3]| {
        (0..(w * h) as usize)
            .filter(|i| px[3 * i..3 * i + 3] == c)
            .count()
    };
    let mesh = geardyn::palette::mesh;
    assert!(count(mesh(2)) > 1000 && count(mesh(3)) > 1000);
    assert_eq!((count(mesh(0)), count(mesh(1))), (0, 0));
}

/// Every mesh wears one fixed colour in every Rerun plot (Kv, force: the m1 had two)
/// and the meshes' colours differ; the owners read back from a trajectory's stored meanings
/// are the layout's own, so a PNG of a stored run colours m3 as the live view does.
#[test]
fn a_mesh_has_one_colour_everywhere_and_owners_read_back() {
    use geardyn::rerun::view::{SeriesLayout, series_colours, series_groups};
    use geardyn::sample::{ChannelLayout, Source};
    let model = common::model("reference", &[]);
    let layout = ChannelLayout::of(&model);
    let mut colour_of_mesh: Vec<Option<geardyn::palette::Rgb>> = vec![None; model.meshes.len()];
    for g in series_groups(&layout, SeriesLayout::PerQuantity) {
        for (s, c) in g.sources.iter().zip(series_colours(&g.sources)) {
            if let Source::Mesh { mesh, .. } = *s {
                let seen = colour_of_mesh[mesh].get_or_insert(c);
                assert_eq!(*seen, c, "{}: mesh {mesh} changes colour", g.entity);
            }
        }
    }
    let mut all: Vec<_> = colour_of_mesh.into_iter().map(Option::unwrap).collect();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), model.meshes.len(), "two meshes share a colour");
    let owners =
        geardyn::sample::owners_of_meanings(layout.channels().iter().map(|c| c.meaning.as_str()));
    let expected: Vec<_> = layout.channels().iter().map(|c| c.source.owner()).collect();
    assert_eq!(owners, expected);
}

/// The 3D view's gear labels: on their own pitch circles, none two at one place. On the Dong
/// train the lay shafts' coaxial gears (g2 and g3, g4 and g5) sit at one centre in the top
/// view; their labels are still apart by more than a tenth of the smaller pitch radius.
#[test]
fn gear_labels_in_the_3d_view_are_apart() {
    use geardyn::rerun::view::{View, label_angle_rad};
    let model = common::model("reference", &[]);
    let view = View::new(&model, 1);
    let at: Vec<(f64, f64, f64)> = view
        .gears
        .iter()
        .map(|g| {
            let a = label_angle_rad(&view, g);
            let r = g.pitch_radius_m;
            (g.center_m[0] + r * a.cos(), g.center_m[1] + r * a.sin(), r)
        })
        .collect();
    for (i, a) in at.iter().enumerate() {
        for (j, b) in at.iter().enumerate().skip(i + 1) {
            let d = (a.0 - b.0).hypot(a.1 - b.1);
            assert!(
                d > 0.1 * a.2.min(b.2),
                "{} and {}: labels {d} m apart",
                view.gears[i].id,
                view.gears[j].id
            );
        }
    }
}
