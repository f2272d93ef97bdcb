//! Positions in a TOML text: turn byte spans and dotted field paths into line:column, so every
//! error names where to look.

use super::InputError;
use super::InputErrors;
use serde::de::DeserializeOwned;

/// A parsed TOML text that can locate dotted paths.
pub struct SourceMap {
    origin: String,
    line_starts: Vec<usize>,
    doc: toml_edit::Document<String>,
}

impl SourceMap {
    pub fn new(text: &str, origin: &str) -> Result<Self, InputError> {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        let mut map = Self {
            origin: origin.to_string(),
            line_starts,
            doc: toml_edit::Document::parse(String::new()).expect("empty document parses"),
        };
        map.doc = toml_edit::Document::parse(text.to_string()).map_err(|e| InputError {
            origin: origin.to_string(),
            line_col: e.span().map(|s| map.line_col(s.start)),
            field: None,
            message: e.message().trim().to_string(),
        })?;
        Ok(map)
    }

    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line.saturating_sub(1)];
        (line.max(1), offset - start + 1)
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
