//! Scenario files: parse, apply `--set` overrides, validate. Everything that can be wrong with an
//! input is found here, before a model is built or a file is written.

mod overrides;
mod position;
mod schema;
mod validate;

pub use overrides::{Override, apply_overrides};
pub use position::SourceMap;
pub use schema::*;

use std::fmt;
use std::path::Path;

/// An input error, located in the file (line, column) or in the `--set` that caused it.
#[derive(Debug, Clone)]
pub struct InputError {
    /// File name (or `--set`) the error is in.
    pub origin: String,
    /// 1-based line and column, when known.
    pub line_col: Option<(usize, usize)>,
    /// Dotted path of the field, when known.
    pub field: Option<String>,
    pub message: String,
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
#[derive(Debug, Clone)]
pub struct InputErrors(pub Vec<InputError>);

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

/// A scenario as loaded: the typed value and the resolved TOML text (overrides applied), which
/// is what every output stores as its provenance.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    pub resolved_toml: String,
}

/// Read, override and validate a scenario file.
pub fn load(path: &Path, overrides: &[Override]) -> Result<LoadedScenario, InputErrors> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputErrors(vec![InputError {
            origin: path.display().to_string(),
            line_col: None,
            field: None,
            message: format!("cannot read scenario: {e}"),
        }])
    })?;
    from_str(&text, &path.display().to_string(), overrides)
}

/// Parse, override and validate scenario text. `origin` names it in error messages.
///
/// The file is first checked as written, so errors point at its own lines; the overrides are
/// then applied and the result checked again, with errors naming the `--set` responsible.
pub fn from_str(
    text: &str,
    origin: &str,
    overrides: &[Override],
) -> Result<LoadedScenario, InputErrors> {
    let file_map = SourceMap::new(text, origin).map_err(|e| InputErrors(vec![e]))?;
    let as_written: Scenario = file_map.parse_as()?;
    if overrides.is_empty() {
        validate::validate(&as_written, &file_map, &[])?;
        return Ok(LoadedScenario {
            scenario: as_written,
            resolved_toml: text.to_string(),
        });
    }
    let resolved = apply_overrides(text, overrides).map_err(|e| InputErrors(vec![e]))?;
    let resolved_map = SourceMap::new(&resolved.text, origin).map_err(|e| InputErrors(vec![e]))?;
    let scenario: Scenario = resolved_map
        .parse_as()
        .map_err(|errs| blame_overrides(errs, overrides))?;
    validate::validate(&scenario, &file_map, &resolved.touched)?;
    Ok(LoadedScenario {
        scenario,
        resolved_toml: resolved.text,
    })
}

/// The file parsed fine as written, so a deserialisation error after overriding is the
/// overrides' fault: say which ones were applied.
fn blame_overrides(errs: InputErrors, overrides: &[Override]) -> InputErrors {
    let applied: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
    InputErrors(
        errs.0
            .into_iter()
            .map(|e| InputError {
                origin: format!("--set {}", applied.join(" --set ")),
                line_col: None,
                field: e.field,
                message: e.message,
            })
            .collect(),
    )
}
