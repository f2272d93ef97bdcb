//! What follows from how the train is connected: shaft groups, nominal speeds, the direction of
//! power flow, the nominal static force of every mesh (the Kv denominator, MODEL.md section 5),
//! stages, and the free rigid rotation that the output torque must balance.

use crate::scenario::{RotationSense, Scenario};
use std::collections::VecDeque;

/// A topology problem, at the dotted path of the field to fix.
#[derive(Debug, Clone)]
pub struct TopologyError {
    pub path: String,
    pub message: String,
}

fn err(path: impl Into<String>, message: impl Into<String>) -> TopologyError {
    TopologyError {
        path: path.into(),
        message: message.into(),
    }
}

/// Derived, per-gear and per-mesh facts of a connected, consistent train.
#[derive(Debug, Clone)]
pub struct Topology {
    pub input: usize,
    pub output: usize,
    /// Nominal angular speed of each gear [rad/s], in its own sense.
    pub speed_rad_s: Vec<f64>,
    /// Rigid rotation of each gear per radian of the input gear (base-radius ratios).
    pub rigid_rotation: Vec<f64>,
    /// Mesh s: driver and driven gear indices.
    pub mesh_gears: Vec<(usize, usize)>,
    /// Mesh period [s].
    pub mesh_period_s: Vec<f64>,
    /// Nominal static force [N]: the driver group's torque shared equally by its meshes.
    pub static_force_n: Vec<f64>,
    /// Stage number, 1 for meshes driven by the input group.
    pub stage: Vec<u32>,
    /// The first mesh driven by the input gear: its period sets the step and the windows.
    pub reference_mesh: usize,
    /// Output torque that balances the input torque along the rigid rotation.
    pub balanced_output_torque_nm: f64,
}

struct UnionFind(Vec<usize>);

impl UnionFind {
    fn find(&mut self, i: usize) -> usize {
        let p = self.0[i];
        if p == i {
            return i;
        }
        let r = self.find(p);
        self.0[i] = r;
        r
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        self.0[ra] = rb;
    }
}

pub fn analyze(sc: &Scenario) -> Result<Topology, TopologyError> {
    let ids: Vec<&str> = sc.gears.keys().map(String::as_str).collect();
    let index = |id: &str, path: String| {
        ids.iter().position(|g| *g == id).ok_or_else(|| {
            err(
                path,
                format!("unknown gear `{id}` (known: {})", ids.join(", ")),
            )
        })
    };
    let n = ids.len();
    if n == 0 {
        return Err(err("gears", "the scenario has no gears"));
    }
    if sc.meshes.is_empty() {
        return Err(err("meshes", "the scenario has no meshes"));
    }
    let input = index(&sc.operating.input_gear, "operating.input_gear".into())?;
    let output = index(&sc.operating.output_gear, "operating.output_gear".into())?;
    if input == output {
        return Err(err(
            "operating.output_gear",
            "output gear equals the input gear",
        ));
    }

    // Shafts glue gears into rigid-speed groups.
    let mut shafts = Vec::new();
    for (sid, s) in &sc.shafts {
        let a = index(&s.gears[0], format!("shafts.{sid}.gears"))?;
        let b = index(&s.gears[1], format!("shafts.{sid}.gears"))?;
        if a == b {
            return Err(err(
                format!("shafts.{sid}.gears"),
                "a shaft needs two different gears",
            ));
        }
        shafts.push((sid.as_str(), a, b));
    }
    let mut mesh_gears = Vec::new();
    for (mid, m) in &sc.meshes {
        let i = index(&m.driver, format!("meshes.{mid}.driver"))?;
        let j = index(&m.driven, format!("meshes.{mid}.driven"))?;
        if i == j {
            return Err(err(
                format!("meshes.{mid}.driven"),
                "a gear cannot mesh with itself",
            ));
        }
        mesh_gears.push((i, j));
    }

    // Connectivity over shafts and meshes.
    let mut uf = UnionFind((0..n).collect());
    for &(_, a, b) in &shafts {
        uf.union(a, b);
    }
    for &(i, j) in &mesh_gears {
        uf.union(i, j);
    }
    let root = uf.find(input);
    let loose: Vec<&str> = (0..n)
        .filter(|&g| uf.find(g) != root)
        .map(|g| ids[g])
        .collect();
    if !loose.is_empty() {
        return Err(err(
            format!("gears.{}", loose[0]),
            format!(
                "disconnected train: gear(s) {} are not connected to the input gear `{}` by any shaft or mesh",
                loose.join(", "),
                ids[input]
            ),
        ));
    }

    // Rotation senses: gears on one shaft turn together, external spur gears turn oppositely.
    let sense = |g: usize| sc.gears[g].rotation;
    for &(sid, a, b) in &shafts {
        if sense(a) != sense(b) {
            return Err(err(
                format!("gears.{}.rotation", ids[b]),
                format!(
                    "gears {} and {} share shaft {sid} but turn in different senses",
                    ids[a], ids[b]
                ),
            ));
        }
    }
    for (s, (mid, _)) in sc.meshes.iter().enumerate() {
        let (i, j) = mesh_gears[s];
        if sense(i) == sense(j) {
            return Err(err(
                format!("gears.{}.rotation", ids[j]),
                format!(
                    "external mesh {mid} needs opposite senses, but {} and {} are both {}",
                    ids[i],
                    ids[j],
                    if sense(i) == RotationSense::Cw {
                        "cw"
                    } else {
                        "ccw"
                    }
                ),
            ));
        }
        let (gi, gj) = (&sc.gears[i], &sc.gears[j]);
        let radius_ratio = gi.base_radius_m / gj.base_radius_m;
        let teeth_ratio = gi.teeth as f64 / gj.teeth as f64;
        if (radius_ratio / teeth_ratio - 1.0).abs() > 1e-6 {
            return Err(err(
                format!("gears.{}.base_radius_m", ids[j]),
                format!(
                    "mesh {mid}: base radius ratio {radius_ratio:.9} differs from the teeth ratio {teeth_ratio:.9}"
                ),
            ));
        }
    }

    // Speeds and rigid rotation by breadth-first search from the input gear.
    let omega_in = sc.operating.input_speed_rpm * std::f64::consts::TAU / 60.0;
    let mut speed = vec![f64::NAN; n];
    let mut rigid = vec![f64::NAN; n];
    speed[input] = omega_in;
    rigid[input] = 1.0;
    let mut queue = VecDeque::from([input]);
    while let Some(g) = queue.pop_front() {
        let mut neighbours = Vec::new();
        for &(sid, a, b) in &shafts {
            if a == g || b == g {
                let h = if a == g { b } else { a };
                neighbours.push((h, speed[g], rigid[g], format!("shafts.{sid}")));
            }
        }
        for (s, mid) in sc.meshes.keys().enumerate() {
            let (i, j) = mesh_gears[s];
            if i == g || j == g {
                let h = if i == g { j } else { i };
                let z = sc.gears[g].teeth as f64 / sc.gears[h].teeth as f64;
                let rb = sc.gears[g].base_radius_m / sc.gears[h].base_radius_m;
                neighbours.push((h, speed[g] * z, rigid[g] * rb, format!("meshes.{mid}")));
            }
        }
        for (h, w, r, path) in neighbours {
            if speed[h].is_nan() {
                speed[h] = w;
                rigid[h] = r;
                queue.push_back(h);
            } else if (speed[h] / w - 1.0).abs() > 1e-9 {
                return Err(err(
                    path,
                    format!(
                        "kinematically inconsistent train: gear {} would turn at two speeds",
                        ids[h]
                    ),
                ));
            }
        }
    }

    // Shaft groups and the power flow between them, in topological order.
    let group = uf_groups(&shafts, n);
    let n_groups = group.iter().max().map_or(0, |m| m + 1);
    let mut indegree = vec![0usize; n_groups];
    for &(_, j) in &mesh_gears {
        indegree[group[j]] += 1;
    }
    if indegree[group[input]] != 0 {
        return Err(err(
            "operating.input_gear",
            format!(
                "the input gear {} (or a gear on its shaft) is driven by a mesh",
                ids[input]
            ),
        ));
    }
    let mut group_torque = vec![0.0; n_groups];
    let mut group_stage = vec![0u32; n_groups];
    group_torque[group[input]] = sc.operating.input_torque_Nm;
    let mut static_force = vec![f64::NAN; mesh_gears.len()];
    let mut stage = vec![0u32; mesh_gears.len()];
    let mut ready: VecDeque<usize> = (0..n_groups).filter(|&g| indegree[g] == 0).collect();
    let mut done = 0;
    while let Some(gr) = ready.pop_front() {
        done += 1;
        let out: Vec<usize> = (0..mesh_gears.len())
            .filter(|&s| group[mesh_gears[s].0] == gr)
            .collect();
        for &s in &out {
            let (i, j) = mesh_gears[s];
            let f = group_torque[gr] / out.len() as f64 / sc.gears[i].base_radius_m;
            static_force[s] = f;
            stage[s] = group_stage[gr] + 1;
            let gj = group[j];
            group_torque[gj] += f * sc.gears[j].base_radius_m;
            group_stage[gj] = group_stage[gj].max(stage[s]);
            indegree[gj] -= 1;
            if indegree[gj] == 0 {
                ready.push_back(gj);
            }
        }
    }
    if done != n_groups {
        return Err(err(
            "meshes",
            "power flow has a cycle: some gear drives itself through the meshes",
        ));
    }
    if mesh_gears.iter().any(|&(i, _)| group[i] == group[output]) {
        return Err(err(
            "operating.output_gear",
            format!(
                "the output gear {} (or a gear on its shaft) drives a mesh",
                ids[output]
            ),
        ));
    }

    let reference_mesh = mesh_gears
        .iter()
        .position(|&(i, _)| i == input)
        .ok_or_else(|| {
            err(
                "operating.input_gear",
                format!("the input gear {} drives no mesh", ids[input]),
            )
        })?;
    let mesh_period_s = mesh_gears
        .iter()
        .map(|&(i, _)| std::f64::consts::TAU / (sc.gears[i].teeth as f64 * speed[i]))
        .collect();
    // Virtual work along the rigid rotation: T_in * 1 - T_out * r_out = 0.
    let balanced = sc.operating.input_torque_Nm / rigid[output];
    if let Some(given) = sc.operating.output_torque_Nm
        && (given - balanced).abs() > 1e-6 * balanced.abs().max(1e-9)
    {
        return Err(err(
            "operating.output_torque_Nm",
            format!(
                "unbalanced output torque: {given} N m given, but {balanced:.9} N m (input torque x overall ratio {:.9}) balances the input; \
                     an unbalanced train accelerates along its free rotation. Omit the field to use the balanced value",
                1.0 / rigid[output]
            ),
        ));
    }
    Ok(Topology {
        input,
        output,
        speed_rad_s: speed,
        rigid_rotation: rigid,
        mesh_gears,
        mesh_period_s,
        static_force_n: static_force,
        stage,
        reference_mesh,
        balanced_output_torque_nm: balanced,
    })
}

/// Group index of every gear, gears joined by shafts sharing one, numbered in first-seen order.
fn uf_groups(shafts: &[(&str, usize, usize)], n: usize) -> Vec<usize> {
    let mut uf = UnionFind((0..n).collect());
    for &(_, a, b) in shafts {
        uf.union(a, b);
    }
    let mut label = vec![usize::MAX; n];
    let mut next = 0;
    (0..n)
        .map(|g| {
            let r = uf.find(g);
            if label[r] == usize::MAX {
                label[r] = next;
                next += 1;
            }
            label[r]
        })
        .collect()
}
