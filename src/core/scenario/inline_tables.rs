//! `stiffness.file`: each mesh's pair-stiffness CSV is read once, when the scenario is loaded,
//! and written inline (`sigma` or `s_mm`, and `k_N_m`) into the parsed scenario and into the
//! document that becomes the resolved scenario. Every output then holds the numbers it ran
//! with, a campaign's base.toml needs no file beside it, and a changed CSV changes the
//! fingerprint.

use super::pair_table::{self, PairTable, PositionUnit};
use super::{InputError, InputErrors, Scenario, SourceMap, sha256_hex};
use std::path::Path;

/// Inline every mesh's table file. Returns whether any was inlined.
pub(super) fn inline(
    scenario: &mut Scenario,
    doc: &mut toml_edit::DocumentMut,
    map: &SourceMap,
    dir: Option<&Path>,
) -> Result<bool, InputErrors> {
    let mut errors = Vec::new();
    let mut any = false;
    for (id, mesh) in scenario.meshes.iter_mut() {
        let Some(file) = mesh.stiffness.file.take() else {
            continue;
        };
        let field = format!("meshes.{id}.stiffness.file");
        let s = &mut mesh.stiffness;
        if s.sigma.is_some() || s.s_mm.is_some() || s.k_N_m.is_some() {
            errors.push(map.error_at(
                &field,
                "give the table as a file or inline (sigma or s_mm, and k_N_m), not both",
            ));
            continue;
        }
        let Some(dir) = dir else {
            errors.push(map.error_at(
                &field,
                "a table file is read from the scenario file's folder, and this scenario was not read from a file: give sigma (or s_mm) and k_N_m inline",
            ));
            continue;
        };
        let path = match table_path(dir, &file) {
            Ok(p) => p,
            Err(why) => {
                errors.push(map.error_at(&field, why));
                continue;
            }
        };
        // Read once: the numbers inlined and the digest named beside them are of one text.
        let read = pair_table::read_text(&path)
            .and_then(|text| Ok((pair_table::parse(&text)?, sha256_hex(text.as_bytes()))));
        let (table, digest) = match read {
            Ok(r) => r,
            Err(e) => {
                errors.push(table_error(map, &field, &file, &path, e));
                continue;
            }
        };
        write_inline(doc, id, &table, &format!("{file} (sha256 {digest})"));
        match table.unit {
            PositionUnit::Sigma => s.sigma = Some(table.position),
            PositionUnit::Millimetre => s.s_mm = Some(table.position),
        }
        s.k_N_m = Some(table.k_n_m);
        any = true;
    }
    if errors.is_empty() {
        Ok(any)
    } else {
        Err(InputErrors(errors))
    }
}

/// The path of a table file named by a scenario in `dir`: relative, inside `dir` (no `..`), no
/// symbolic link on the way, a regular file. A scenario from someone else must not read
/// whatever file it likes (`/etc/shadow`, `/proc/self/environ`) into an error message or a
/// run's archive.
fn table_path(dir: &Path, file: &str) -> Result<std::path::PathBuf, String> {
    use std::path::Component;
    let rel = Path::new(file);
    if file.is_empty() || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        return Err(format!(
            "`{file}`: a table file is named relative to the scenario's folder, inside it (no absolute path, no `..`)"
        ));
    }
    let mut path = dir.to_path_buf();
    for c in rel.components() {
        path.push(c);
        match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(format!(
                    "`{file}`: {} is a symbolic link; a table file is read only as a plain file in the scenario's folder",
                    path.display()
                ));
            }
            Ok(_) => {}
            Err(e) => return Err(format!("`{file}`: cannot read {}: {e}", path.display())),
        }
    }
    if !path.is_file() {
        return Err(format!("`{file}`: {} is not a file", path.display()));
    }
    Ok(path)
}

/// A problem inside the CSV is reported at its own line and column; one reading it at the
/// `file` field of the scenario.
fn table_error(
    map: &SourceMap,
    field: &str,
    file: &str,
    path: &Path,
    e: pair_table::TableError,
) -> InputError {
    match e.line_col {
        Some(line_col) => InputError {
            origin: path.display().to_string(),
            line_col: Some(line_col),
            field: Some(field.to_string()),
            message: e.message,
        },
        None => map.error_at(field, format!("{file}: {}", e.message)),
    }
}

/// Replace `file` by the table's arrays in the document, with a comment naming the source where
/// the stiffness is a standard table (an inline table cannot hold comments).
fn write_inline(doc: &mut toml_edit::DocumentMut, id: &str, t: &PairTable, source: &str) {
    let Some(item) = doc
        .get_mut("meshes")
        .and_then(|m| m.get_mut(id))
        .and_then(|m| m.get_mut("stiffness"))
    else {
        return;
    };
    // A dotted `stiffness.file = ...` inside [meshes.<id>] takes no comment between its keys.
    let standard = item.as_table().is_some_and(|t| !t.is_dotted());
    let Some(table) = item.as_table_like_mut() else {
        return;
    };
    table.remove("file");
    let array = |v: &[f64]| toml_edit::value(v.iter().copied().collect::<toml_edit::Array>());
    let position = t.unit.header();
    table.insert(position, array(&t.position));
    table.insert(pair_table::K_N_M, array(&t.k_n_m));
    if standard && let Some(mut key) = table.key_mut(position) {
        key.leaf_decor_mut()
            .set_prefix(format!("# pair stiffness from {source}\n"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The three ways TOML can spell the stiffness table all come out valid, with the arrays
    /// in place of `file` (and a comment where TOML allows one).
    #[test]
    fn inlines_into_standard_dotted_and_inline_tables() {
        let t = PairTable {
            unit: PositionUnit::Sigma,
            position: vec![0.0, 1.5],
            k_n_m: vec![3e8, 2.5e8],
        };
        let cases = [
            (
                "[meshes.m1.stiffness]\nmodel = \"table\"\nfile = \"k.csv\"\n",
                true,
            ),
            (
                "[meshes.m1]\nstiffness.model = \"table\"\nstiffness.file = \"k.csv\"\n",
                false,
            ),
            (
                "[meshes.m1]\nstiffness = { model = \"table\", file = \"k.csv\" }\n",
                false,
            ),
        ];
        for (text, comment) in cases {
            let mut doc: toml_edit::DocumentMut = text.parse().unwrap();
            write_inline(&mut doc, "m1", &t, "k.csv (sha256 x)");
            let out = doc.to_string();
            let back: toml::Value = toml::from_str(&out).unwrap_or_else(|e| panic!("{out}\n{e}"));
            let s = &back["meshes"]["m1"]["stiffness"];
            assert_eq!(s.get("file"), None, "{out}");
            assert_eq!(s["model"].as_str(), Some("table"), "{out}");
            let sigma: Vec<f64> = s["sigma"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_float().unwrap())
                .collect();
            assert_eq!(sigma, t.position, "{out}");
            assert_eq!(s["k_N_m"].as_array().unwrap().len(), 2, "{out}");
            assert_eq!(
                out.contains("# pair stiffness from k.csv"),
                comment,
                "{out}"
            );
        }
    }
}
