//! Scenario files: parse, apply `--set` overrides, validate. Everything that can be wrong with an
//! input is found here, before a model is built or a file is written.
//!
//! Parse, don't validate: [`ValidScenario`] can only be built by the validator, and
//! `model::compile` consumes it. It carries the topology analysed once during validation and
//! the provenance (name, resolved TOML, fingerprint) that travels beside the compiled model.

mod check;
mod derive;
mod helix;
mod inline_tables;
mod overrides;
pub mod pair_table;
pub mod pitch;
mod position;
mod schema;
mod validate;

pub use check::{PLAUSIBLE, Plausible};
pub use derive::{Derived, DerivedGear, DerivedLaw, DerivedMesh};
pub use overrides::{Override, apply_overrides, touches_topology};
pub use position::SourceMap;
pub use schema::*;

use crate::topology::Topology;
use sha2::{Digest, Sha256};
use std::fmt;
use std::path::Path;

/// Largest scenario or campaign file geardyn reads (a real one is a few KB; the resolved text is
/// stored in every output file's metadata, where readers cap what they accept).
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// An input error, located in the file (line, column) or in the `--set` that caused it.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// File name (or `--set`) the error is in.
    pub origin: String,
    /// 1-based line and column, when known.
    pub line_col: Option<(usize, usize)>,
    /// Dotted path of the field, when known.
    pub field: Option<String>,
    pub message: String,
}

impl InputError {
    /// An error about a whole input, with no position.
    pub fn whole(origin: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            origin: origin.into(),
            line_col: None,
            field: None,
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some((line, col)) = self.line_col {
            write!(f, ":{line}:{col}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "{field}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

/// All errors found in one input, reported together so a user fixes a file in one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct InputErrors(pub Vec<InputError>);

impl From<InputError> for InputErrors {
    fn from(e: InputError) -> Self {
        Self(vec![e])
    }
}

impl fmt::Display for InputErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputErrors {}

/// Where a run's scenario came from: what every output stores beside its data.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// `meta.name` of the scenario.
    pub name: String,
    /// The scenario text with the overrides applied: it reproduces the run.
    pub resolved_toml: String,
    /// SHA-256 of `resolved_toml`, hex.
    pub fingerprint: String,
}

impl Provenance {
    fn new(name: &str, resolved_toml: String) -> Self {
        Self {
            name: name.to_string(),
            fingerprint: sha256_hex(resolved_toml.as_bytes()),
            resolved_toml,
        }
    }
}

/// SHA-256 of `bytes` as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A scenario that passed validation. Only this module builds one.
#[derive(Debug, Clone)]
pub struct ValidScenario {
    scenario: Scenario,
    topology: Topology,
    derived: Derived,
    provenance: Provenance,
}

impl ValidScenario {
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    pub fn provenance(&self) -> &Provenance {
        &self.provenance
    }

    /// What validation derived from the geometry (radii, masses, contact ratios, stiffness).
    pub fn derived(&self) -> &Derived {
        &self.derived
    }

    /// The parts, for the compiler.
    pub(crate) fn into_parts(self) -> (Scenario, Topology, Derived, Provenance) {
        (self.scenario, self.topology, self.derived, self.provenance)
    }
}

/// A scenario parsed and validated once, to which per-run overrides are applied on the parsed
/// document (no text is parsed again) and whose topology is reused when the overrides do not
/// touch it.
#[derive(Debug, Clone)]
pub struct Base {
    doc: toml_edit::DocumentMut,
    map: SourceMap,
    valid: ValidScenario,
}

impl Base {
    /// Parse and validate scenario text. `origin` names it in error messages. The text cannot
    /// name files (a `stiffness.file` is refused): see [`Base::parse_in`].
    pub fn parse(text: &str, origin: &str) -> Result<Self, InputErrors> {
        Self::parse_in(text, origin, None)
    }

    /// Parse and validate scenario text read from a file in folder `dir`, against which the
    /// files it names (`stiffness.file`) are read. Their contents are written inline into the
    /// resolved scenario, so it reproduces the run without them; errors still point at the
    /// text as written (or at the named file's line and column).
    pub fn parse_in(text: &str, origin: &str, dir: Option<&Path>) -> Result<Self, InputErrors> {
        check_size(text.len() as u64, origin)?;
        let map = SourceMap::new(text, origin)?;
        let mut scenario: Scenario = map.parse_as()?;
        let mut doc = map.document_mut();
        let resolved = if inline_tables::inline(&mut scenario, &mut doc, &map, dir)? {
            let t = doc.to_string();
            check_size(t.len() as u64, &format!("{origin} with its tables inline"))?;
            t
        } else {
            text.to_string()
        };
        let (topology, derived) = validate::validate(&scenario, &map, &[], None)?;
        let provenance = Provenance::new(&scenario.meta.name, resolved);
        Ok(Self {
            doc,
            map,
            valid: ValidScenario {
                scenario,
                topology,
                derived,
                provenance,
            },
        })
    }

    pub fn valid(&self) -> &ValidScenario {
        &self.valid
    }

    pub fn origin(&self) -> &str {
        self.map.origin()
    }

    /// Whether `overrides` fit the base's structure (keys exist, types match), without judging
    /// the values: a campaign checks its keys this way before anything runs, and leaves a
    /// physically invalid point to fail on its own.
    pub fn check_structure(&self, overrides: &[Override]) -> Result<(), InputErrors> {
        let mut doc = self.doc.clone();
        apply_overrides(&mut doc, overrides)?;
        toml_edit::de::from_document::<Scenario>(doc)
            .map(|_| ())
            .map_err(|e| blame_overrides(e.message(), overrides))
    }

    /// The base's resolved text with `overrides` applied (no validation): how a campaign run's
    /// scenario is recovered from base.toml and the overrides in its summary.
    pub fn resolved_text(&self, overrides: &[Override]) -> Result<String, InputErrors> {
        let mut doc = self.doc.clone();
        apply_overrides(&mut doc, overrides)?;
        Ok(doc.to_string())
    }

    /// SHA-256 of the base text.
    pub fn fingerprint(&self) -> &str {
        &self.valid.provenance.fingerprint
    }

    /// The base with `overrides` applied, validated. Errors name the file position of the
    /// field, or the `--set` that put a bad value there.
    pub fn with_overrides(&self, overrides: &[Override]) -> Result<ValidScenario, InputErrors> {
        if overrides.is_empty() {
            return Ok(self.valid.clone());
        }
        let mut doc = self.doc.clone();
        let touched = apply_overrides(&mut doc, overrides)?;
        let resolved_toml = doc.to_string();
        check_size(resolved_toml.len() as u64, "--set")?;
        let scenario: Scenario = toml_edit::de::from_document(doc)
            .map_err(|e| blame_overrides(e.message(), overrides))?;
        let known = (!touched.iter().any(|t| touches_topology(t))).then_some(&self.valid.topology);
        let (topology, derived) = validate::validate(&scenario, &self.map, &touched, known)?;
        let provenance = Provenance::new(&scenario.meta.name, resolved_toml);
        Ok(ValidScenario {
            scenario,
            topology,
            derived,
            provenance,
        })
    }
}

fn check_size(len: u64, origin: &str) -> Result<(), InputErrors> {
    if len > MAX_INPUT_BYTES {
        return Err(InputError::whole(
            origin,
            format!(
                "{len} bytes: a scenario may be at most {MAX_INPUT_BYTES} bytes (it is stored in every output file)"
            ),
        )
        .into());
    }
    Ok(())
}

/// Read a small input file (scenario or campaign), refusing anything over [`MAX_INPUT_BYTES`]
/// before reading it.
pub fn read_input(path: &Path, what: &str) -> Result<String, InputErrors> {
    let origin = path.display().to_string();
    let fail = |m: String| InputErrors::from(InputError::whole(&origin, m));
    let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot read {what}: {e}")))?;
    if !meta.is_file() {
        return Err(fail(format!("cannot read {what}: not a regular file")));
    }
    check_size(meta.len(), &origin)?;
    std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read {what}: {e}")))
}

/// Read, override and validate a scenario file (the files it names are read beside it).
pub fn load(path: &Path, overrides: &[Override]) -> Result<ValidScenario, InputErrors> {
    let text = read_input(path, "scenario")?;
    Base::parse_in(&text, &path.display().to_string(), path.parent())?.with_overrides(overrides)
}

/// Parse, override and validate scenario text. `origin` names it in error messages.
///
/// The file is first checked as written, so errors point at its own lines; the overrides are
/// then applied and the result checked again, with errors naming the `--set` responsible.
pub fn from_str(
    text: &str,
    origin: &str,
    overrides: &[Override],
) -> Result<ValidScenario, InputErrors> {
    Base::parse(text, origin)?.with_overrides(overrides)
}

/// The file parsed fine as written, so a deserialisation error after overriding is the
/// overrides' fault: say which ones were applied.
fn blame_overrides(message: &str, overrides: &[Override]) -> InputErrors {
    let applied: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
    InputError::whole(
        format!("--set {}", applied.join(" --set ")),
        message.trim().to_string(),
    )
    .into()
}
