//! Positions in a TOML text: turn byte spans and dotted field paths into line:column, so every
//! error names where to look.

use super::InputError;
use super::InputErrors;
use serde::de::DeserializeOwned;

/// 1-based line and column of a byte offset, given the offsets where lines start.
fn line_col(line_starts: &[usize], offset: usize) -> (usize, usize) {
    let line = line_starts.partition_point(|&s| s <= offset);
    let start = line_starts[line.saturating_sub(1)];
    (line.max(1), offset.saturating_sub(start) + 1)
}

/// A parsed TOML text that can locate dotted paths.
#[derive(Debug, Clone)]
pub struct SourceMap {
    origin: String,
    line_starts: Vec<usize>,
    doc: toml_edit::Document<String>,
}

impl SourceMap {
    pub fn new(text: &str, origin: &str) -> Result<Self, InputError> {
        let line_starts: Vec<usize> = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        let doc = toml_edit::Document::parse(text.to_string()).map_err(|e| InputError {
            origin: origin.to_string(),
            line_col: e.span().map(|s| line_col(&line_starts, s.start)),
            field: None,
            message: e.message().trim().to_string(),
        })?;
        Ok(Self {
            origin: origin.to_string(),
            line_starts,
            doc,
        })
    }

    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// An editable copy of the parsed document.
    pub fn document_mut(&self) -> toml_edit::DocumentMut {
        self.doc.clone().into_mut()
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        line_col(&self.line_starts, offset)
    }

    /// Position of a dotted path: the value if present, otherwise the nearest enclosing table
    /// that exists (a defaulted field is reported at its table). `axis.2` addresses the third
    /// table of an array of tables.
    pub fn locate(&self, path: &str) -> Option<(usize, usize)> {
        let mut table: &dyn toml_edit::TableLike = self.doc.as_table();
        let mut best = None;
        let mut keys = path.split('.').peekable();
        while let Some(key) = keys.next() {
            let Some((k, item)) = table.get_key_value(key) else {
                break;
            };
            if let Some(span) = item.span().or_else(|| k.span()) {
                best = Some(self.line_col(span.start));
            }
            if let Some(array) = item.as_array_of_tables() {
                let Some(t) = keys
                    .next()
                    .and_then(|i| i.parse::<usize>().ok())
                    .and_then(|i| array.get(i))
                else {
                    break;
                };
                if let Some(span) = t.span() {
                    best = Some(self.line_col(span.start));
                }
                table = t;
                continue;
            }
            match item.as_table_like() {
                Some(t) => table = t,
                None => break,
            }
        }
        best
    }

    /// An error at a dotted path.
    pub fn error_at(&self, path: &str, message: impl Into<String>) -> InputError {
        InputError {
            origin: self.origin.clone(),
            line_col: self.locate(path),
            field: Some(path.to_string()),
            message: message.into(),
        }
    }

    /// Deserialize the mapped text as `T` with serde, turning the error span into a position
    /// and a field path.
    pub fn parse_as<T: DeserializeOwned>(&self) -> Result<T, InputErrors> {
        toml::from_str(self.doc.raw()).map_err(|e| {
            let line_col = e.span().map(|s| self.line_col(s.start));
            let field = e.span().and_then(|s| self.path_at(s.start));
            InputErrors(vec![InputError {
                origin: self.origin.clone(),
                line_col,
                field,
                message: e.message().trim().to_string(),
            }])
        })
    }

    /// Dotted path of the innermost item whose span covers `offset`.
    fn path_at(&self, offset: usize) -> Option<String> {
        fn walk(item: &toml_edit::Item, offset: usize, path: &mut Vec<String>) -> bool {
            let Some(table) = item.as_table_like() else {
                return false;
            };
            for (key, value) in table.iter() {
                let covers = |s: Option<std::ops::Range<usize>>| {
                    s.is_some_and(|s| s.start <= offset && offset < s.end.max(s.start + 1))
                };
                let key_span = table.get_key_value(key).and_then(|(k, _)| k.span());
                path.push(key.to_string());
                if walk(value, offset, path) || covers(value.span()) || covers(key_span) {
                    return true;
                }
                path.pop();
            }
            false
        }
        let mut path = Vec::new();
        walk(self.doc.as_item(), offset, &mut path).then(|| path.join("."))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[a]\nx = 1\n\n[[axis]]\nname = \"p\"\n[[axis]]\nname = \"q\"\nkeys = []\n";

    #[test]
    fn locates_values_tables_and_array_entries() {
        let m = SourceMap::new(TEXT, "t.toml").unwrap();
        assert_eq!(m.locate("a.x"), Some((2, 5)));
        // A missing field is reported at its table.
        assert_eq!(m.locate("a.y"), Some((1, 1)));
        assert_eq!(m.locate("axis.1.keys"), Some((8, 8)));
        assert_eq!(m.locate("axis.7.keys").map(|p| p.0), Some(4));
        assert_eq!(m.locate("nothing"), None);
    }

    #[test]
    fn syntax_errors_have_positions() {
        let e = SourceMap::new("[a]\nx = = 1\n", "t.toml").unwrap_err();
        assert_eq!(e.line_col.map(|p| p.0), Some(2), "{e}");
    }

    #[test]
    fn type_errors_name_the_field() {
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct T {
            a: A,
        }
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct A {
            x: String,
        }
        let m = SourceMap::new("[a]\nx = 1\n", "t.toml").unwrap();
        let e = m.parse_as::<T>().unwrap_err();
        assert_eq!(e.0[0].field.as_deref(), Some("a.x"), "{e}");
        assert_eq!(e.0[0].line_col, Some((2, 5)));
    }
}
