//! Tooth errors: pitch deviations put sidebands at their gear's shaft orders around the mesh
//! frequency, and only there; thickness errors close the backlash by half their sum, which is
//! the same model as that smaller backlash; both are refused where they make no sense.

use crate::common;

use common::{columns, compiled_from_str, example_model, example_path, model, s};

/// Amplitude of x at frequency f over evenly spaced samples t_0 + k h that cover whole
/// periods (the record: N samples of 40 cycles, the last one h before the end): the DFT sum
/// |2/N sum x_k e^{-i 2 pi f t_k}|, exact for a line on a bin, 0 for a line on another bin.
fn amplitude(t: &[f64], x: &[f64], f_hz: f64) -> f64 {
    let n = t.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let w = std::f64::consts::TAU * f_hz;
    let (re, im) = t.iter().zip(x).fold((0.0, 0.0), |(re, im), (t, x)| {
        (
            re + (x - mean) * (w * t).cos(),
            im + (x - mean) * (w * t).sin(),
        )
    });
    2.0 * (re * re + im * im).sqrt() / n
}

/// The spur pair (20 / 40 teeth) with `sets`, its mesh force over the 40 recorded cycles
/// (a whole revolution of the 40-tooth gear, so every shaft order of either gear is a bin):
/// the amplitudes at f_m + k f_m / 40 for k = -3..=3.
fn sidebands(sets: &[&str]) -> Vec<f64> {
    let m = example_model("spur_pair", &s(sets));
    let f_m = 1.0 / m.meshes[0].common.period_s;
    let [t, force] = <[Vec<f64>; 2]>::try_from(columns(&m, &["t", "m1_force"])).unwrap();
    // Evenly spaced (no event moved a sample) over exactly 40 cycles.
    let h = t[1] - t[0];
    assert!(t.windows(2).all(|w| ((w[1] - w[0]) - h).abs() < 1e-9 * h));
    assert!(((t[t.len() - 1] + h - t[0]) * f_m - 40.0).abs() < 1e-6);
    let (t, force) = (&t[..], &force[..]);
    (-3..=3)
        .map(|k| amplitude(t, force, f_m * (1.0 + f64::from(k) / 40.0)))
        .collect()
}

#[test]
fn pitch_errors_put_sidebands_at_their_gears_orders() {
    let clean = sidebands(&[]);
    let on_g1 = sidebands(&["gears.g1.pitch_errors={kind=\"normal\",std_um=2.0,seed=1}"]);
    let on_g2 = sidebands(&["gears.g2.pitch_errors={kind=\"normal\",std_um=2.0,seed=1}"]);
    let mesh_line = clean[3];
    // Without errors the response repeats every mesh period: nothing between mesh harmonics
    // (the record's numerical floor is below 1e-9 of the mesh line).
    for k in [0, 1, 2, 4, 5, 6] {
        assert!(
            clean[k] < 1e-9 * mesh_line,
            "clean k={}: {}",
            k as i32 - 3,
            clean[k]
        );
    }
    // Gear 1 (20 teeth) turns once per 20 mesh cycles: its sidebands are f_m +- 2 f_m / 40
    // (and +- 4, ...); the odd orders of the 40-tooth gear stay empty.
    for k in [1, 5] {
        assert!(
            on_g1[k] > 1e-3 * mesh_line,
            "g1 sideband {}: {}",
            k as i32 - 3,
            on_g1[k]
        );
    }
    for k in [0, 2, 4, 6] {
        assert!(
            on_g1[k] < 1e-9 * mesh_line,
            "g1 at an odd order {}: {}",
            k as i32 - 3,
            on_g1[k]
        );
    }
    // Gear 2 (40 teeth) turns once per 40 cycles: sidebands at every order, f_m +- f_m / 40 first.
    for k in [0, 1, 2, 4, 5, 6] {
        assert!(
            on_g2[k] > 1e-4 * mesh_line,
            "g2 sideband {}: {}",
            k as i32 - 3,
            on_g2[k]
        );
    }
}

#[test]
fn pitch_errors_are_the_given_steps_and_leave_the_mean_alone() {
    // One tooth of gear 2 is 3 um ahead: the cumulative deviation steps up by 3 um there and
    // back at the next tooth (less the mean, 3/40 um per tooth, the circle closing).
    let mut um = vec![0.0; 40];
    um[5] = 3.0;
    let values: Vec<String> = um.iter().map(|v| format!("{v:.1}")).collect();
    let set = format!(
        "gears.g2.pitch_errors={{kind=\"values\",um=[{}]}}",
        values.join(",")
    );
    let m = example_model("spur_pair", &[set]);
    let p = &m.meshes[0].common.pitch;
    assert!(p.teeth_m[0].is_empty(), "gear 1 has none");
    let v = &p.teeth_m[1];
    // The driven gear's deviations enter lambda negated (eq. 2's -theta_j r_b).
    let step = -(v[5] - v[4]);
    assert!((step - (3.0 - 3.0 / 40.0) * 1e-6).abs() < 1e-18, "{step}");
    assert!(v.iter().sum::<f64>().abs() < 1e-18, "about their mean");
    assert_eq!(
        m.excitation_period_cycles,
        Some(40),
        "the pitch steps repeat per revolution"
    );
    // Referenced to their mean, pitch errors leave the mean static solution (whole-mesh laws:
    // mean stiffness, the excitation's constant part) and so the static load sharing alone.
    let pitch = "gears.g3.pitch_errors={kind=\"normal\",std_um=3.0,seed=4}";
    let dong = model("calibrated", &s(&[pitch]));
    assert!(!dong.meshes[2].common.pitch.is_empty());
    let plain = model("calibrated", &[]);
    assert_eq!(
        dong.static_solution().unwrap(),
        plain.static_solution().unwrap()
    );
}

#[test]
fn thickness_errors_close_the_backlash_by_half_their_sum() {
    // On the Dong train, a thicker tooth on g2 (m1 only) is the same model as m1's smaller
    // backlash: the static load sharing moves exactly as that.
    let b = model("calibrated", &[]).meshes[0].common.half_backlash_m;
    let thick = model("calibrated", &s(&["gears.g2.tooth_thickness_error_um=6.0"]));
    let smaller = model(
        "calibrated",
        &[format!("meshes.m1.half_backlash_m={:e}", b - 3e-6)],
    );
    assert_eq!(
        thick.meshes[0].common.half_backlash_m,
        smaller.meshes[0].common.half_backlash_m
    );
    let lsc = |m: &geardyn::model::Model| {
        let sets = geardyn::load_sharing::branch_sets_of(m);
        geardyn::load_sharing::static_lsc(m, &sets)
    };
    assert_eq!(lsc(&thick), lsc(&smaller));
    assert_ne!(
        lsc(&thick),
        lsc(&model("calibrated", &[])),
        "it moves the sharing"
    );
}

#[test]
fn tooth_errors_that_make_no_sense_are_refused() {
    let text = std::fs::read_to_string(example_path("spur_pair")).unwrap();
    let refuse = |set: &str, want: &str| {
        let e = match geardyn::scenario::Base::parse_in(&text, "spur_pair.toml", None)
            .and_then(|b| b.with_overrides(&common::overrides(&[set.to_string()])))
        {
            Ok(_) => panic!("accepted {set}"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(want), "{set}: `{want}` not in {e}");
    };
    refuse(
        "gears.g1.pitch_errors={kind=\"values\",um=[1.0,2.0]}",
        "2 values for a gear of 20 teeth",
    );
    refuse(
        "gears.g1.pitch_errors={kind=\"normal\",std_um=0.0,seed=1}",
        "must be > 0",
    );
    refuse(
        "gears.g1.pitch_errors={kind=\"lognormal\",std_um=1.0,seed=1}",
        "unknown variant",
    );
    refuse(
        "gears.g1.tooth_thickness_error_um=1e6",
        "gears.g1.tooth_thickness_error_um",
    );
    // One tooth 9 mm ahead: a step larger than the pairs' overlap, (eps - 1) p_b = 7 mm here.
    let mut um = vec!["0.0".to_string(); 20];
    um[3] = "9000.0".into();
    refuse(
        &format!(
            "gears.g1.pitch_errors={{kind=\"values\",um=[{}]}}",
            um.join(",")
        ),
        "beyond its path of contact",
    );
    // The pair's half backlash is b: teeth thicker by 2 b in all would interfere at rest.
    let b_um = compiled_from_str(&text, &[]).model.meshes[0]
        .common
        .half_backlash_m
        * 1e6;
    refuse(
        &format!("gears.g1.tooth_thickness_error_um={}", 2.0 * b_um + 1.0),
        "would interfere at rest",
    );
}

#[test]
fn errors_that_open_a_mesh_at_rest_are_refused_before_the_run() {
    // 15 mrad on lay shaft s23 takes all of stage 1's load off m2 (its linear static
    // coefficient is -0.196): a run is refused before it starts and writes nothing; `share`
    // marks the scan point instead of printing the negative coefficient as a load.
    let tmp = common::TempDir::new("open-at-rest");
    let out = tmp.join("run");
    let calibrated = common::dong_dir().join("calibrated.toml");
    let run = common::geardyn(&[
        "run",
        calibrated.to_str().unwrap(),
        "--set",
        "shafts.s23.clocking_error_rad=0.015",
        "--out",
        out.to_str().unwrap(),
    ]);
    common::refused(&run, "at rest mesh m2 carries no load");
    assert!(!out.exists(), "nothing written");
    let share = common::ok(&common::geardyn(&[
        "share",
        calibrated.to_str().unwrap(),
        "--clocking",
        "s23=0.005:0.015:0.01",
    ]));
    let rows: Vec<&str> = share.lines().filter(|l| l.contains("15.0000")).collect();
    assert!(rows[0].ends_with("m2 open"), "{share}");
    assert!(
        share
            .lines()
            .any(|l| l.contains("5.0000") && !l.contains("open"))
    );
}
