//! The phase portraits of a run's recording, in one view: each mesh's deflection lambda - b
//! against its rate over the last period T_e of the record, with the Poincaré section points
//! marked (one view, not one per mesh: each figure's entities cost the .rrd several kB). Both in
//! micrometres (the rate over the mesh's angular frequency, so a harmonic vibration at mesh
//! frequency is a circle and the 2D view's equal axes show it undistorted). A periodic orbit
//! is one closed curve through its section point; a period-n one passes n; a chaotic one fills
//! a band, its section a cloud.

use super::overview::{Curve, Series, Style, draw_curve};
use crate::model::Model;
use crate::response::Section;
use crate::sample::Sample;
use rerun::RecordingStream;

/// The portrait shows this many excitation periods T_e (or reference cycles, with no common
/// period) at the end of the record.
pub const PORTRAIT_PERIODS: u64 = 1;
/// Most samples a portrait keeps per mesh (a longer window is thinned to it): 900 over the
/// standard run's T_e of 54 cycles, 17 per mesh cycle, so its .rrd stays within 2x its Parquet.
pub const MAX_PORTRAIT_SAMPLES: usize = 1_000;

/// Each mesh's last samples, in a ring (allocated once).
pub struct PhaseAccumulator {
    meshes: Vec<PhaseMesh>,
    capacity: usize,
    /// Keep every `stride`-th written sample.
    stride: u64,
    seen: u64,
    ring: Vec<[f64; 2]>,
    count: usize,
}

/// What a mesh's portrait needs from the model.
struct PhaseMesh {
    id: String,
    half_backlash_m: f64,
    /// 1 / (2 pi f_mesh) [s].
    rate_to_m_s: f64,
}

impl PhaseAccumulator {
    /// For a sink written every `every`-th recorded step.
    pub fn new(model: &Model, every: u32) -> Self {
        let cycles = model.excitation_period_cycles.unwrap_or(1) * PORTRAIT_PERIODS;
        let cycles = cycles.min(model.settings.record_cycles.max(1));
        let written = cycles * model.grid.steps_per_mesh_period / u64::from(every.max(1));
        let stride = written.div_ceil(MAX_PORTRAIT_SAMPLES as u64).max(1);
        let capacity = (written / stride).max(1) as usize;
        let meshes: Vec<PhaseMesh> = model
            .meshes
            .iter()
            .map(|m| PhaseMesh {
                id: m.common.id.clone(),
                half_backlash_m: m.common.half_backlash_m,
                rate_to_m_s: m.common.period_s / std::f64::consts::TAU,
            })
            .collect();
        Self {
            ring: Vec::with_capacity(capacity * meshes.len()),
            meshes,
            capacity,
            stride,
            seen: 0,
            count: 0,
        }
    }

    pub fn push(&mut self, s: &Sample) {
        self.seen += 1;
        if !(self.seen - 1).is_multiple_of(self.stride) {
            return;
        }
        let n = self.meshes.len();
        let at = (self.count % self.capacity) * n;
        for (k, (m, ms)) in self.meshes.iter().zip(s.meshes).enumerate() {
            let p = [
                (ms.lambda_m - m.half_backlash_m) * 1e6,
                ms.lambda_dot_m_s * m.rate_to_m_s * 1e6,
            ];
            if self.ring.len() < self.capacity * n {
                self.ring.push(p);
            } else {
                self.ring[at + k] = p;
            }
        }
        self.count += 1;
    }

    /// Mesh `k`'s samples kept, oldest first.
    fn orbit(&self, k: usize) -> Vec<(f64, f64)> {
        let n = self.meshes.len();
        let kept = self.ring.len() / n.max(1);
        let oldest = if self.count > kept {
            self.count % kept
        } else {
            0
        };
        (0..kept)
            .map(|j| self.ring[((oldest + j) % kept) * n + k])
            .map(|p| (p[0], p[1]))
            .collect()
    }

    /// One figure of every mesh: its orbit (a colour each), and the section points (one
    /// colour: they lie on their meshes' orbits).
    pub fn figure(&self, section: Option<&Section>) -> Curve {
        let mut series: Vec<Series> = self
            .meshes
            .iter()
            .enumerate()
            .map(|(k, m)| Series {
                name: format!("{} over the last {PORTRAIT_PERIODS} T_e", m.id),
                points: self.orbit(k),
                style: Style::Line,
            })
            .collect();
        if let Some(s) = section {
            let points = s
                .points()
                .flat_map(|(_, _, v)| {
                    self.meshes
                        .iter()
                        .enumerate()
                        .map(move |(k, m)| (v[2 * k] * 1e6, v[2 * k + 1] * m.rate_to_m_s * 1e6))
                })
                .collect();
            series.push(Series {
                name: "section points (every T_e)".into(),
                points,
                style: Style::Points,
            });
        }
        Curve {
            title: "Phase portraits".into(),
            x_name: "deflection lambda - b [um]".into(),
            y_name: "rate / mesh angular frequency [um]".into(),
            series,
            marker: None,
        }
    }
}

/// Log the portraits under [`PHASE_ENTITY`].
pub fn log_portraits(rec: &RecordingStream, figure: &Curve) -> rerun::RecordingStreamResult<()> {
    draw_curve(rec, PHASE_ENTITY, figure)
}

/// The entity the portraits are logged under.
pub const PHASE_ENTITY: &str = "/phase";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ring_keeps_the_last_samples_in_order() {
        let mut a = PhaseAccumulator {
            meshes: vec![PhaseMesh {
                id: "m1".into(),
                half_backlash_m: 0.0,
                rate_to_m_s: 1.0,
            }],
            capacity: 3,
            stride: 1,
            seen: 0,
            count: 0,
            ring: Vec::new(),
        };
        for j in 0..5 {
            let m = [crate::sample::MeshSample {
                lambda_m: j as f64 * 1e-6,
                ..Default::default()
            }];
            a.push(&Sample {
                t_s: 0.0,
                q: &[],
                v: &[],
                meshes: &m,
                bearing_axial_n: &[],
            });
        }
        let xs: Vec<f64> = a.orbit(0).iter().map(|p| p.0.round()).collect();
        assert_eq!(xs, [2.0, 3.0, 4.0]);
    }
}
