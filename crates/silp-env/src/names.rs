//! Parsing the names of the env's settings (action mode, scenario, workspace exit, collision
//! handling) the same way: trimmed, case-insensitive, `_` read as `-`.

use crate::error::{EnvError, Result};

/// The first of `all` that `matches` the normalised `given`, else an
/// [`EnvError::UnknownName`] for the setting `what` that lists `valid`.
pub(crate) fn parse_name<T: Copy>(
    given: &str,
    all: &[T],
    matches: impl Fn(T, &str) -> bool,
    what: &'static str,
    valid: &'static str,
) -> Result<T> {
    let key = given.trim().to_ascii_lowercase().replace('_', "-");
    all.iter()
        .copied()
        .find(|&k| matches(k, &key))
        .ok_or_else(|| EnvError::UnknownName {
            what,
            given: given.to_string(),
            valid,
        })
}
