//! Names are data, not code: one validator for every id and name that ends up in a dotted
//! `--set` path, a column name, an entity path, a file name or a Slurm script (gear, shaft and
//! mesh ids, campaign and axis names, run ids).
//!
//! The character set is conservative on purpose: ASCII letters, digits, `_` and `-`, starting
//! with a letter or digit, at most [`MAX_NAME_LEN`] characters. That excludes `.` (a `--set`
//! path separator), `/` and `\` (paths), `*` (the `--set` wildcard), whitespace, quotes and
//! control characters (shell scripts), and an empty name.

/// Longest accepted name.
pub const MAX_NAME_LEN: usize = 64;

/// Why a name is not a valid name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NameError {
    #[error("must not be empty")]
    Empty,
    #[error("`{start}...` is {len} characters long; at most {MAX_NAME_LEN} are allowed")]
    TooLong { start: String, len: usize },
    #[error("`{}` must start with a letter or digit", .0.escape_debug())]
    BadStart(String),
    #[error("`{}` contains `{}`: use only letters, digits, `_` and `-`", name.escape_debug(), bad.escape_debug())]
    BadCharacter { name: String, bad: char },
}

/// Why `name` is not a valid name, if it is not.
pub fn check(name: &str) -> Result<(), NameError> {
    let Some(first) = name.chars().next() else {
        return Err(NameError::Empty);
    };
    if name.len() > MAX_NAME_LEN {
        return Err(NameError::TooLong {
            start: name.chars().take(16).collect(),
            len: name.len(),
        });
    }
    if !first.is_ascii_alphanumeric() {
        return Err(NameError::BadStart(name.to_string()));
    }
    if let Some(bad) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(NameError::BadCharacter {
            name: name.to_string(),
            bad,
        });
    }
    Ok(())
}

/// Is `id` a run id as geardyn makes them (`r` and at least one digit)? Ids read back from an
/// archive are checked before they become part of a path.
pub fn is_run_id(id: &str) -> bool {
    id.len() > 1
        && id.len() <= MAX_NAME_LEN
        && id.starts_with('r')
        && id[1..].bytes().all(|b| b.is_ascii_digit())
}

/// A value that holds a control character (a newline would start a new shell command).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{}` contains the control character {ch:?}", value.escape_debug())]
pub struct ControlCharacter {
    pub value: String,
    pub ch: char,
}

/// A value for a Slurm script or a shell line: refused if it holds a control character,
/// otherwise single-quoted for the shell.
pub fn shell_quote(value: &str) -> Result<String, ControlCharacter> {
    if let Some(ch) = value.chars().find(|c| c.is_control()) {
        return Err(ControlCharacter {
            value: value.to_string(),
            ch,
        });
    }
    Ok(format!("'{}'", value.replace('\'', "'\\''")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        for ok in ["g1", "m_1", "sun-1", "fig5", "2stage", "rho_stage1_um"] {
            assert_eq!(check(ok), Ok(()), "{ok}");
        }
        for bad in [
            "", "a.b", "a/b", "*", "../x", "a b", "_x", "-x", "a\nb", "é", "a'b",
        ] {
            assert!(check(bad).is_err(), "{bad:?} accepted");
        }
        assert!(check(&"x".repeat(65)).is_err());
    }

    #[test]
    fn run_ids() {
        assert!(is_run_id("r00042"));
        for bad in ["r", "x001", "r/../../x", "r00 1", "r-1"] {
            assert!(!is_run_id(bad), "{bad}");
        }
    }

    #[test]
    fn shell_values() {
        assert_eq!(shell_quote("a b").unwrap(), "'a b'");
        assert_eq!(shell_quote("it's").unwrap(), "'it'\\''s'");
        assert!(shell_quote("x\nrm -rf /").is_err());
    }
}
