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

/// The text after overrides, and the concrete dotted paths they touched (wildcards expanded).
pub struct Resolved {
    pub text: String,
    pub touched: Vec<String>,
}

pub fn apply_overrides(text: &str, overrides: &[Override]) -> Result<Resolved, InputError> {
    let mut doc: toml_edit::DocumentMut =
        text.parse().map_err(|e: toml_edit::TomlError| InputError {
            origin: "scenario".into(),
            line_col: None,
            field: None,
            message: e.message().to_string(),
        })?;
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
        .map_err(err)?;
        if n == 0 {
            return Err(err("`*` matched nothing".into()));
        }
    }
    Ok(Resolved {
        text: doc.to_string(),
        touched,
    })
}

/// Set `value` at `path` below `item`; returns how many leaves were set.
fn set_path(
    item: &mut toml_edit::Item,
    path: &[String],
    value: &toml_edit::Value,
    prefix: &mut Vec<String>,
    touched: &mut Vec<String>,
) -> Result<usize, String> {
    let here = if prefix.is_empty() {
        "the scenario".to_string()
    } else {
        format!("`{}`", prefix.join("."))
    };
    let table = item
        .as_table_like_mut()
        .ok_or_else(|| format!("{here} is a value, not a table"))?;
    let (head, rest) = path.split_first().expect("paths are non-empty");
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
                    return Err(format!(
                        "no {kind} `{key}` in the scenario (known: {})",
                        known.join(", ")
                    ));
                }
                table.insert(&key, toml_edit::table());
            }
            let child = table.get_mut(&key).expect("just checked or inserted");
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
