//! Scales, colours and labels shared by every figure geardyn draws: the PNG and SVG plots
//! (`plot`, with plotters) and the maps and curves of the campaign overview (`rerun`). No
//! drawing library here: values in, ranges, colours, levels and text out, so a value has the
//! same colour and the same tick label wherever it is shown.

/// Colour of a cell without a value (a failed run).
pub const MISSING: [u8; 3] = [200, 200, 200];

/// Bands of a colour bar, bottom to top.
pub const COLOUR_BAR_BANDS: usize = 100;

/// Viridis (matplotlib's default, readable in grey and by colour-blind readers) at eight evenly
/// spaced anchors, interpolated linearly between them.
const VIRIDIS: [[u8; 3]; 8] = [
    [68, 1, 84],
    [70, 50, 127],
    [54, 92, 141],
    [39, 127, 143],
    [31, 162, 136],
    [74, 194, 110],
    [160, 219, 57],
    [254, 232, 37],
];

/// Viridis at t in [0, 1] (clamped).
pub fn viridis(t: f64) -> [u8; 3] {
    let a = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let (lo, hi) = (a.floor() as usize, a.ceil() as usize);
    // The weight of the lower anchor: 0 on an anchor, so the anchor's colour exactly.
    let w_lo = a.ceil() - a;
    let mix = |k: usize| {
        let v = (1.0 - w_lo) * f64::from(VIRIDIS[hi][k]) + w_lo * f64::from(VIRIDIS[lo][k]);
        v.round() as u8
    };
    [mix(0), mix(1), mix(2)]
}

/// A linear colour scale over [lo, hi].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    pub lo: f64,
    pub hi: f64,
}

impl ColourScale {
    /// The scale over the finite values; (0, 1) when there are none.
    pub fn over(values: impl IntoIterator<Item = f64>) -> Self {
        let (lo, hi) = finite_range(values).unwrap_or((0.0, 1.0));
        Self { lo, hi }
    }

    /// The colour of v (clamped to the scale; a flat scale is its lowest colour).
    pub fn rgb(&self, v: f64) -> [u8; 3] {
        let span = self.hi - self.lo;
        viridis(if span > 0.0 {
            (v - self.lo) / span
        } else {
            0.0
        })
    }

    /// The colour of a value, or [`MISSING`].
    pub fn rgb_or_missing(&self, v: Option<f64>) -> [u8; 3] {
        v.filter(|v| v.is_finite()).map_or(MISSING, |v| self.rgb(v))
    }

    /// A colour bar as `n` bands from lo to hi: (from, to, the colour of the band's middle).
    pub fn bands(&self, n: usize) -> Vec<(f64, f64, [u8; 3])> {
        let at = |k: usize| self.lo + (self.hi - self.lo) * k as f64 / n as f64;
        (0..n)
            .map(|k| {
                let (a, b) = (at(k), at(k + 1));
                (a, b, self.rgb(0.5 * (a + b)))
            })
            .collect()
    }
}

/// Lowest and highest finite value, if there is one.
pub fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

/// Lower and upper end of finite values, padded by 5 % (a flat line gets a unit band).
pub fn padded_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let Some((lo, hi)) = finite_range(values) else {
        return (0.0, 1.0);
    };
    let pad = 0.05 * (hi - lo);
    if pad > 0.0 {
        (lo - pad, hi + pad)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

/// Most levels [`nice_levels`] gives for one request (more would be unreadable).
pub const MAX_LEVELS: usize = 100;

/// About `n` round levels strictly between lo and hi (steps of 1, 2 or 5 times a power of ten).
pub fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi <= lo || !lo.is_finite() || !hi.is_finite() {
        return vec![lo];
    }
    let raw = (hi - lo) / n.clamp(1, MAX_LEVELS) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    // At most about 2n + 2 levels by construction; the bound guards rounding.
    (first..=last)
        .take(2 * MAX_LEVELS + 2)
        .map(|k| k as f64 * step)
        .filter(|l| *l > lo && *l < hi)
        .collect()
}

/// A readable axis label from a column name and its unit: `rho_stage1_um` -> `rho_stage1 [um]`.
pub fn axis_label(name: &str, unit: &str) -> String {
    for (suffix, u) in [
        ("_um", "um"),
        ("_rpm", "rpm"),
        ("_hz", "Hz"),
        ("_Nm", "N m"),
        ("_s", "s"),
        ("_m", "m"),
    ] {
        if let Some(stem) = name.strip_suffix(suffix) {
            return format!("{stem} [{u}]");
        }
    }
    if unit.is_empty() || unit == "1" {
        if name.ends_with("kv") {
            return format!("{name} [-]");
        }
        return name.to_string();
    }
    format!("{name} [{unit}]")
}

/// A tick label: few digits, no trailing zeros.
/// `x` with `digits` significant digits: decimals from 1e-3 to 1e4, else scientific.
pub fn significant(x: f64, digits: usize) -> String {
    let m = x.abs();
    if m == 0.0 || !m.is_finite() {
        format!("{x}")
    } else if (1e-3..1e4).contains(&m) {
        let decimals = (digits as i32 - 1 - m.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits - 1)
    }
}

pub fn tick_label(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_runs_from_purple_to_yellow_through_its_anchors() {
        assert_eq!(viridis(0.0), VIRIDIS[0]);
        assert_eq!(viridis(1.0), VIRIDIS[7]);
        assert_eq!(viridis(3.0 / 7.0), VIRIDIS[3]);
        assert_eq!(viridis(-1.0), VIRIDIS[0], "clamped");
        assert_eq!(viridis(f64::INFINITY), VIRIDIS[7]);
        // Halfway between two anchors: their mean, rounded.
        let mid = viridis(0.5 / 7.0);
        for k in 0..3 {
            let mean = (f64::from(VIRIDIS[0][k]) + f64::from(VIRIDIS[1][k])) / 2.0;
            assert!((f64::from(mid[k]) - mean).abs() <= 0.5, "{mid:?}");
        }
    }

    #[test]
    fn a_scale_spans_the_finite_values_and_greys_the_missing() {
        let s = ColourScale::over([2.0, f64::NAN, 4.0]);
        assert_eq!((s.lo, s.hi), (2.0, 4.0));
        assert_eq!(s.rgb(2.0), VIRIDIS[0]);
        assert_eq!(s.rgb(4.0), VIRIDIS[7]);
        assert_eq!(s.rgb_or_missing(None), MISSING);
        assert_eq!(s.rgb_or_missing(Some(f64::NAN)), MISSING);
        assert_eq!(
            ColourScale::over([f64::NAN]),
            ColourScale { lo: 0.0, hi: 1.0 }
        );
        let flat = ColourScale { lo: 1.0, hi: 1.0 };
        assert_eq!(flat.rgb(1.0), VIRIDIS[0]);
        // The bar's bands tile the scale, bottom to top.
        let b = s.bands(4);
        assert_eq!((b[0].0, b[3].1), (2.0, 4.0));
        assert!(b.windows(2).all(|w| w[0].1 == w[1].0));
    }

    #[test]
    fn ranges_and_levels() {
        assert_eq!(finite_range([f64::NAN, 3.0, -1.0]), Some((-1.0, 3.0)));
        assert_eq!(finite_range([f64::NAN]), None);
        assert_eq!(padded_range([0.0, 10.0]), (-0.5, 10.5));
        assert_eq!(padded_range([2.0]), (1.5, 2.5));
        assert_eq!(padded_range([]), (0.0, 1.0));
        let l = nice_levels(0.0, 1.0, 5);
        assert!(
            l.len() == 4
                && l.iter()
                    .zip([0.2, 0.4, 0.6, 0.8])
                    .all(|(a, b)| (a - b).abs() < 1e-12),
            "{l:?}"
        );
        assert!(nice_levels(0.0, 1.0, 1_000_000_000).len() <= 2 * MAX_LEVELS + 2);
        assert_eq!(nice_levels(1.0, 1.0, 5), vec![1.0]);
    }

    #[test]
    fn labels() {
        assert_eq!(axis_label("rho_stage1_um", ""), "rho_stage1 [um]");
        assert_eq!(axis_label("m1_peak_kv", "1"), "m1_peak_kv [-]");
        assert_eq!(axis_label("force", "N"), "force [N]");
        assert_eq!(tick_label(1.5), "1.5");
        assert_eq!(tick_label(-0.0001), "-1.0e-4");
        assert_eq!(tick_label(-0.0), "0");
    }
}
