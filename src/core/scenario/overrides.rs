//! `--set KEY=VALUE` overrides by dotted path, with `*` matching every key of a table
//! (`meshes.*.modification.rho_um=6`). They edit the TOML document itself, so the resolved
//! scenario is again a plain TOML file that reproduces the run.

use super::InputError;
use std::fmt;
use std::str::FromStr;

/// One `KEY=VALUE` override. VALUE is a TOML value; a bare word is taken as a string.
#[derive(Debug, Clone)]
pub struct Override {
    pub path: Vec<String>,
    pub value: toml_edit::Value,
}

impl Override {
    pub fn new(path: &str, value: toml_edit::Value) -> Self {
        Self {
            path: path.split('.').map(str::to_string).collect(),
            value,
        }
    }

    pub fn key(&self) -> String {
        self.path.join(".")
    }
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key(), self.value.to_string().trim())
    }
}

impl FromStr for Override {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (key, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}` is not KEY=VALUE"))?;
        let key = key.trim();
        if key.is_empty() || key.split('.').any(str::is_empty) {
            return Err(format!("`{key}` is not a dotted key like meshes.m1.phase"));
        }
        let value = value.trim();
        let value = value
            .parse::<toml_edit::Value>()
            .unwrap_or_else(|_| toml_edit::Value::from(value));
        Ok(Override::new(key, value))
    }
}

/// Tables keyed by component id: a `--set` must not invent a new gear, shaft or mesh.
const ID_TABLES: [&str; 3] = ["gears", "shafts", "meshes"];

/// Apply `overrides` to a parsed document in place. Returns the concrete dotted paths they
/// touched (wildcards expanded).
pub fn apply_overrides(
    doc: &mut toml_edit::DocumentMut,
    overrides: &[Override],
) -> Result<Vec<String>, InputError> {
    let mut touched = Vec::new();
    for o in overrides {
        let err = |message: String| InputError {
            origin: format!("--set {o}"),
            line_col: None,
            field: Some(o.key()),
            message,
        };
        let n = set_path(
            doc.as_item_mut(),
            &o.path,
            &o.value,
            &mut Vec::new(),
            &mut touched,
        )
        .map_err(|e| err(e.to_string()))?;
        if n == 0 {
            return Err(err("`*` matched nothing".into()));
        }
    }
    Ok(touched)
}

/// Fields whose value decides the topology (ids, connections, teeth, radii, senses): a point
/// that overrides none of them reuses its base's topology analysis.
pub fn touches_topology(path: &str) -> bool {
    let parts: Vec<&str> = path.split('.').collect();
    match parts.as_slice() {
        ["operating", "input_gear" | "output_gear"] => true,
        ["gears", _, field, ..] => TOPOLOGY_GEAR_FIELDS.contains(field),
        ["shafts", _, "gears", ..] => true,
        ["meshes", _, "driver" | "driven"] => true,
        [table] => ID_TABLES.contains(table),
        _ => false,
    }
}

/// Gear fields the topology reads (directly, or through the base radius they determine).
const TOPOLOGY_GEAR_FIELDS: [&str; 7] = [
    "teeth",
    "base_radius_m",
    "rotation",
    "module_m",
    "pressure_angle_deg",
    "profile_shift",
    "helix_angle_deg",
];

/// Why an override's path cannot be set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
enum PathError {
    #[error("{0} is a value, not a table")]
    NotATable(String),
    #[error("empty path")]
    Empty,
    #[error("no {kind} `{key}` in the scenario (known: {})", known.join(", "))]
    UnknownId {
        kind: &'static str,
        key: String,
        known: Vec<String>,
    },
    #[error("cannot create `{0}`")]
    CannotCreate(String),
    #[error("`{path}` is an array of {len}: `{index}` is no index of it (0 to {})", len.saturating_sub(1))]
    BadIndex {
        path: String,
        index: String,
        len: usize,
    },
}

/// Set element `index` (a decimal position) of an array value: `center_error_um.0=20`.
fn set_element(
    array: &mut toml_edit::Array,
    index: &str,
    value: &toml_edit::Value,
    prefix: &[String],
) -> Result<(), PathError> {
    let len = array.len();
    let bad = || PathError::BadIndex {
        path: prefix.join("."),
        index: index.to_string(),
        len,
    };
    let i: usize = index.parse().map_err(|_| bad())?;
    let slot = array.get_mut(i).ok_or_else(bad)?;
    let mut new = value.clone();
    *new.decor_mut() = slot.decor().clone();
    *slot = new;
    Ok(())
}

/// Set `value` at `path` below `item`; returns how many leaves were set.
fn set_path(
    item: &mut toml_edit::Item,
    path: &[String],
    value: &toml_edit::Value,
    prefix: &mut Vec<String>,
    touched: &mut Vec<String>,
) -> Result<usize, PathError> {
    let here = if prefix.is_empty() {
        "the scenario".to_string()
    } else {
        format!("`{}`", prefix.join("."))
    };
    let table = item.as_table_like_mut().ok_or(PathError::NotATable(here))?;
    let Some((head, rest)) = path.split_first() else {
        return Err(PathError::Empty);
    };
    let keys: Vec<String> = if head == "*" {
        table.iter().map(|(k, _)| k.to_string()).collect()
    } else {
        vec![head.clone()]
    };
    let mut count = 0;
    for key in keys {
        prefix.push(key.clone());
        if rest.is_empty() {
            set_leaf(table, &key, value);
            touched.push(prefix.join("."));
            count += 1;
        } else if let [index] = rest
            && let Some(array) = table.get_mut(&key).and_then(|i| i.as_array_mut())
        {
            set_element(array, index, value, prefix)?;
            touched.push(format!("{}.{index}", prefix.join(".")));
            count += 1;
        } else {
            if table.get(&key).is_none() {
                let in_id_table = prefix.len() == 2 && ID_TABLES.contains(&prefix[0].as_str());
                if in_id_table {
                    let known: Vec<String> = table.iter().map(|(k, _)| k.to_string()).collect();
                    let kind = match prefix[0].as_str() {
                        "gears" => "gear",
                        "shafts" => "shaft",
                        _ => "mesh",
                    };
                    return Err(PathError::UnknownId { kind, key, known });
                }
                table.insert(&key, toml_edit::table());
            }
            let Some(child) = table.get_mut(&key) else {
                return Err(PathError::CannotCreate(key));
            };
            count += set_path(child, rest, value, prefix, touched)?;
        }
        prefix.pop();
    }
    Ok(count)
}

/// Replace a value in place, keeping its comments, so the resolved file reads like the original.
fn set_leaf(table: &mut dyn toml_edit::TableLike, key: &str, value: &toml_edit::Value) {
    let mut new = value.clone();
    if let Some(old) = table.get(key).and_then(|i| i.as_value()) {
        *new.decor_mut() = old.decor().clone();
    } else {
        new.decor_mut().clear();
    }
    table.insert(key, toml_edit::Item::Value(new));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> toml_edit::DocumentMut {
        "[gears.g1]\nmass_kg = 1.0 # kg\n[gears.g2]\nmass_kg = 2.0\n[meshes.m1]\nphase = 0.0\n"
            .parse()
            .unwrap()
    }

    #[test]
    fn paths_wildcards_and_comments() {
        let mut d = doc();
        let o: Override = "gears.*.mass_kg=3".parse().unwrap();
        let touched = apply_overrides(&mut d, &[o]).unwrap();
        assert_eq!(touched, ["gears.g1.mass_kg", "gears.g2.mass_kg"]);
        let text = d.to_string();
        assert!(text.contains("mass_kg = 3 # kg"), "comment kept: {text}");
        // A new leaf in an existing table is allowed; a new component id is not.
        let o: Override = "meshes.m1.modification.rho_um=6".parse().unwrap();
        assert!(apply_overrides(&mut d, &[o]).is_ok());
        let o: Override = "meshes.m9.phase=0.5".parse().unwrap();
        let e = apply_overrides(&mut d, &[o]).unwrap_err();
        assert!(e.message.contains("no mesh `m9`"), "{e}");
        let o: Override = "gears.g1.mass_kg.x=1".parse().unwrap();
        assert!(
            apply_overrides(&mut d, &[o])
                .unwrap_err()
                .message
                .contains("is a value")
        );
    }

    #[test]
    fn array_elements_by_index() {
        let mut d: toml_edit::DocumentMut = "[gears.g1]\ncenter_error_um = [0.0, 0.0]\n"
            .parse()
            .unwrap();
        let o: Override = "gears.g1.center_error_um.1=20.5".parse().unwrap();
        let touched = apply_overrides(&mut d, &[o]).unwrap();
        assert_eq!(touched, ["gears.g1.center_error_um.1"]);
        assert!(
            d.to_string().contains("center_error_um = [0.0, 20.5]"),
            "{d}"
        );
        for bad in [
            "gears.g1.center_error_um.2=1",
            "gears.g1.center_error_um.x=1",
        ] {
            let e = apply_overrides(&mut d, &[bad.parse().unwrap()]).unwrap_err();
            assert!(e.message.contains("is an array of 2"), "{e}");
        }
    }

    #[test]
    fn parsing_overrides() {
        let o: Override = "solver.integrator=dopri5".parse().unwrap();
        assert_eq!(o.value.as_str(), Some("dopri5"), "a bare word is a string");
        assert!("novalue".parse::<Override>().is_err());
        assert!("a..b=1".parse::<Override>().is_err());
    }

    #[test]
    fn topology_fields() {
        assert!(touches_topology("gears.g1.teeth"));
        assert!(touches_topology("meshes.m1.driver"));
        assert!(!touches_topology("meshes.m1.modification.rho_um"));
        assert!(!touches_topology("operating.input_speed_rpm"));
    }
}
