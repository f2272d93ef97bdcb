//! Campaign files: a base scenario, constant overrides and axes, expanded into runs with stable
//! ids. Checked as strictly as scenarios, before anything runs.

use crate::run::Format;
use crate::scenario::{self, InputError, InputErrors, Override, SourceMap};
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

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
}

/// How axes combine: every combination (grid, first axis slowest) or element by element (zip).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Combine {
    #[default]
    Grid,
    Zip,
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
}

/// Output settings of a campaign.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Trajectory formats written per run; `[]` for summaries only.
    #[serde(default = "all_formats")]
    pub formats: Vec<Format>,
    /// Keep every K-th recorded step in the trajectory files.
    #[serde(default = "one")]
    pub every: u32,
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
        }
    }
}

/// One axis value, typed so the summary table gets a typed column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AxisValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
}

impl AxisValue {
    fn from_toml(v: &toml::Value) -> Option<Self> {
        Some(match v {
            toml::Value::Boolean(b) => Self::Bool(*b),
            toml::Value::Integer(i) => Self::Int(*i),
            toml::Value::Float(f) => Self::Float(*f),
            toml::Value::String(s) => Self::Str(s.clone()),
            _ => return None,
        })
    }

    pub fn to_toml_edit(&self) -> toml_edit::Value {
        match self {
            Self::Bool(b) => (*b).into(),
            Self::Int(i) => (*i).into(),
            Self::Float(f) => (*f).into(),
            Self::Str(s) => s.as_str().into(),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Axis {
    pub name: String,
    pub keys: Vec<String>,
    pub values: Vec<AxisValue>,
}

/// One run of the campaign.
#[derive(Debug, Clone)]
pub struct RunPoint {
    pub index: usize,
    pub id: String,
    /// The value of every axis at this point, in axis order.
    pub values: Vec<AxisValue>,
}

/// A campaign ready to run: base scenario text, overrides and the expanded points.
#[derive(Debug, Clone)]
pub struct Campaign {
    pub name: String,
    pub description: String,
    pub combine: Combine,
    /// The campaign file as written.
    pub text: String,
    pub base_text: String,
    pub base_origin: String,
    pub constant: Vec<Override>,
    pub axes: Vec<Axis>,
    pub output: Output,
    pub points: Vec<RunPoint>,
    /// SHA-256 over everything that decides the runs' results and ids.
    pub fingerprint: String,
}

impl Campaign {
    pub fn load(path: &Path) -> Result<Self, InputErrors> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| one_error(&origin, format!("cannot read campaign: {e}")))?;
        Self::from_str(&text, &origin, path.parent().unwrap_or(Path::new(".")))
    }

    /// A campaign as stored in its directory: campaign.toml with the base from base.toml.
    pub fn load_archived(dir: &Path) -> Result<Self, InputErrors> {
        let path = dir.join("campaign.toml");
        let origin = path.display().to_string();
        let read = |p: &Path| {
            std::fs::read_to_string(p)
                .map_err(|e| one_error(&p.display().to_string(), format!("cannot read: {e}")))
        };
        let text = read(&path)?;
        let base = read(&dir.join("base.toml"))?;
        Self::parse(
            &text,
            &origin,
            dir,
            Some((base, dir.join("base.toml").display().to_string())),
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
        let map = SourceMap::new(text, origin).map_err(|e| InputErrors(vec![e]))?;
        let file: CampaignFile = map.parse_as()?;
        let (base_text, base_origin) = match (&file.campaign.base, &file.base, stored_base) {
            (_, _, Some(stored)) => stored,
            (Some(_), Some(_), None) | (None, None, None) => {
                return Err(InputErrors(vec![map.error_at(
                    "campaign",
                    "give the base scenario either as `base = \"file.toml\"` in [campaign] or inline as a [base] table",
                )]));
            }
            (Some(p), None, None) => {
                let full: PathBuf = dir.join(p);
                let t = std::fs::read_to_string(&full).map_err(|e| {
                    InputErrors(vec![map.error_at(
                        "campaign.base",
                        format!("cannot read base scenario {}: {e}", full.display()),
                    )])
                })?;
                (t, full.display().to_string())
            }
            (None, Some(t), None) => (
                toml::to_string(t).expect("a table serialises"),
                format!("{origin} [base]"),
            ),
        };
        // The base must be a valid scenario on its own.
        scenario::from_str(&base_text, &base_origin, &[])?;

        let mut errors = Vec::new();
        let mut constant = Vec::new();
        flatten(&file.set, &mut Vec::new(), &mut constant);
        let axes = build_axes(&file.axis, &map, &mut errors);
        if file.campaign.name.trim().is_empty() {
            errors.push(map.error_at("campaign.name", "must not be empty"));
        }
        if file.output.every == 0 {
            errors.push(map.error_at("output.every", "must be >= 1"));
        }
        if file.campaign.combine == Combine::Zip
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
        if !errors.is_empty() {
            return Err(InputErrors(errors));
        }
        // Every key must exist in the base scenario: try each axis with its first value.
        if let Err(e) = scenario::apply_overrides(&base_text, &constant)
            .map_err(|e| InputErrors(vec![e]))
            .and_then(|r| check_structure(&r.text, &base_origin))
        {
            return Err(InputErrors(
                e.0.into_iter()
                    .map(|mut x| {
                        x.message = format!("in [set]: {}", x.message);
                        x
                    })
                    .collect(),
            ));
        }
        for (i, axis) in axes.iter().enumerate() {
            let sets: Vec<Override> = axis
                .keys
                .iter()
                .map(|k| Override::new(k, axis.values[0].to_toml_edit()))
                .collect();
            let checked = scenario::apply_overrides(&base_text, &sets)
                .map_err(|e| InputErrors(vec![e]))
                .and_then(|r| check_structure(&r.text, &base_origin));
            if let Err(e) = checked {
                let first = &e.0[0];
                errors.push(map.error_at(
                    &format!("axis.{i}.keys"),
                    format!(
                            "axis `{}` does not fit the base scenario: {}{}",
                            axis.name,
                            first
                                .field
                                .as_ref()
                                .map(|f| format!("{f}: "))
                                .unwrap_or_default(),
                            first.message
                        ),
                ));
            }
        }
        if !errors.is_empty() {
            return Err(InputErrors(errors));
        }
        let points = expand(&axes, file.campaign.combine);
        let fingerprint = fingerprint(&base_text, &constant, &axes, file.campaign.combine);
        Ok(Self {
            name: file.campaign.name,
            description: file.campaign.description,
            combine: file.campaign.combine,
            text: text.to_string(),
            base_text,
            base_origin,
            constant,
            axes,
            output: file.output,
            points,
            fingerprint,
        })
    }

    /// The overrides of one run: constants first, then the axis values.
    pub fn overrides(&self, point: &RunPoint) -> Vec<Override> {
        let mut o = self.constant.clone();
        for (axis, v) in self.axes.iter().zip(&point.values) {
            o.extend(axis.keys.iter().map(|k| Override::new(k, v.to_toml_edit())));
        }
        o
    }

    /// Folder of a run below the campaign directory: `runs/run_id=r00042`.
    pub fn run_dir(&self, dir: &Path, point: &RunPoint) -> PathBuf {
        dir.join("runs").join(format!("run_id={}", point.id))
    }
}

fn one_error(origin: &str, message: String) -> InputErrors {
    InputErrors(vec![InputError {
        origin: origin.into(),
        line_col: None,
        field: None,
        message,
    }])
}

/// Only the structure (keys and types): physical validity is judged per run, and a run whose
/// point is invalid fails on its own without stopping the campaign.
fn check_structure(text: &str, origin: &str) -> Result<(), InputErrors> {
    let map = SourceMap::new(text, origin).map_err(|e| InputErrors(vec![e]))?;
    map.parse_as::<scenario::Scenario>().map(|_| ())
}

/// `[set]` may use dotted keys, nested tables or quoted keys with dots: all become paths.
fn flatten(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Override>) {
    for (k, v) in t {
        prefix.push(k.clone());
        match v {
            toml::Value::Table(inner) => flatten(inner, prefix, out),
            leaf => {
                let value: toml_edit::Value =
                    leaf.to_string().parse().expect("TOML value text reparses");
                out.push(Override::new(&prefix.join("."), value));
            }
        }
        prefix.pop();
    }
}

fn build_axes(defs: &[AxisFile], map: &SourceMap, errors: &mut Vec<InputError>) -> Vec<Axis> {
    let mut axes = Vec::new();
    for (i, a) in defs.iter().enumerate() {
        let at = |f: &str| format!("axis.{i}.{f}");
        if a.keys.is_empty() {
            errors.push(map.error_at(&at("keys"), format!("axis `{}` sets no keys", a.name)));
        }
        if defs[..i].iter().any(|b| b.name == a.name)
            || a.name.is_empty()
            || a.name == "run_id"
            || a.name == "status"
        {
            errors.push(map.error_at(
                &at("name"),
                format!("axis name `{}` is empty, reserved or used twice", a.name),
            ));
        }
        let values = match (&a.values, a.from, a.to, a.steps) {
            (Some(v), None, None, None) => {
                let typed: Option<Vec<AxisValue>> = v.iter().map(AxisValue::from_toml).collect();
                match typed {
                    Some(t) if !t.is_empty() => t,
                    _ => {
                        errors.push(map.error_at(
                            &at("values"),
                            "values must be a non-empty list of numbers, strings or booleans",
                        ));
                        continue;
                    }
                }
            }
            (None, Some(from), Some(to), Some(steps)) if steps >= 1 => {
                match spaced(from, to, steps, a.spacing) {
                    Ok(v) => v.into_iter().map(AxisValue::Float).collect(),
                    Err(m) => {
                        errors.push(map.error_at(&at("from"), m));
                        continue;
                    }
                }
            }
            _ => {
                errors.push(map.error_at(
                    &format!("axis.{i}"),
                    format!("axis `{}` needs either `values = [...]` or `from`, `to` and `steps` (>= 1)", a.name),
                ));
                continue;
            }
        };
        axes.push(Axis {
            name: a.name.clone(),
            keys: a.keys.clone(),
            values,
        });
    }
    axes
}

/// `steps` values from `from` to `to` inclusive, linearly or geometrically spaced.
pub fn spaced(from: f64, to: f64, steps: u32, spacing: Spacing) -> Result<Vec<f64>, String> {
    if !from.is_finite() || !to.is_finite() {
        return Err("from and to must be finite".into());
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
                return Err(format!(
                    "log spacing needs from > 0 and to > 0, got {from} and {to}"
                ));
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
    format!("{v:.11e}").parse().expect("formatted float parses")
}

/// Points in a fixed order, so the same campaign always gives the same id to the same point.
pub fn expand(axes: &[Axis], combine: Combine) -> Vec<RunPoint> {
    let combos: Vec<Vec<AxisValue>> = match combine {
        Combine::Zip => {
            let n = axes.first().map_or(1, |a| a.values.len());
            (0..n)
                .map(|i| axes.iter().map(|a| a.values[i].clone()).collect())
                .collect()
        }
        Combine::Grid => {
            let mut combos = vec![Vec::new()];
            for a in axes {
                combos = combos
                    .into_iter()
                    .flat_map(|c| {
                        a.values.iter().map(move |v| {
                            let mut c = c.clone();
                            c.push(v.clone());
                            c
                        })
                    })
                    .collect();
            }
            combos
        }
    };
    let width = combos.len().saturating_sub(1).to_string().len().max(5);
    combos
        .into_iter()
        .enumerate()
        .map(|(index, values)| RunPoint {
            index,
            id: format!("r{index:0width$}"),
            values,
        })
        .collect()
}

fn fingerprint(base: &str, constant: &[Override], axes: &[Axis], combine: Combine) -> String {
    let mut h = Sha256::new();
    h.update(base.as_bytes());
    for o in constant {
        h.update(o.to_string().as_bytes());
        h.update([0]);
    }
    h.update(serde_json::to_vec(&(axes, combine)).expect("axes serialise"));
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Axis values as JSON, for summaries and manifests.
pub fn point_params(axes: &[Axis], point: &RunPoint) -> IndexMap<String, AxisValue> {
    axes.iter()
        .zip(&point.values)
        .map(|(a, v)| (a.name.clone(), v.clone()))
        .collect()
}
