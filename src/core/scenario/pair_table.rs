//! The pair-stiffness CSV file (`stiffness.file`): the one owner of its format, reader and
//! writer.
//!
//! ```text
//! # comment lines start with '#'
//! sigma,k_N_m
//! 0.0,2.95e8
//! 0.05,3.10e8
//! ```
//!
//! One position column, `sigma` (base pitches from the start of contact A) or `s_mm` (mm along
//! the line of action from A), and one stiffness column `k_N_m` (one tooth pair, N/m), in
//! either order; positions ascend strictly. The scenario loader reads the file once and writes
//! its numbers inline into the resolved scenario, so every output holds the table it ran with
//! and an archived run needs no CSV beside it.

use std::path::Path;

/// Header of the sigma position column.
pub const SIGMA: &str = "sigma";
/// Header of the millimetre position column.
pub const S_MM: &str = "s_mm";
/// Header of the stiffness column.
pub const K_N_M: &str = "k_N_m";
/// Most rows a table may have: every node is a breakpoint of the stepping (CONTACT.md section
/// 4), and the inline copy must fit the scenario size limit.
pub const MAX_ROWS: usize = 10_000;

/// Where along the path the table's nodes are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PositionUnit {
    /// Base pitches from the start of contact.
    Sigma,
    /// Millimetres along the line of action from the start of contact.
    Millimetre,
}

impl PositionUnit {
    pub fn header(self) -> &'static str {
        match self {
            PositionUnit::Sigma => SIGMA,
            PositionUnit::Millimetre => S_MM,
        }
    }
}

/// A pair-stiffness table as read from or written to CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct PairTable {
    pub unit: PositionUnit,
    pub position: Vec<f64>,
    pub k_n_m: Vec<f64>,
}

/// A problem in the file, at its 1-based line and column when known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct TableError {
    pub line_col: Option<(usize, usize)>,
    pub message: String,
}

impl TableError {
    fn at(line_col: Option<(usize, usize)>, message: impl Into<String>) -> Self {
        Self {
            line_col,
            message: message.into(),
        }
    }
}

/// The 1-based line and column of field `i` of a record in `text` (the column counted in
/// characters to the field's first non-blank; quoted fields holding commas are not expected in
/// a numeric table, and only shift the column).
fn field_position(text: &str, r: &csv::StringRecord, i: usize) -> Option<(usize, usize)> {
    let p = r.position()?;
    let line = text.get(p.byte() as usize..)?.lines().next().unwrap_or("");
    let mut start = 0;
    for (n, field) in line.split(',').enumerate() {
        if n == i {
            let blank = field.len() - field.trim_start().len();
            let col = line[..start + blank].chars().count() + 1;
            return Some((p.line() as usize, col));
        }
        start += field.len() + 1;
    }
    Some((p.line() as usize, 1))
}

/// Which column holds what, from the header.
fn columns(
    text: &str,
    header: &csv::StringRecord,
) -> Result<(PositionUnit, usize, usize), TableError> {
    let at = |i| field_position(text, header, i);
    let mut unit = None;
    let mut k = None;
    for (i, name) in header.iter().enumerate() {
        match name {
            SIGMA | S_MM => {
                let u = if name == SIGMA {
                    PositionUnit::Sigma
                } else {
                    PositionUnit::Millimetre
                };
                if unit.replace((u, i)).is_some() {
                    return Err(TableError::at(
                        at(i),
                        format!(
                            "a second position column `{name}`: give `{SIGMA}` or `{S_MM}`, not both"
                        ),
                    ));
                }
            }
            K_N_M => {
                if k.replace(i).is_some() {
                    return Err(TableError::at(at(i), format!("column `{K_N_M}` twice")));
                }
            }
            other => {
                return Err(TableError::at(
                    at(i),
                    format!(
                        "unknown column {}: expected `{SIGMA}` or `{S_MM}`, and `{K_N_M}`",
                        quoted_name(other)
                    ),
                ));
            }
        }
    }
    let missing = |what: &str| {
        TableError::at(
            header.position().map(|p| (p.line() as usize, 1)),
            format!(
                "the header names no {what} column (expected `{SIGMA}` or `{S_MM}`, and `{K_N_M}`)"
            ),
        )
    };
    let (unit, p) = unit.ok_or_else(|| missing("position"))?;
    let k = k.ok_or_else(|| missing(&format!("`{K_N_M}`")))?;
    Ok((unit, p, k))
}

/// Most characters of a file's own text a message quotes.
const MAX_QUOTED: usize = 32;

/// A header name as a message may quote it: a short name of letters, digits and `_` as it is
/// (a typo the user can see), anything else described, not echoed (a scenario naming some
/// other file must not make geardyn print that file into a terminal or a log).
fn quoted_name(name: &str) -> String {
    let plain = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if plain && name.len() <= MAX_QUOTED {
        format!("`{name}`")
    } else {
        format!(
            "of {} characters that is no column name",
            name.chars().count()
        )
    }
}

fn number(text: &str, r: &csv::StringRecord, i: usize, name: &str) -> Result<f64, TableError> {
    let field = r.get(i).unwrap_or("");
    let at = field_position(text, r, i);
    let v: f64 = field
        .parse()
        .map_err(|_| TableError::at(at, format!("{name}: `{field}` is not a number")))?;
    if !v.is_finite() {
        return Err(TableError::at(at, format!("{name}: {field} is not finite")));
    }
    Ok(v)
}

/// Parse a table from CSV text (header first; `#` comment lines and blank lines skipped;
/// spaces around fields allowed).
pub fn parse(text: &str) -> Result<PairTable, TableError> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| csv_error(&e))?.clone();
    let (unit, p, k) = columns(text, &header)?;
    let mut table = PairTable {
        unit,
        position: Vec::new(),
        k_n_m: Vec::new(),
    };
    for record in reader.records() {
        let r = record.map_err(|e| csv_error(&e))?;
        if table.position.len() == MAX_ROWS {
            return Err(TableError::at(
                field_position(text, &r, 0),
                format!("more than {MAX_ROWS} rows"),
            ));
        }
        let x = number(text, &r, p, unit.header())?;
        if let Some(&last) = table.position.last()
            && x <= last
        {
            return Err(TableError::at(
                field_position(text, &r, p),
                format!(
                    "{}: positions must ascend strictly: {last} then {x}",
                    unit.header()
                ),
            ));
        }
        table.position.push(x);
        table.k_n_m.push(number(text, &r, k, K_N_M)?);
    }
    if table.position.len() < 2 {
        return Err(TableError::at(None, "needs at least 2 rows"));
    }
    Ok(table)
}

fn csv_error(e: &csv::Error) -> TableError {
    let line_col = e.position().map(|p| (p.line() as usize, 1));
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => {
            format!("{len} fields where the header has {expected_len}")
        }
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".to_string(),
        _ => e.to_string(),
    };
    TableError::at(line_col, message)
}

/// The table as CSV text, with `comment` lines (each prefixed `# `) above the header. Numbers
/// are written in Rust's shortest round-trip form, so reading the file back gives them exactly.
pub fn to_csv(table: &PairTable, comment: &[String]) -> String {
    let mut out = String::new();
    for line in comment {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out.push_str(&format!("{},{K_N_M}\n", table.unit.header()));
    for (x, k) in table.position.iter().zip(&table.k_n_m) {
        out.push_str(&format!("{x:?},{k:?}\n"));
    }
    out
}

/// A table file's text, refused over the scenario size limit before it is read.
pub fn read_text(path: &Path) -> Result<String, TableError> {
    super::read_input(path, "pair-stiffness table").map_err(|e| {
        TableError::at(
            None,
            e.0.first().map_or(String::new(), |x| x.message.clone()),
        )
    })
}

/// Read and parse a table file.
pub fn read(path: &Path) -> Result<PairTable, TableError> {
    parse(&read_text(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_either_position_column_in_any_order() {
        let t = parse("# PE table\nk_N_m, sigma\n3e8, 0\n\n3.5e8, 0.8\n3e8, 1.6\n").unwrap();
        assert_eq!(t.unit, PositionUnit::Sigma);
        assert_eq!(t.position, vec![0.0, 0.8, 1.6]);
        assert_eq!(t.k_n_m, vec![3e8, 3.5e8, 3e8]);
        let t = parse("s_mm,k_N_m\n0,1e8\n2.5,2e8\n").unwrap();
        assert_eq!(t.unit, PositionUnit::Millimetre);
    }

    #[test]
    fn round_trips_exactly() {
        let t = PairTable {
            unit: PositionUnit::Sigma,
            position: vec![0.0, 0.1 + 0.2, 1.0 / 3.0, 1.635186],
            k_n_m: vec![2.9e8, 3.123456789012345e8, 1e-300, 4.0],
        };
        let text = to_csv(&t, &["pair stiffness of m1".into()]);
        assert_eq!(parse(&text).unwrap(), t);
    }

    #[test]
    fn errors_point_at_line_and_column() {
        let cases = [
            (
                "sigma,k_N_m\n0,1e8\n0.5,abc\n",
                (3, 5),
                "`abc` is not a number",
            ),
            ("sigma,k_N_m\n0,1e8\n0,2e8\n", (3, 1), "ascend strictly"),
            (
                "sigma,k_N_m\n0,1e8\n1,2e8,7\n",
                (3, 1),
                "3 fields where the header has 2",
            ),
            (
                "sigma,k_N_um\n0,1\n1,2\n",
                (1, 7),
                "unknown column `k_N_um`",
            ),
            ("sigma,s_mm,k_N_m\n0,0,1\n", (1, 7), "not both"),
            ("sigma,k_N_m\n0,inf\n1,2\n", (2, 3), "not finite"),
            ("sigma,k_N_m\n0,NaN\n1,2\n", (2, 3), "not finite"),
        ];
        for (text, at, what) in cases {
            let e = parse(text).unwrap_err();
            assert_eq!(e.line_col, Some(at), "{text:?}: {e}");
            assert!(e.message.contains(what), "{text:?}: {e}");
        }
        for (text, what) in [
            ("", "no position column"),
            ("k_N_m\n1\n2\n", "no position column"),
            ("sigma\n1\n2\n", "no `k_N_m` column"),
            ("sigma,k_N_m\n0,1e8\n", "at least 2 rows"),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.message.contains(what), "{text:?}: {e}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 512, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"))), ..Default::default() })]

        /// Any text, valid UTF-8 or not, quoted or ragged, is a table or an error: never a panic.
        #[test]
        fn any_text_is_a_table_or_an_error(bytes in proptest::collection::vec(
            proptest::prop_oneof![
                proptest::sample::select(b",\n\r\"# .e-+0123456789sigmak_N".to_vec()),
                proptest::num::u8::ANY,
            ],
            0..200,
        )) {
            let text = String::from_utf8_lossy(&bytes);
            let with_header = format!("sigma,k_N_m\n{text}");
            for t in [text.as_ref(), with_header.as_str()] {
                if let Ok(table) = parse(t) {
                    proptest::prop_assert!(table.position.windows(2).all(|w| w[0] < w[1]));
                    proptest::prop_assert!(table.k_n_m.iter().all(|k| k.is_finite()));
                }
            }
        }
    }

    #[test]
    fn refuses_more_rows_than_the_limit() {
        let mut text = String::from("sigma,k_N_m\n");
        for i in 0..=MAX_ROWS {
            text.push_str(&format!("{i},1e8\n"));
        }
        let e = parse(&text).unwrap_err();
        assert!(e.message.contains("more than"), "{e}");
        assert_eq!(e.line_col.map(|p| p.0), Some(MAX_ROWS + 2));
    }
}
