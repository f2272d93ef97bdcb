//! What follows from how a train is connected, and from nothing else: gear indices, shaft
//! groups, speed ratios, the direction of power flow, stages, the reference mesh and the free
//! rigid rotation. A layer below both `scenario` (which validates with it) and `model` (which
//! compiles with its result): it sees a graph of ids, teeth, base radii and rotation senses.
//!
//! The analysis is independent of the operating point: speeds and static forces are ratios
//! here, scaled by the input speed and torque with [`Topology::speeds_rad_s`] and
//! [`Topology::static_forces_n`], so a campaign over speed or torque analyses its train once.
//!
//! Passes, in order (each a function below): resolve ids, bound sizes, connectivity, rotation
//! senses and radii, the speed tree, and the power flow between shaft groups.

use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Largest train geardyn assembles: the model is dense in places (static solve, modes), and
/// 256 gears are 1024 DOF, far beyond any gearbox but still solved in well under a second.
pub const MAX_GEARS: usize = 256;
/// Largest number of shafts or of meshes.
pub const MAX_EDGES: usize = 1024;
/// Base radii must follow the teeth ratio of a mesh to this relative tolerance (the reference
/// files give radii to 16 digits; 1e-6 admits radii rounded to 7 significant digits).
pub const RADIUS_RATIO_TOLERANCE: f64 = 1e-6;
/// Two paths to one gear must give it the same speed to this relative tolerance (round-off of
/// a few products of teeth ratios).
pub const SPEED_CONSISTENCY_TOLERANCE: f64 = 1e-9;
/// The common excitation period is not reported beyond this many reference-mesh cycles (a
/// train whose excitations never line up within it has no useful common period).
pub const MAX_COMMON_PERIOD_CYCLES: u64 = 1_000_000;

/// Running sense of a gear about its axis, seen in the global frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    Cw,
    Ccw,
}

impl Sense {
    /// +1 counter-clockwise, -1 clockwise.
    pub fn sign(self) -> f64 {
        match self {
            Sense::Ccw => 1.0,
            Sense::Cw => -1.0,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Sense::Ccw => "ccw",
            Sense::Cw => "cw",
        }
    }
}

/// A gear as the topology sees it.
#[derive(Debug, Clone, Copy)]
pub struct GearNode<'a> {
    pub id: &'a str,
    pub teeth: u32,
    pub base_radius_m: f64,
    pub sense: Sense,
}

/// A shaft (two gears turning together) or a mesh (`gears[0]` drives `gears[1]`).
#[derive(Debug, Clone, Copy)]
pub struct Edge<'a> {
    pub id: &'a str,
    pub gears: [&'a str; 2],
}

/// The train as a graph.
#[derive(Debug, Clone)]
pub struct Graph<'a> {
    pub gears: Vec<GearNode<'a>>,
    pub shafts: Vec<Edge<'a>>,
    pub meshes: Vec<Edge<'a>>,
    pub input_gear: &'a str,
    pub output_gear: &'a str,
}

/// A topology problem, at the dotted path of the field to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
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

/// An exact positive rational, for periods in reference-mesh cycles (teeth ratios multiply
/// exactly; floating point would never find their common multiple).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ratio {
    pub num: u64,
    pub den: u64,
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

impl Ratio {
    pub fn new(num: u64, den: u64) -> Option<Self> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        Some(Self {
            num: num / g,
            den: den / g,
        })
    }

    fn mul(self, num: u64, den: u64) -> Option<Self> {
        Self::new(self.num.checked_mul(num)?, self.den.checked_mul(den)?)
    }

    pub fn as_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// Least common multiple of two rationals: lcm(a/b, c/d) = lcm(a, c) / gcd(b, d).
    fn lcm(self, other: Self) -> Option<Self> {
        let l = (self.num / gcd(self.num, other.num).max(1)).checked_mul(other.num)?;
        Self::new(l, gcd(self.den, other.den))
    }
}

/// Derived facts of a connected, consistent train.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    pub input: usize,
    pub output: usize,
    /// Mesh s: driver and driven gear indices.
    pub mesh_gears: Vec<(usize, usize)>,
    /// Shaft group of every gear (gears joined by shafts turn together).
    pub group: Vec<usize>,
    /// Speed of every gear per unit speed of the input gear, each in its own sense.
    pub speed_ratio: Vec<f64>,
    /// The same ratios exactly, from the teeth.
    pub speed_ratio_exact: Vec<Ratio>,
    /// Rigid rotation of each gear per radian of the input gear (base-radius ratios).
    pub rigid_rotation: Vec<f64>,
    /// Stage number of every mesh, 1 for meshes driven by the input group.
    pub stage: Vec<u32>,
    /// The first mesh driven by the input gear: its period sets the step and the windows.
    pub reference_mesh: usize,
    /// Output torque per unit input torque that balances the train along its rigid rotation.
    pub overall_ratio: f64,
    /// Breadth-first order of the speed tree: (gear, parent, teeth factor).
    speed_tree: Vec<(usize, usize, f64)>,
    /// Shaft groups in power-flow order, with their outgoing meshes.
    power_order: Vec<(usize, Vec<usize>)>,
    base_radius_m: Vec<f64>,
    teeth: Vec<u32>,
}

/// Analyse a train: every pass below, in order.
pub fn analyze(g: &Graph) -> Result<Topology, TopologyError> {
    check_sizes(g)?;
    let ids = Ids::new(g);
    let (input, output) = ends(g, &ids)?;
    let shafts = resolve_edges(
        &g.shafts,
        &ids,
        "shafts",
        "a shaft needs two different gears",
    )?;
    let mesh_gears = resolve_edges(&g.meshes, &ids, "meshes", "a gear cannot mesh with itself")?;
    check_connected(g, input, &shafts, &mesh_gears)?;
    check_senses_and_radii(g, &shafts, &mesh_gears)?;
    let tree = speed_tree(g, input, &shafts, &mesh_gears)?;
    let group = shaft_groups(&shafts, g.gears.len());
    let flow = power_flow(g, input, output, &group, &mesh_gears)?;
    let reference_mesh = mesh_gears
        .iter()
        .position(|&(i, _)| i == input)
        .ok_or_else(|| {
            err(
                "operating.input_gear",
                format!("the input gear {} drives no mesh", g.input_gear),
            )
        })?;
    Ok(Topology {
        input,
        output,
        overall_ratio: 1.0 / tree.rigid[output],
        mesh_gears,
        group,
        speed_ratio: tree.ratio,
        speed_ratio_exact: tree.exact,
        rigid_rotation: tree.rigid,
        stage: flow.stage,
        reference_mesh,
        speed_tree: tree.order,
        power_order: flow.order,
        base_radius_m: g.gears.iter().map(|n| n.base_radius_m).collect(),
        teeth: g.gears.iter().map(|n| n.teeth).collect(),
    })
}

fn check_sizes(g: &Graph) -> Result<(), TopologyError> {
    if g.gears.is_empty() {
        return Err(err("gears", "the scenario has no gears"));
    }
    if g.meshes.is_empty() {
        return Err(err("meshes", "the scenario has no meshes"));
    }
    if g.gears.len() > MAX_GEARS {
        return Err(err(
            "gears",
            format!(
                "{} gears: geardyn assembles at most {MAX_GEARS}",
                g.gears.len()
            ),
        ));
    }
    for (what, n) in [("shafts", g.shafts.len()), ("meshes", g.meshes.len())] {
        if n > MAX_EDGES {
            return Err(err(
                what,
                format!("{n} {what}: geardyn assembles at most {MAX_EDGES}"),
            ));
        }
    }
    Ok(())
}

/// Gear id -> index.
struct Ids<'a> {
    ids: Vec<&'a str>,
}

impl<'a> Ids<'a> {
    fn new(g: &Graph<'a>) -> Self {
        Self {
            ids: g.gears.iter().map(|n| n.id).collect(),
        }
    }

    fn index(&self, id: &str, path: impl Into<String>) -> Result<usize, TopologyError> {
        self.ids.iter().position(|g| *g == id).ok_or_else(|| {
            let mut known = self
                .ids
                .iter()
                .take(20)
                .copied()
                .collect::<Vec<_>>()
                .join(", ");
            if self.ids.len() > 20 {
                known.push_str(", ...");
            }
            err(path, format!("unknown gear `{id}` (known: {known})"))
        })
    }
}

fn ends(g: &Graph, ids: &Ids) -> Result<(usize, usize), TopologyError> {
    let input = ids.index(g.input_gear, "operating.input_gear")?;
    let output = ids.index(g.output_gear, "operating.output_gear")?;
    if input == output {
        return Err(err(
            "operating.output_gear",
            "output gear equals the input gear",
        ));
    }
    Ok((input, output))
}

fn resolve_edges(
    edges: &[Edge],
    ids: &Ids,
    table: &str,
    self_loop: &str,
) -> Result<Vec<(usize, usize)>, TopologyError> {
    edges
        .iter()
        .map(|e| {
            let (a_path, b_path) = if table == "shafts" {
                let p = format!("shafts.{}.gears", e.id);
                (p.clone(), p)
            } else {
                (
                    format!("meshes.{}.driver", e.id),
                    format!("meshes.{}.driven", e.id),
                )
            };
            let a = ids.index(e.gears[0], a_path)?;
            let b = ids.index(e.gears[1], b_path.clone())?;
            if a == b {
                return Err(err(b_path, self_loop));
            }
            Ok((a, b))
        })
        .collect()
}

struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        Self((0..n).collect())
    }

    fn find(&mut self, mut i: usize) -> usize {
        // Iterative with path halving: no recursion depth that grows with the data.
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        self.0[ra] = rb;
    }
}

fn check_connected(
    g: &Graph,
    input: usize,
    shafts: &[(usize, usize)],
    meshes: &[(usize, usize)],
) -> Result<(), TopologyError> {
    let n = g.gears.len();
    let mut uf = UnionFind::new(n);
    for &(a, b) in shafts.iter().chain(meshes) {
        uf.union(a, b);
    }
    let root = uf.find(input);
    let loose: Vec<&str> = (0..n)
        .filter(|&k| uf.find(k) != root)
        .map(|k| g.gears[k].id)
        .collect();
    if let Some(first) = loose.first() {
        return Err(err(
            format!("gears.{first}"),
            format!(
                "disconnected train: gear(s) {} are not connected to the input gear `{}` by any shaft or mesh",
                loose.join(", "),
                g.gears[input].id
            ),
        ));
    }
    Ok(())
}

/// Gears on one shaft turn together; external spur gears turn oppositely, with base radii in
/// the ratio of their teeth.
fn check_senses_and_radii(
    g: &Graph,
    shafts: &[(usize, usize)],
    meshes: &[(usize, usize)],
) -> Result<(), TopologyError> {
    let node = |k: usize| &g.gears[k];
    for (e, &(a, b)) in g.shafts.iter().zip(shafts) {
        if node(a).sense != node(b).sense {
            return Err(err(
                format!("gears.{}.rotation", node(b).id),
                format!(
                    "gears {} and {} share shaft {} but turn in different senses",
                    node(a).id,
                    node(b).id,
                    e.id
                ),
            ));
        }
    }
    for (e, &(i, j)) in g.meshes.iter().zip(meshes) {
        let (gi, gj) = (node(i), node(j));
        if gi.sense == gj.sense {
            return Err(err(
                format!("gears.{}.rotation", gj.id),
                format!(
                    "external mesh {} needs opposite senses, but {} and {} are both {}",
                    e.id,
                    gi.id,
                    gj.id,
                    gi.sense.name()
                ),
            ));
        }
        let radius_ratio = gi.base_radius_m / gj.base_radius_m;
        let teeth_ratio = gi.teeth as f64 / gj.teeth as f64;
        if (radius_ratio / teeth_ratio - 1.0).abs() > RADIUS_RATIO_TOLERANCE {
            return Err(err(
                format!("gears.{}.base_radius_m", gj.id),
                format!(
                    "mesh {}: base radius ratio {radius_ratio:.9} differs from the teeth ratio {teeth_ratio:.9}",
                    e.id
                ),
            ));
        }
    }
    Ok(())
}

/// An edge seen from one end: (neighbour, teeth factor, radius factor, exact teeth factor,
/// path of the edge).
type Neighbour = (usize, f64, f64, (u64, u64), String);

struct SpeedTree {
    ratio: Vec<f64>,
    exact: Vec<Ratio>,
    rigid: Vec<f64>,
    order: Vec<(usize, usize, f64)>,
}

/// Speeds and rigid rotation by breadth-first search from the input gear, with every second
/// path to a gear checked for the same speed.
fn speed_tree(
    g: &Graph,
    input: usize,
    shafts: &[(usize, usize)],
    meshes: &[(usize, usize)],
) -> Result<SpeedTree, TopologyError> {
    let n = g.gears.len();
    let mut adj: Vec<Vec<Neighbour>> = vec![Vec::new(); n];
    for (e, &(a, b)) in g.shafts.iter().zip(shafts) {
        let path = format!("shafts.{}", e.id);
        adj[a].push((b, 1.0, 1.0, (1, 1), path.clone()));
        adj[b].push((a, 1.0, 1.0, (1, 1), path));
    }
    for (e, &(i, j)) in g.meshes.iter().zip(meshes) {
        let path = format!("meshes.{}", e.id);
        for (from, to) in [(i, j), (j, i)] {
            let (zf, zt) = (g.gears[from].teeth, g.gears[to].teeth);
            adj[from].push((
                to,
                zf as f64 / zt as f64,
                g.gears[from].base_radius_m / g.gears[to].base_radius_m,
                (zf as u64, zt as u64),
                path.clone(),
            ));
        }
    }
    let mut ratio = vec![f64::NAN; n];
    let mut exact = vec![Ratio { num: 1, den: 1 }; n];
    let mut rigid = vec![f64::NAN; n];
    let mut order = Vec::with_capacity(n);
    ratio[input] = 1.0;
    rigid[input] = 1.0;
    let mut queue = VecDeque::from([input]);
    while let Some(k) = queue.pop_front() {
        for (h, z, rb, (zn, zd), path) in &adj[k] {
            let w = ratio[k] * z;
            if ratio[*h].is_nan() {
                ratio[*h] = w;
                rigid[*h] = rigid[k] * rb;
                exact[*h] = exact[k].mul(*zn, *zd).unwrap_or(Ratio { num: 0, den: 1 });
                order.push((*h, k, *z));
                queue.push_back(*h);
            } else if (ratio[*h] / w - 1.0).abs() > SPEED_CONSISTENCY_TOLERANCE {
                return Err(err(
                    path.clone(),
                    format!(
                        "kinematically inconsistent train: gear {} would turn at two speeds",
                        g.gears[*h].id
                    ),
                ));
            }
        }
    }
    Ok(SpeedTree {
        ratio,
        exact,
        rigid,
        order,
    })
}

/// Group index of every gear, gears joined by shafts sharing one, numbered in first-seen order.
fn shaft_groups(shafts: &[(usize, usize)], n: usize) -> Vec<usize> {
    let mut uf = UnionFind::new(n);
    for &(a, b) in shafts {
        uf.union(a, b);
    }
    let mut label = vec![usize::MAX; n];
    let mut next = 0;
    (0..n)
        .map(|k| {
            let r = uf.find(k);
            if label[r] == usize::MAX {
                label[r] = next;
                next += 1;
            }
            label[r]
        })
        .collect()
}

struct PowerFlow {
    stage: Vec<u32>,
    order: Vec<(usize, Vec<usize>)>,
}

/// Power flows from the input group through the meshes (driver -> driven) in topological order.
/// Kv needs a nominal force on every mesh: so every group that drives a mesh must receive power
/// (or be the input), and every group that receives power must pass it on (or be the output).
fn power_flow(
    g: &Graph,
    input: usize,
    output: usize,
    group: &[usize],
    meshes: &[(usize, usize)],
) -> Result<PowerFlow, TopologyError> {
    let n_groups = group.iter().max().map_or(0, |m| m + 1);
    let mut outgoing: Vec<Vec<usize>> = vec![Vec::new(); n_groups];
    let mut indegree = vec![0usize; n_groups];
    for (s, &(i, j)) in meshes.iter().enumerate() {
        outgoing[group[i]].push(s);
        indegree[group[j]] += 1;
    }
    let id = |k: usize| g.gears[k].id;
    let (gin, gout) = (group[input], group[output]);
    if indegree[gin] != 0 {
        return Err(err(
            "operating.input_gear",
            format!(
                "the input gear {} (or a gear on its shaft) is driven by a mesh",
                id(input)
            ),
        ));
    }
    if !outgoing[gout].is_empty() {
        return Err(err(
            "operating.output_gear",
            format!(
                "the output gear {} (or a gear on its shaft) drives a mesh",
                id(output)
            ),
        ));
    }
    check_power_reaches_every_mesh(g, group, meshes, &outgoing, &indegree, gin, gout)?;
    let mut stage = vec![0u32; meshes.len()];
    let mut group_stage = vec![0u32; n_groups];
    let mut remaining = indegree.clone();
    let mut ready: VecDeque<usize> = (0..n_groups).filter(|&k| indegree[k] == 0).collect();
    let mut order = Vec::with_capacity(n_groups);
    while let Some(gr) = ready.pop_front() {
        for &s in &outgoing[gr] {
            stage[s] = group_stage[gr] + 1;
            let gj = group[meshes[s].1];
            group_stage[gj] = group_stage[gj].max(stage[s]);
            remaining[gj] -= 1;
            if remaining[gj] == 0 {
                ready.push_back(gj);
            }
        }
        order.push((gr, outgoing[gr].clone()));
    }
    if order.len() != n_groups {
        return Err(err(
            "meshes",
            "power flow has a cycle: some gear drives itself through the meshes",
        ));
    }
    Ok(PowerFlow { stage, order })
}

fn check_power_reaches_every_mesh(
    g: &Graph,
    group: &[usize],
    meshes: &[(usize, usize)],
    outgoing: &[Vec<usize>],
    indegree: &[usize],
    gin: usize,
    gout: usize,
) -> Result<(), TopologyError> {
    let gears_of = |gr: usize| -> String {
        (0..group.len())
            .filter(|&k| group[k] == gr)
            .map(|k| g.gears[k].id)
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (gr, out) in outgoing.iter().enumerate() {
        if gr != gin && indegree[gr] == 0 && !out.is_empty() {
            let s = out[0];
            return Err(err(
                format!("meshes.{}.driver", g.meshes[s].id),
                format!(
                    "gear(s) {} drive mesh {} but receive no power: no mesh drives them and they are not on the input shaft, so its load (the Kv denominator) is undefined",
                    gears_of(gr),
                    g.meshes[s].id
                ),
            ));
        }
        if gr != gout && indegree[gr] > 0 && out.is_empty() {
            let s = (0..meshes.len())
                .find(|&s| group[meshes[s].1] == gr)
                .expect("indegree counts a mesh");
            return Err(err(
                format!("meshes.{}.driven", g.meshes[s].id),
                format!(
                    "gear(s) {} receive power through mesh {} but pass it to no mesh and are not the output: that branch carries no load",
                    gears_of(gr),
                    g.meshes[s].id
                ),
            ));
        }
    }
    if indegree[gout] == 0 {
        return Err(err(
            "operating.output_gear",
            format!("the output gear {} receives no power", g.output_gear),
        ));
    }
    Ok(())
}

impl Topology {
    pub fn n_gears(&self) -> usize {
        self.speed_ratio.len()
    }

    /// Nominal speed of every gear [rad/s] for input speed `omega_in`, each in its own sense.
    pub fn speeds_rad_s(&self, omega_in: f64) -> Vec<f64> {
        let mut speed = vec![f64::NAN; self.n_gears()];
        speed[self.input] = omega_in;
        for &(h, parent, factor) in &self.speed_tree {
            speed[h] = speed[parent] * factor;
        }
        speed
    }

    /// Nominal static force of every mesh [N] (the Kv denominator, MODEL.md section 5): the
    /// driver group's torque shared equally by its meshes, over the driver's base radius.
    pub fn static_forces_n(&self, input_torque_nm: f64) -> Vec<f64> {
        let mut group_torque = vec![0.0; self.power_order.len()];
        group_torque[self.group[self.input]] = input_torque_nm;
        let mut force = vec![f64::NAN; self.mesh_gears.len()];
        for (gr, out) in &self.power_order {
            for &s in out {
                let (i, j) = self.mesh_gears[s];
                let f = group_torque[*gr] / out.len() as f64 / self.base_radius_m[i];
                force[s] = f;
                group_torque[self.group[j]] += f * self.base_radius_m[j];
            }
        }
        force
    }

    /// Output torque [N m] that balances `input_torque_nm` along the free rigid rotation
    /// (virtual work: T_in * 1 - T_out * r_out = 0).
    pub fn balanced_output_torque_nm(&self, input_torque_nm: f64) -> f64 {
        input_torque_nm / self.rigid_rotation[self.output]
    }

    /// Period of mesh `s` in cycles of the reference mesh, exactly.
    pub fn mesh_period_cycles(&self, s: usize) -> Option<Ratio> {
        let (i, _) = self.mesh_gears[s];
        let (ri, zi) = (self.speed_ratio_exact[i], self.teeth[i] as u64);
        let z_in = self.teeth[self.input] as u64;
        // T_s / T_ref = (z_in w_in) / (z_i w_i) = z_in / (z_i ratio_i).
        Ratio::new(z_in.checked_mul(ri.den)?, zi.checked_mul(ri.num)?)
    }

    /// One revolution of gear `g` in cycles of the reference mesh, exactly: z_in / ratio_g.
    pub fn revolution_cycles(&self, g: usize) -> Option<Ratio> {
        let r = self.speed_ratio_exact[g];
        Ratio::new((self.teeth[self.input] as u64).checked_mul(r.den)?, r.num)
    }

    /// The common period of all excitations in whole reference-mesh cycles: the least common
    /// multiple of every mesh period and of the revolution of every gear in `rotating`
    /// (the gears whose rotation excites, such as those with run-out). A gear without run-out
    /// excites only through its meshes' tooth passing, whose period divides its revolution.
    /// None if there is none within [`MAX_COMMON_PERIOD_CYCLES`].
    pub fn common_period_cycles(&self, rotating: impl IntoIterator<Item = usize>) -> Option<u64> {
        let mut acc = Ratio::new(1, 1)?;
        let periods = (0..self.mesh_gears.len())
            .map(|s| self.mesh_period_cycles(s))
            .chain(rotating.into_iter().map(|g| self.revolution_cycles(g)));
        for p in periods {
            acc = acc.lcm(p?)?;
            if acc.num / acc.den.max(1) > MAX_COMMON_PERIOD_CYCLES {
                return None;
            }
        }
        // A multiple of the reference cycle (1/1) has denominator 1.
        (acc.den == 1 && acc.num <= MAX_COMMON_PERIOD_CYCLES).then_some(acc.num)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// g1 (20 teeth, cw) drives the idler g2 (30, ccw), which drives g3 (40, cw).
    fn idler() -> Graph<'static> {
        let gear = |id, teeth: u32, sense| GearNode {
            id,
            teeth,
            base_radius_m: 0.001 * teeth as f64,
            sense,
        };
        Graph {
            gears: vec![
                gear("g1", 20, Sense::Cw),
                gear("g2", 30, Sense::Ccw),
                gear("g3", 40, Sense::Cw),
            ],
            shafts: vec![],
            meshes: vec![
                Edge {
                    id: "m1",
                    gears: ["g1", "g2"],
                },
                Edge {
                    id: "m2",
                    gears: ["g2", "g3"],
                },
            ],
            input_gear: "g1",
            output_gear: "g3",
        }
    }

    #[test]
    fn idler_speeds_stages_and_forces() {
        let t = analyze(&idler()).unwrap();
        let w = t.speeds_rad_s(100.0);
        assert_eq!(
            w,
            vec![
                100.0,
                100.0 * (20.0 / 30.0),
                100.0 * (20.0 / 30.0) * (30.0 / 40.0)
            ]
        );
        assert_eq!(t.stage, vec![1, 2]);
        assert_eq!(t.reference_mesh, 0);
        // The idler passes the force through: F2 = F1 = T / rb1.
        let f = t.static_forces_n(10.0);
        assert!(
            (f[0] - 10.0 / 0.02).abs() < 1e-9 && (f[1] - f[0]).abs() < 1e-9,
            "{f:?}"
        );
        // The output turns at rb1/rb3 of the input and carries T rb3/rb1.
        assert!((t.overall_ratio - 2.0).abs() < 1e-12);
        assert!((t.rigid_rotation[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn idler_periods_are_exact() {
        let t = analyze(&idler()).unwrap();
        // Every mesh of a simple train passes teeth at the same rate.
        assert_eq!(t.mesh_period_cycles(1), Ratio::new(1, 1));
        // g3 turns once in 40 mesh cycles; g2 in 30; their common multiple is 120.
        assert_eq!(t.revolution_cycles(2), Ratio::new(40, 1));
        assert_eq!(t.common_period_cycles([]), Some(1));
        assert_eq!(t.common_period_cycles([1, 2]), Some(120));
    }

    #[test]
    fn each_pass_names_the_field_to_fix() {
        type Mutation = Box<dyn Fn(&mut Graph)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|g| g.gears.clear()), "gears"),
            (
                Box::new(|g| g.meshes[1].gears[1] = "g9"),
                "meshes.m2.driven",
            ),
            (Box::new(|g| g.output_gear = "g1"), "operating.output_gear"),
            (Box::new(|g| g.meshes.truncate(1)), "gears.g3"),
            (
                Box::new(|g| g.gears[1].sense = Sense::Cw),
                "gears.g2.rotation",
            ),
            (
                Box::new(|g| g.gears[2].base_radius_m = 0.05),
                "gears.g3.base_radius_m",
            ),
            (
                Box::new(|g| g.meshes[0].gears = ["g2", "g1"]),
                "operating.input_gear",
            ),
        ];
        for (mutate, path) in cases {
            let mut g = idler();
            mutate(&mut g);
            let e = analyze(&g).unwrap_err();
            assert_eq!(e.path, path, "{e}");
        }
    }

    #[test]
    fn a_driver_without_power_and_a_branch_without_load_are_refused() {
        // g4 sits on a shaft of its own and drives g3: nothing drives g4.
        let mut g = idler();
        g.gears.push(GearNode {
            id: "g4",
            teeth: 20,
            base_radius_m: 0.02,
            sense: Sense::Ccw,
        });
        g.meshes.push(Edge {
            id: "m3",
            gears: ["g4", "g3"],
        });
        let e = analyze(&g).unwrap_err();
        assert_eq!(e.path, "meshes.m3.driver", "{e}");
        // g2 driven by g1 but passing power nowhere, and the output driven directly.
        let mut g = idler();
        g.meshes[1].gears = ["g1", "g3"];
        g.gears[2].sense = Sense::Ccw;
        let e = analyze(&g).unwrap_err();
        assert_eq!(e.path, "meshes.m1.driven", "{e}");
    }

    #[test]
    fn rational_lcm() {
        let a = Ratio::new(54, 25).unwrap();
        assert_eq!(a.lcm(Ratio::new(1, 1).unwrap()), Ratio::new(54, 1));
        assert_eq!(
            Ratio::new(3, 2).unwrap().lcm(Ratio::new(5, 4).unwrap()),
            Ratio::new(15, 2)
        );
        assert_eq!(Ratio::new(1, 0), None);
    }
}
