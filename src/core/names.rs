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

/// Why `name` is not a valid name, if it is not.
pub fn check(name: &str) -> Result<(), String> {
    let Some(first) = name.chars().next() else {
        return Err("must not be empty".into());
    };
    if name.len() > MAX_NAME_LEN {
        return Err(format!(
            "`{}...` is {} characters long; at most {MAX_NAME_LEN} are allowed",
            name.chars().take(16).collect::<String>(),
            name.len()
        ));
    }
    if !first.is_ascii_alphanumeric() {
        return Err(format!(
            "`{}` must start with a letter or digit",
            name.escape_debug()
        ));
    }
    if let Some(bad) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(format!(
            "`{}` contains `{}`: use only letters, digits, `_` and `-`",
            name.escape_debug(),
            bad.escape_debug()
        ));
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

/// A value for a Slurm script or a shell line: refused if it holds a control character (a
/// newline would start a new command), otherwise single-quoted for the shell.
pub fn shell_quote(value: &str) -> Result<String, String> {
    if let Some(c) = value.chars().find(|c| c.is_control()) {
        return Err(format!(
            "`{}` contains the control character {:?}",
            value.escape_debug(),
            c
        ));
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
