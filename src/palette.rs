//! The colours of every figure and every Rerun view, once. A mesh has a fixed colour (its index
//! in the train), and so has a gear, the same in each PNG and each Rerun plot, spectrum and 3D
//! view, so a reader tells m1 from m4 by colour alone; curves that are neither (stages, relief
//! cases, overview series) take the series palette by their own fixed index.

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// Matplotlib's tab10: ten colours that keep their contrast on white (no pale yellow) and on
/// the Rerun viewer's dark background.
pub const SERIES: [Rgb; 10] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// Gears: ColorBrewer's Dark2, so a gear never wears a mesh's colour in the 3D view.
pub const GEARS: [Rgb; 8] = [
    [27, 158, 119],
    [217, 95, 2],
    [117, 112, 179],
    [231, 41, 138],
    [102, 166, 30],
    [230, 171, 2],
    [166, 118, 29],
    [102, 102, 102],
];

/// Curve `i` of a figure whose curves are not meshes or gears.
pub fn series(i: usize) -> Rgb {
    SERIES[i % SERIES.len()]
}

/// Mesh `index` (its position in the train).
pub fn mesh(index: usize) -> Rgb {
    series(index)
}

/// Gear `index` (its position in the train).
pub fn gear(index: usize) -> Rgb {
    GEARS[index % GEARS.len()]
}

/// Column `slot` of `slots` of a per-pair mesh: its mesh's colour, lighter for later slots
/// (towards white by at most a half), so the pairs read as one mesh yet apart.
pub fn pair(mesh_index: usize, slot: usize, slots: usize) -> Rgb {
    let share = 0.5 * slot as f64 / slots.max(1) as f64;
    mesh(mesh_index).map(|c| (f64::from(c) + (255.0 - f64::from(c)) * share).round() as u8)
}

/// The colour of what a trajectory column belongs to.
pub fn owner(o: crate::sample::Owner) -> Rgb {
    match o {
        crate::sample::Owner::Gear(g) => gear(g),
        crate::sample::Owner::Mesh(m) => mesh(m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_and_gears_are_told_apart() {
        // The Dong train's four meshes and six gears: ten distinct colours.
        let mut all: Vec<Rgb> = (0..4).map(mesh).chain((0..6).map(gear)).collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 10);
        assert_eq!(pair(2, 0, 3), mesh(2));
        assert_ne!(pair(2, 1, 3), mesh(2));
    }
}
