//! Scenario names, which become file names: a safe character set, so that every output path
//! stays inside its output folder.

use crate::error::SimError;

/// The longest name accepted (file names end up `<name>__<controller>__<mode>.mcap`).
pub const MAX_NAME_LEN: usize = 100;

/// Checks that `name` is a safe file-name part: not empty, at most [`MAX_NAME_LEN`]
/// characters of `A-Z a-z 0-9 . _ -`, and no `..`.
///
/// # Errors
/// [`SimError::InvalidScenario`] on `name`, naming the offending character and its position.
pub fn validate_name(name: &str) -> Result<(), SimError> {
    let bad = |reason: String| Err(SimError::invalid("name", &reason));
    if name.is_empty() {
        return bad("must not be empty (it names the output files)".to_owned());
    }
    if let Some((i, c)) =
        name.char_indices().find(|(_, c)| !(c.is_ascii_alphanumeric() || "._-".contains(*c)))
    {
        return bad(format!(
            "character {c:?} at position {} is not allowed: a name may only use A-Z a-z 0-9 . _ - (it names the output files)",
            name[..i].chars().count() + 1
        ));
    }
    if name.contains("..") {
        return bad(format!("`{name}` contains `..`: a name may not point outside the output folder"));
    }
    let n = name.chars().count();
    if n > MAX_NAME_LEN {
        return bad(format!("{n} characters, at most {MAX_NAME_LEN} allowed"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safe_names_pass_and_others_say_why() {
        for ok in ["paper-case1", "a", "run_2.v3", "A-Z.0"] {
            assert!(validate_name(ok).is_ok(), "{ok}");
        }
        let why = |n: &str| validate_name(n).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(why("").contains("must not be empty"));
        assert!(why("../../escaped/x").contains("'/' at position 3"), "{}", why("../../escaped/x"));
        assert!(why("/etc/x").contains("'/' at position 1"));
        assert!(why("a\\b").contains("'\\\\' at position 2"), "{}", why("a\\b"));
        assert!(why("..").contains("contains `..`"));
        assert!(why("a b").contains("' ' at position 2"));
        assert!(why("é").contains("'é' at position 1"));
        assert!(why("nul\0").contains("position 4"));
        assert!(why(&"x".repeat(101)).contains("at most 100"));
        assert!(why("a/b").starts_with("invalid scenario field `name`"));
    }
}
