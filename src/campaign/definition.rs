//! Campaign files: a base scenario, constant overrides and axes, expanded into runs with stable
//! ids. Checked as strictly as scenarios, before anything runs: keys against the base, names
//! against the name rules and the summary's own columns, sizes against bounds.

use crate::archive::format::{Format, Precision};
pub use crate::archive::manifest::{Combine, Continuation, Direction};
use crate::archive::manifest::{MeshInfo, OutputSettings};
use crate::archive::names::{BASE_FILE, CAMPAIGN_FILE, RUNS_DIR, run_dir_name};
use crate::archive::{AxisValue, Distribution, RandomAxis};
use crate::scenario::{self, Base, InputError, InputErrors, Override, SourceMap, ValidScenario};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Most runs one campaign may expand to (a grid beyond this is a typo, not a study).
pub const MAX_RUNS: u64 = 1_000_000;
/// Most values of one axis.
pub const MAX_AXIS_VALUES: u32 = 100_000;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    campaign: Header,
    /// The base scenario inline, instead of `campaign.base`.
    base: Option<toml::Table>,
    /// Constant overrides for every run: dotted keys, as `--set`.
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    axis: Vec<AxisFile>,
    #[serde(default)]
    output: Output,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    combine: Combine,
    /// Path of the base scenario, relative to the campaign file.
    base: Option<String>,
    /// Reference-mesh cycles discarded by a continued point of a sweep chain (default: the
    /// base's `solver.discard_cycles`).
    continued_discard_cycles: Option<u64>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    #[default]
    Linear,
    Log,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    name: String,
    /// Every key is set to the axis value: tied parameters are one axis.
    keys: Vec<String>,
    values: Option<Vec<toml::Value>>,
    from: Option<f64>,
    to: Option<f64>,
    steps: Option<u32>,
    #[serde(default)]
    spacing: Spacing,
    continuation: Option<Continuation>,
    /// `"random"`: `samples` draws from `distribution`, with `seed`.
    kind: Option<AxisKind>,
    distribution: Option<DistributionName>,
    mean: Option<f64>,
    std: Option<f64>,
    samples: Option<u32>,
    seed: Option<u64>,
}

/// How an axis gets its values: given (`values`, or `from`/`to`/`steps`; the default) or drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum AxisKind {
    Given,
    Random,
}

/// A random axis's distribution by name; its parameters are the axis's other fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum DistributionName {
    /// `mean` and `std`.
    Normal,
    /// `from` and `to`.
    Uniform,
}

/// Output settings of a campaign.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Trajectory formats written per run; `[]` for summaries only.
    #[serde(default = "all_formats")]
    pub formats: Vec<Format>,
    /// Keep every K-th recorded step in the trajectory files.
    #[serde(default = "one")]
    pub every: u32,
    #[serde(default)]
    pub precision: Precision,
}

fn all_formats() -> Vec<Format> {
    Format::ALL.to_vec()
}

fn one() -> u32 {
    1
}

impl Default for Output {
    fn default() -> Self {
        Self {
            formats: all_formats(),
            every: 1,
            precision: Precision::F64,
        }
    }
}

impl Output {
    pub fn settings(&self) -> OutputSettings {
        OutputSettings {
            formats: self.formats.clone(),
            every: self.every,
            precision: self.precision,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Axis {
    pub name: String,
    pub keys: Vec<String>,
    pub values: Vec<AxisValue>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub continuation: Option<Continuation>,
    /// A random axis: how `values` were drawn. Random axes are drawn together: the campaign's
    /// random axes share one sample count and their i-th values make one draw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomAxis>,
}

impl Axis {
    pub fn is_random(&self) -> bool {
        self.random.is_some()
    }
}

/// One run of the campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPoint {
    pub index: usize,
    pub id: String,
    /// The value of every axis at this point, in axis order.
    pub values: Vec<AxisValue>,
    /// Along a continuation axis: the chain's direction.
    pub direction: Option<Direction>,
    /// Along a continuation axis: the chain (index) and the position on it (0 = cold start).
    pub chain: Option<(usize, usize)>,
}

/// Discard counts along a continuation chain, rounded up so that every point runs a whole
/// number of excitation periods: each then ends at the excitation phase it began with, and the
/// next point (at another speed) starts from that state at t = 0 with the same phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainDiscard {
    /// Reference-mesh cycles after which every excitation repeats.
    pub period_cycles: u64,
    pub record_cycles: u64,
    /// The first point of a chain (a cold start).
    pub cold: u64,
    /// Every later point (it starts from its predecessor's final state).
    pub continued: u64,
}

/// A campaign ready to run: the base parsed once, overrides and the expanded points.
#[derive(Debug, Clone)]
pub struct Campaign {
    pub name: String,
    pub description: String,
    pub combine: Combine,
    /// The campaign file as written.
    pub text: String,
    /// The base, parsed once; its resolved text is what base.toml stores
    /// ([`Campaign::base_text`]).
    pub base: Base,
    pub constant: Vec<Override>,
    pub axes: Vec<Axis>,
    pub output: Output,
    pub points: Vec<RunPoint>,
    /// Mesh ids and stages of the base.
    pub meshes: Vec<MeshInfo>,
    /// Along continuation chains: the discard counts every point actually uses.
    pub chain_discard: Option<ChainDiscard>,
    /// SHA-256 over everything that decides the runs' results and ids.
    pub fingerprint: String,
}

impl Campaign {
    /// The base scenario's resolved text (its tables inline): what base.toml stores.
    pub fn base_text(&self) -> &str {
        &self.base.valid().provenance().resolved_toml
    }

    pub fn load(path: &Path) -> Result<Self, InputErrors> {
        let origin = path.display().to_string();
        let text = scenario::read_input(path, "campaign")?;
        Self::from_str(&text, &origin, path.parent().unwrap_or(Path::new(".")))
    }

    /// A campaign as stored in its directory: campaign.toml with the base from base.toml.
    pub fn load_archived(dir: &Path) -> Result<Self, InputErrors> {
        let path = dir.join(CAMPAIGN_FILE);
        let text = scenario::read_input(&path, "campaign")?;
        let base_path = dir.join(BASE_FILE);
        let base = scenario::read_input(&base_path, "base scenario")?;
        Self::parse(
            &text,
            &path.display().to_string(),
            dir,
            Some((base, base_path.display().to_string())),
        )
    }

    /// `dir` resolves a relative base path.
    pub fn from_str(text: &str, origin: &str, dir: &Path) -> Result<Self, InputErrors> {
        Self::parse(text, origin, dir, None)
    }

    fn parse(
        text: &str,
        origin: &str,
        dir: &Path,
        stored_base: Option<(String, String)>,
    ) -> Result<Self, InputErrors> {
        let map = SourceMap::new(text, origin)?;
        let file: CampaignFile = map.parse_as()?;
        let (base_text, base_origin, base_dir) =
            resolve_base(&file, &map, origin, dir, stored_base)?;
        // The base must be a valid scenario on its own; it is parsed here once for all runs.
        // What is stored as base.toml, and fingerprinted, is its resolved text: the tables it
        // names are inline there, so the campaign directory needs nothing beside it.
        let base = Base::parse_in(&base_text, &base_origin, base_dir.as_deref())?;
        let base_text = base.valid().provenance().resolved_toml.clone();
        let meshes = mesh_infos(base.valid());
        let stages: Vec<u32> = (1..=meshes.iter().map(|m| m.stage).max().unwrap_or(1)).collect();

        let mut errors = Vec::new();
        check_header(&file, &map, &mut errors);
        let mut constant = Vec::new();
        flatten(&file.set, &mut Vec::new(), &mut constant);
        let reserved = crate::vocab::reserved_names(
            &meshes.iter().map(|m| m.id.as_str()).collect::<Vec<_>>(),
            &stages,
        );
        let axes = build_axes(&file.axis, &map, &reserved, &mut errors);
        check_run_count(&axes, file.campaign.combine, &map, &mut errors);
        if !errors.is_empty() {
            return Err(InputErrors(errors));
        }
        check_keys(&base, &constant, &axes, &map)?;
        let chain_discard = if axes.iter().any(|a| a.continuation.is_some()) {
            Some(chain_discard(
                &base,
                &constant,
                &axes,
                file.campaign.continued_discard_cycles,
                &map,
            )?)
        } else {
            if file.campaign.continued_discard_cycles.is_some() {
                return Err(InputErrors(vec![map.error_at(
                    "campaign.continued_discard_cycles",
                    "applies to continuation chains only, and no axis has `continuation`",
                )]));
            }
            None
        };
        let points = expand(&axes, file.campaign.combine);
        let fingerprint = fingerprint(
            &base_text,
            &constant,
            &axes,
            file.campaign.combine,
            file.campaign.continued_discard_cycles,
        );
        Ok(Self {
            name: file.campaign.name,
            description: file.campaign.description,
            combine: file.campaign.combine,
            text: text.to_string(),
            base,
            constant,
            axes,
            output: file.output,
            points,
            meshes,
            chain_discard,
            fingerprint,
        })
    }

    /// The overrides of one run: constants first, then the axis values.
    pub fn overrides(&self, point: &RunPoint) -> Vec<Override> {
        let mut o = self.constant.clone();
        for (axis, v) in self.axes.iter().zip(&point.values) {
            o.extend(axis.keys.iter().map(|k| Override::new(k, v.to_toml_edit())));
        }
        if let (Some(d), Some((_, pos))) = (self.chain_discard, point.chain) {
            let cycles = if pos == 0 { d.cold } else { d.continued };
            o.push(Override::new(
                DISCARD_KEY,
                toml_edit::Value::from(i64::try_from(cycles).unwrap_or(i64::MAX)),
            ));
        }
        o
    }

    /// The validated scenario of one run: the base parsed once, with the point's overrides.
    pub fn point_scenario(&self, point: &RunPoint) -> Result<ValidScenario, InputErrors> {
        self.base.with_overrides(&self.overrides(point))
    }

    /// The resolved scenario text of one run (recovery from base.toml and its overrides).
    pub fn point_text(&self, point: &RunPoint) -> Result<String, InputErrors> {
        self.base.resolved_text(&self.overrides(point))
    }

    /// Folder of a run below the campaign directory: `runs/run_id=r00042`.
    pub fn run_dir(&self, dir: &Path, point: &RunPoint) -> PathBuf {
        dir.join(RUNS_DIR).join(run_dir_name(&point.id))
    }

    /// SHA-256 of base.toml.
    pub fn base_fingerprint(&self) -> &str {
        self.base.fingerprint()
    }

    /// Axis values of a point by axis name.
    pub fn params(&self, point: &RunPoint) -> IndexMap<String, AxisValue> {
        self.axes
            .iter()
            .zip(&point.values)
            .map(|(a, v)| (a.name.clone(), v.clone()))
            .collect()
    }

    /// Does any point run along a continuation chain?
    pub fn has_directions(&self) -> bool {
        self.axes.iter().any(|a| a.continuation.is_some())
    }
}

const DISCARD_KEY: &str = "solver.discard_cycles";
const RECORD_KEY: &str = "solver.record_cycles";

/// The chain discard counts, from the base with the constant overrides (an axis may not change
/// the run length or the excitation period, or the chain could not keep its phase).
fn chain_discard(
    base: &Base,
    constant: &[Override],
    axes: &[Axis],
    continued: Option<u64>,
    map: &SourceMap,
) -> Result<ChainDiscard, InputErrors> {
    let changes_period = |k: &str| {
        k == DISCARD_KEY
            || k == RECORD_KEY
            || k.ends_with(".teeth")
            || k.ends_with(".runout_m")
            || k.starts_with("operating.input_gear")
    };
    for (i, a) in axes.iter().enumerate() {
        if let Some(k) = a.keys.iter().find(|k| changes_period(k)) {
            return Err(InputErrors(vec![map.error_at(
                &format!("axis.{i}.keys"),
                format!(
                    "`{k}` changes the run length or the excitation period between points; a campaign with a continuation axis keeps them fixed (set it in [set] instead)"
                ),
            )]));
        }
    }
    let valid = base.with_overrides(constant)?;
    let model = crate::model::compile(valid).model;
    let Some(period_cycles) = model.excitation_period_cycles else {
        return Err(InputErrors(vec![map.error_at(
            "axis",
            "continuation needs excitations that repeat together (mesh and shaft frequencies with a common period); this train's do not, so a point cannot end at the phase it began with",
        )]));
    };
    let s = &model.settings;
    let round = |d: u64, field: &str| {
        crate::archive::chain_state::whole_period_discard(d, s.record_cycles, period_cycles)
            .ok_or_else(|| InputErrors(vec![map.error_at(field, "too many cycles")]))
    };
    let cold = round(s.discard_cycles, "campaign")?;
    let continued = round(
        continued.unwrap_or(s.discard_cycles),
        "campaign.continued_discard_cycles",
    )?;
    // The same bound as a scenario's discard_cycles + record_cycles.
    let most = crate::scenario::PLAUSIBLE.cycles;
    if continued.saturating_add(s.record_cycles) > most {
        return Err(InputErrors(vec![map.error_at(
            "campaign.continued_discard_cycles",
            format!(
                "{continued} (rounded to whole excitation periods) + record_cycles {} exceeds {most} cycles",
                s.record_cycles
            ),
        )]));
    }
    Ok(ChainDiscard {
        period_cycles,
        record_cycles: s.record_cycles,
        cold,
        continued,
    })
}

fn mesh_infos(valid: &ValidScenario) -> Vec<MeshInfo> {
    valid
        .scenario()
        .meshes
        .keys()
        .zip(&valid.topology().stage)
        .enumerate()
        .map(|(s, (id, &stage))| MeshInfo {
            id: id.clone(),
            stage,
            mesh_orders: Some(mesh_orders(valid, s)),
        })
        .collect()
}

/// Mesh frequency of mesh `s` in orders of the input shaft: driver teeth x driver speed per
/// unit input speed (a constant of the train's kinematics).
fn mesh_orders(valid: &ValidScenario, s: usize) -> f64 {
    let topo = valid.topology();
    let driver = topo.mesh_gears[s].0;
    let teeth = valid.scenario().gears[driver].teeth;
    f64::from(teeth) * topo.speeds_rad_s(1.0)[driver].abs()
}

/// The base scenario's text and origin: stored (an archived campaign), a path, or inline.
fn resolve_base(
    file: &CampaignFile,
    map: &SourceMap,
    origin: &str,
    dir: &Path,
    stored: Option<(String, String)>,
) -> Result<(String, String, Option<PathBuf>), InputErrors> {
    match (&file.campaign.base, &file.base, stored) {
        // A stored base.toml has its tables inline already: it may name no file.
        (_, _, Some((text, origin))) => Ok((text, origin, None)),
        (Some(_), Some(_), None) | (None, None, None) => Err(map
            .error_at(
                "campaign",
                "give the base scenario either as `base = \"file.toml\"` in [campaign] or inline as a [base] table",
            )
            .into()),
        (Some(p), None, None) => {
            let full: PathBuf = dir.join(p);
            let t = scenario::read_input(&full, "base scenario").map_err(|e| {
                InputErrors::from(map.error_at(
                    "campaign.base",
                    e.0.first().map_or(String::new(), |x| x.message.clone()),
                ))
            })?;
            let folder = full.parent().map(Path::to_path_buf);
            Ok((t, full.display().to_string(), folder))
        }
        (None, Some(t), None) => Ok((
            toml::to_string(t).map_err(|e| InputErrors::from(map.error_at("base", e.to_string())))?,
            format!("{origin} [base]"),
            Some(dir.to_path_buf()),
        )),
    }
}

fn check_header(file: &CampaignFile, map: &SourceMap, errors: &mut Vec<InputError>) {
    if let Err(m) = crate::names::check(&file.campaign.name) {
        errors.push(map.error_at("campaign.name", format!("invalid campaign name: {m}")));
    }
    if file.output.every == 0 {
        errors.push(map.error_at("output.every", "must be >= 1"));
    }
    if let Err(m) = Format::check_unique(&file.output.formats) {
        errors.push(map.error_at("output.formats", m.to_string()));
    }
}

/// Refuse a grid whose run count overflows the bound, before anything is expanded.
fn check_run_count(axes: &[Axis], combine: Combine, map: &SourceMap, errors: &mut Vec<InputError>) {
    let random: Vec<&Axis> = axes.iter().filter(|a| a.is_random()).collect();
    if random
        .windows(2)
        .any(|w| w[0].values.len() != w[1].values.len())
    {
        let lens: Vec<String> = random
            .iter()
            .map(|a| format!("{} has {}", a.name, a.values.len()))
            .collect();
        errors.push(map.error_at(
            "axis",
            format!(
                "random axes are drawn together (draw i takes the i-th value of each) and need equal `samples`: {}",
                lens.join(", ")
            ),
        ));
    }
    let count = match combine {
        Combine::Grid => axes
            .iter()
            .filter(|a| !a.is_random())
            .chain(random.first().copied())
            .try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64)),
        Combine::Zip => Some(axes.first().map_or(1, |a| a.values.len() as u64)),
    };
    let directions: u64 = axes
        .iter()
        .map(|a| {
            if a.continuation == Some(Continuation::Both) {
                2
            } else {
                1
            }
        })
        .product();
    match count.and_then(|n| n.checked_mul(directions)) {
        Some(n) if n <= MAX_RUNS => {}
        n => errors.push(map.error_at(
            "axis",
            format!(
                "the axes expand to {} runs; a campaign may have at most {MAX_RUNS}",
                n.map_or("more than 2^64".to_string(), |n| n.to_string())
            ),
        )),
    }
    if combine == Combine::Zip
        && axes
            .windows(2)
            .any(|w| w[0].values.len() != w[1].values.len())
    {
        let lens: Vec<String> = axes
            .iter()
            .map(|a| format!("{} has {}", a.name, a.values.len()))
            .collect();
        errors.push(map.error_at(
            "campaign.combine",
            format!("zipped axes need equal lengths: {}", lens.join(", ")),
        ));
    }
    if axes.iter().filter(|a| a.continuation.is_some()).count() > 1 {
        errors.push(map.error_at("axis", "at most one axis can be a continuation axis"));
    }
}

/// Every key must exist in the base scenario with the right type: try the constants, then
/// each axis with its first value. Values are judged per run (an invalid point fails alone).
fn check_keys(
    base: &Base,
    constant: &[Override],
    axes: &[Axis],
    map: &SourceMap,
) -> Result<(), InputErrors> {
    if let Err(e) = base.check_structure(constant) {
        return Err(InputErrors(
            e.0.into_iter()
                .map(|mut x| {
                    x.message = format!("in [set]: {}", x.message);
                    x
                })
                .collect(),
        ));
    }
    let mut errors = Vec::new();
    for o in constant {
        let key = o.key();
        if let Some(axis) = axes.iter().find(|a| a.keys.contains(&key)) {
            errors.push(map.error_at(
                "set",
                format!(
                    "`{key}` is set here and by axis `{}`: the axis would override it at every run; remove one",
                    axis.name
                ),
            ));
        }
    }
    for (i, axis) in axes.iter().enumerate() {
        // After the constants, as at run time: an axis may set an element of an array that
        // [set] gives (`gears.g3.center_error_um.0` after `center_error_um = [0, 0]`).
        let sets: Vec<Override> = constant
            .iter()
            .cloned()
            .chain(
                axis.keys
                    .iter()
                    .map(|k| Override::new(k, axis.values[0].to_toml_edit())),
            )
            .collect();
        if let Err(e) = base.check_structure(&sets) {
            let first = &e.0[0];
            errors.push(map.error_at(
                &format!("axis.{i}.keys"),
                format!(
                    "axis `{}` does not fit the base scenario: {}{}",
                    axis.name,
                    first.field.as_ref().map(|f| format!("{f}: ")).unwrap_or_default(),
                    first.message
                ),
            ));
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(InputErrors(errors))
    }
}

/// `[set]` may use dotted keys, nested tables or quoted keys with dots: all become paths.
fn flatten(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Override>) {
    for (k, v) in t {
        prefix.push(k.clone());
        match v {
            toml::Value::Table(inner) => flatten(inner, prefix, out),
            leaf => {
                let value = leaf
                    .to_string()
                    .parse::<toml_edit::Value>()
                    .unwrap_or_else(|_| toml_edit::Value::from(leaf.to_string()));
                out.push(Override::new(&prefix.join("."), value));
            }
        }
        prefix.pop();
    }
}

fn build_axes(
    defs: &[AxisFile],
    map: &SourceMap,
    reserved: &[String],
    errors: &mut Vec<InputError>,
) -> Vec<Axis> {
    let mut axes = Vec::new();
    for (i, a) in defs.iter().enumerate() {
        let at = |f: &str| format!("axis.{i}.{f}");
        if a.keys.is_empty() {
            errors.push(map.error_at(&at("keys"), format!("axis `{}` sets no keys", a.name)));
        }
        if let Err(m) = crate::names::check(&a.name) {
            errors.push(map.error_at(&at("name"), format!("invalid axis name: {m}")));
        } else if let Some(r) = reserved.iter().find(|r| r.eq_ignore_ascii_case(&a.name)) {
            // Case-insensitive: DuckDB's column names are, so `Status` would shadow `status`.
            errors.push(map.error_at(
                &at("name"),
                format!(
                    "axis name `{}` is a column of summary.parquet already (`{r}`; column names are compared ignoring case, as DuckDB does); choose another",
                    a.name
                ),
            ));
        } else if defs[..i]
            .iter()
            .any(|b| b.name.eq_ignore_ascii_case(&a.name))
        {
            errors.push(map.error_at(&at("name"), format!("axis name `{}` is used twice", a.name)));
        }
        match axis_values(a) {
            Ok((_, Some(_))) if a.continuation.is_some() => errors.push(map.error_at(
                &at("continuation"),
                format!(
                    "random axis `{}` cannot be a continuation axis (its values are in no order)",
                    a.name
                ),
            )),
            Ok((values, _)) if a.continuation.is_some() && !ascending(&values) => {
                errors.push(map.error_at(
                    &format!("axis.{i}.values"),
                    format!(
                        "continuation axis `{}` needs numbers in increasing order (up runs along them, down against them)",
                        a.name
                    ),
                ))
            }
            Ok((values, random)) => axes.push(Axis {
                name: a.name.clone(),
                keys: a.keys.clone(),
                values,
                continuation: a.continuation,
                random,
            }),
            Err((field, m)) => errors.push(map.error_at(
                &if field.is_empty() {
                    format!("axis.{i}")
                } else {
                    at(field)
                },
                m,
            )),
        }
    }
    axes
}

/// Strictly increasing numbers?
fn ascending(values: &[AxisValue]) -> bool {
    let numbers: Option<Vec<f64>> = values
        .iter()
        .map(|v| match v {
            AxisValue::Int(i) => Some(*i as f64),
            AxisValue::Float(f) => Some(*f),
            _ => None,
        })
        .collect();
    numbers.is_some_and(|n| n.windows(2).all(|w| w[1] > w[0]))
}

type AxisValues = (Vec<AxisValue>, Option<RandomAxis>);

/// The values of one axis: a list, `steps` values from `from` to `to`, or random draws.
fn axis_values(a: &AxisFile) -> Result<AxisValues, (&'static str, String)> {
    if a.kind == Some(AxisKind::Random) {
        return random_values(a);
    }
    if let Some(field) = random_field(a) {
        return Err((
            field,
            format!(
                "`{field}` belongs to a random axis; give axis `{}` `kind = \"random\"`",
                a.name
            ),
        ));
    }
    given_values(a).map(|v| (v, None))
}

/// The first field of a random axis that a given axis has.
fn random_field(a: &AxisFile) -> Option<&'static str> {
    [
        ("distribution", a.distribution.is_some()),
        ("mean", a.mean.is_some()),
        ("std", a.std.is_some()),
        ("samples", a.samples.is_some()),
        ("seed", a.seed.is_some()),
    ]
    .into_iter()
    .find_map(|(f, present)| present.then_some(f))
}

/// A random axis: its distribution from `distribution` and its parameters, then the draws.
fn random_values(a: &AxisFile) -> Result<AxisValues, (&'static str, String)> {
    let name = &a.name;
    if a.values.is_some() || a.steps.is_some() {
        let f = if a.values.is_some() {
            "values"
        } else {
            "steps"
        };
        return Err((
            f,
            format!("random axis `{name}` draws its values: remove `{f}`"),
        ));
    }
    let need = |v: Option<f64>, f: &'static str, d: &str| {
        v.ok_or((f, format!("a {d} random axis needs `{f}`")))
    };
    let distribution = match a.distribution {
        None => {
            return Err((
                "distribution",
                format!(
                    "random axis `{name}` needs `distribution = \"normal\"` (with `mean`, `std`) or `\"uniform\"` (with `from`, `to`)"
                ),
            ));
        }
        Some(DistributionName::Normal) => {
            if a.from.is_some() || a.to.is_some() {
                return Err((
                    "from",
                    "a normal random axis takes `mean` and `std`, not `from` and `to`".into(),
                ));
            }
            Distribution::Normal {
                mean: need(a.mean, "mean", "normal")?,
                std: need(a.std, "std", "normal")?,
            }
        }
        Some(DistributionName::Uniform) => {
            if a.mean.is_some() || a.std.is_some() {
                return Err((
                    "mean",
                    "a uniform random axis takes `from` and `to`, not `mean` and `std`".into(),
                ));
            }
            Distribution::Uniform {
                from: need(a.from, "from", "uniform")?,
                to: need(a.to, "to", "uniform")?,
            }
        }
    };
    let samples = match a.samples {
        Some(n) if (1..=MAX_AXIS_VALUES).contains(&n) => n,
        _ => {
            return Err((
                "samples",
                format!("random axis `{name}` needs `samples` from 1 to {MAX_AXIS_VALUES}"),
            ));
        }
    };
    let seed = a.seed.ok_or(("seed", format!("random axis `{name}` needs a `seed` (an integer >= 0): the same seed draws the same values")))?;
    let spec = RandomAxis {
        distribution,
        samples,
        seed,
    };
    let values = super::random::draw(name, &spec).map_err(|e| ("distribution", e.to_string()))?;
    Ok((
        values.into_iter().map(AxisValue::Float).collect(),
        Some(spec),
    ))
}

/// A given axis's values: a list, or `steps` values from `from` to `to`.
fn given_values(a: &AxisFile) -> Result<Vec<AxisValue>, (&'static str, String)> {
    match (&a.values, a.from, a.to, a.steps) {
        (Some(v), None, None, None) => {
            let typed: Option<Vec<AxisValue>> = v.iter().map(AxisValue::from_toml).collect();
            match typed {
                Some(t) if !t.is_empty() && t.len() <= MAX_AXIS_VALUES as usize => Ok(t),
                _ => Err((
                    "values",
                    format!(
                        "values must be a list of 1 to {MAX_AXIS_VALUES} numbers, strings or booleans"
                    ),
                )),
            }
        }
        (None, Some(from), Some(to), Some(steps)) if (1..=MAX_AXIS_VALUES).contains(&steps) => {
            spaced(from, to, steps, a.spacing)
                .map(|v| v.into_iter().map(AxisValue::Float).collect())
                .map_err(|e| ("from", e.to_string()))
        }
        _ => Err((
            "",
            format!(
                "axis `{}` needs either `values = [...]` or `from`, `to` and `steps` (1 to {MAX_AXIS_VALUES})",
                a.name
            ),
        )),
    }
}

/// Why an axis's values cannot be spaced as asked.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SpacingError {
    #[error("from and to must be finite")]
    NotFinite,
    #[error("log spacing needs from > 0 and to > 0, got {from} and {to}")]
    LogOfNonPositive { from: f64, to: f64 },
}

/// `steps` values from `from` to `to` inclusive, linearly or geometrically spaced.
pub fn spaced(from: f64, to: f64, steps: u32, spacing: Spacing) -> Result<Vec<f64>, SpacingError> {
    if !from.is_finite() || !to.is_finite() {
        return Err(SpacingError::NotFinite);
    }
    if steps == 1 {
        return Ok(vec![from]);
    }
    let n = (steps - 1) as f64;
    match spacing {
        Spacing::Linear => Ok((0..steps)
            .map(|i| {
                if i == steps - 1 {
                    to
                } else {
                    snap(from + (to - from) * i as f64 / n)
                }
            })
            .collect()),
        Spacing::Log => {
            if from <= 0.0 || to <= 0.0 {
                return Err(SpacingError::LogOfNonPositive { from, to });
            }
            let r = (to / from).ln();
            Ok((0..steps)
                .map(|i| {
                    if i == steps - 1 {
                        to
                    } else {
                        snap(from * (r * i as f64 / n).exp())
                    }
                })
                .collect())
        }
    }
}

/// Round to 12 significant digits, so 0.025 + 0.375 is 0.4 and not 0.39999999999999997: the
/// value a user would type, in ids, tables and resolved scenarios.
fn snap(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// Points in a fixed order, so the same campaign always gives the same id to the same point.
/// A continuation axis is expanded last (fastest): each chain is the run of points along it,
/// with all other axes fixed; `both` gives every chain twice, up then down.
pub fn expand(axes: &[Axis], combine: Combine) -> Vec<RunPoint> {
    let cont = axes.iter().position(|a| a.continuation.is_some());
    let order: Vec<usize> = (0..axes.len())
        .filter(|&k| Some(k) != cont)
        .chain(cont)
        .collect();
    let combos: Vec<Vec<usize>> = match combine {
        Combine::Zip => {
            let n = axes.first().map_or(1, |a| a.values.len());
            (0..n).map(|i| vec![i; axes.len()]).collect()
        }
        Combine::Grid => {
            // The random axes are one dimension, at the place of the first: draw i of each.
            let random: Vec<usize> = (0..axes.len()).filter(|&k| axes[k].is_random()).collect();
            let mut combos = vec![vec![0usize; axes.len()]];
            for &k in &order {
                let tied: &[usize] = match random.first() {
                    Some(&first) if k == first => &random,
                    Some(_) if axes[k].is_random() => continue,
                    _ => std::slice::from_ref(&k),
                };
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        (0..axes[k].values.len()).map(move |i| {
                            let mut c = c.clone();
                            tied.iter().for_each(|&t| c[t] = i);
                            c
                        })
                    })
                    .collect();
            }
            combos
        }
    };
    let directions: Vec<Option<Direction>> = match cont.and_then(|k| axes[k].continuation) {
        None => vec![None],
        Some(Continuation::Up) => vec![Some(Direction::Up)],
        Some(Continuation::Down) => vec![Some(Direction::Down)],
        Some(Continuation::Both) => vec![Some(Direction::Up), Some(Direction::Down)],
    };
    let chain_len = cont.map_or(1, |k| {
        if combine == Combine::Grid {
            axes[k].values.len()
        } else {
            combos.len()
        }
    });
    let mut points = Vec::new();
    for (c, group) in combos.chunks(chain_len.max(1)).enumerate() {
        for (d, dir) in directions.iter().enumerate() {
            let chain = c * directions.len() + d;
            let along: Vec<&Vec<usize>> = match dir {
                Some(Direction::Down) => group.iter().rev().collect(),
                _ => group.iter().collect(),
            };
            for (pos, idx) in along.into_iter().enumerate() {
                points.push(RunPoint {
                    index: 0,
                    id: String::new(),
                    values: idx
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| axes[k].values[i].clone())
                        .collect(),
                    direction: *dir,
                    chain: dir.map(|_| (chain, pos)),
                });
            }
        }
    }
    let width = points.len().saturating_sub(1).to_string().len().max(5);
    for (index, p) in points.iter_mut().enumerate() {
        p.index = index;
        p.id = format!("r{index:0width$}");
    }
    points
}

fn fingerprint(
    base: &str,
    constant: &[Override],
    axes: &[Axis],
    combine: Combine,
    continued: Option<u64>,
) -> String {
    let mut h = Sha256::new();
    h.update(base.as_bytes());
    for o in constant {
        h.update(o.to_string().as_bytes());
        h.update([0]);
    }
    h.update(serde_json::to_vec(&(axes, combine)).unwrap_or_default());
    if let Some(c) = continued {
        h.update(format!("continued_discard_cycles={c}").as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(name: &str, n: usize, continuation: Option<Continuation>) -> Axis {
        Axis {
            name: name.into(),
            keys: vec![],
            values: (0..n as i64).map(AxisValue::Int).collect(),
            continuation,
            random: None,
        }
    }

    #[test]
    fn grid_first_axis_slowest_and_stable_ids() {
        let p = expand(&[axis("a", 2, None), axis("b", 3, None)], Combine::Grid);
        assert_eq!(p.len(), 6);
        assert_eq!(p[4].values, vec![AxisValue::Int(1), AxisValue::Int(1)]);
        assert_eq!(p[5].id, "r00005");
        assert!(p.iter().all(|x| x.chain.is_none()));
    }

    #[test]
    fn random_axes_are_one_dimension_of_the_grid() {
        let random = |name: &str, n: usize| Axis {
            random: Some(RandomAxis {
                distribution: Distribution::Uniform { from: 0.0, to: 1.0 },
                samples: n as u32,
                seed: 1,
            }),
            ..axis(name, n, None)
        };
        // fixed a (2) x draws (3 of r1 and r2 together) x fixed b (2): 12 runs, not 36.
        let axes = [
            axis("a", 2, None),
            random("r1", 3),
            axis("b", 2, None),
            random("r2", 3),
        ];
        let p = expand(&axes, Combine::Grid);
        assert_eq!(p.len(), 12);
        for x in &p {
            assert_eq!(x.values[1], x.values[3], "draw i of every random axis");
        }
        // The draws vary slower than b (they sit where the first random axis is).
        let draw = |i: usize| p[i].values[1].clone();
        assert_eq!(draw(0), draw(1));
        assert_ne!(draw(1), draw(2));
    }

    #[test]
    fn continuation_axis_runs_fastest_in_chains() {
        // Continuation on the first axis: it still varies fastest, one chain per value of b.
        let p = expand(
            &[
                axis("speed", 3, Some(Continuation::Both)),
                axis("b", 2, None),
            ],
            Combine::Grid,
        );
        assert_eq!(p.len(), 12);
        let chain0: Vec<i64> = p[..3]
            .iter()
            .map(|x| {
                if let AxisValue::Int(i) = x.values[0] {
                    i
                } else {
                    -1
                }
            })
            .collect();
        assert_eq!(chain0, [0, 1, 2]);
        assert_eq!(p[3].direction, Some(Direction::Down));
        assert_eq!(p[3].values[0], AxisValue::Int(2), "down starts at the top");
        assert_eq!(p[4].chain, Some((1, 1)));
        assert_eq!(p[6].values[1], AxisValue::Int(1), "next chain: next b");
    }

    #[test]
    fn spacing() {
        assert_eq!(
            spaced(0.0, 1.0, 5, Spacing::Linear).unwrap(),
            vec![0.0, 0.25, 0.5, 0.75, 1.0]
        );
        let l = spaced(1.0, 100.0, 3, Spacing::Log).unwrap();
        assert!((l[1] - 10.0).abs() < 1e-9);
        assert!(spaced(0.0, 1.0, 3, Spacing::Log).is_err());
        assert!(spaced(f64::NAN, 1.0, 3, Spacing::Linear).is_err());
    }
}
