//! Integer arguments of the Python API.
//!
//! Every `int` parameter is read through one of the extractors below (pyo3's `from_py_with`),
//! so a negative or oversized value (`-1`, `2**64`, `2**100`) is an `InvalidConfigError` that
//! names the argument and its range, never a builtin `OverflowError`. A value of the wrong type
//! (a float, a string) stays Python's `TypeError`, which pyo3 prefixes with the argument's name.
//! The semantic bounds (`max_steps >= 1`, `MAX_PRM_K`, …) live with the settings they bound, in
//! the core crates; these extractors only guard the conversion.

use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;

use crate::errors::silp_err;

/// Maps an `OverflowError` from reading the integer argument `name` onto an
/// `InvalidConfigError` naming it and its range; other errors pass through.
fn named_overflow(e: PyErr, obj: &Bound<'_, PyAny>, name: &str, max: u64) -> PyErr {
    if !e.is_instance_of::<PyOverflowError>(obj.py()) {
        return e;
    }
    let shown: String = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    let shown = match shown.char_indices().nth(24) {
        Some((cut, _)) => format!("{}… ({} digits)", &shown[..cut], shown.len()),
        None => shown,
    };
    silp_err(
        "InvalidConfigError",
        format!("invalid setting {name} = {shown}: must be an integer in 0..={max}"),
    )
}

fn read_u64(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<u64> {
    obj.extract::<u64>()
        .map_err(|e| named_overflow(e, obj, name, u64::MAX))
}

/// Defines `pub fn $fn(obj) -> PyResult<$ty>` reading the argument `$name`.
macro_rules! int_arg {
    ($($fn:ident: $ty:ty = $name:literal;)*) => {$(
        #[doc = concat!("The `", $name, "` argument as `", stringify!($ty), "`.")]
        pub fn $fn(obj: &Bound<'_, PyAny>) -> PyResult<$ty> {
            obj.extract::<$ty>()
                .map_err(|e| named_overflow(e, obj, $name, <$ty>::MAX as u64))
        }
    )*};
}

int_arg! {
    seed: u64 = "seed";
    index: u64 = "index";
    env_index: usize = "index";
    max_steps: u32 = "max_steps";
    recovery_tries: u32 = "recovery_tries";
    num_envs: usize = "num_envs";
    episodes: u64 = "episodes";
    samples: usize = "samples";
    k: usize = "k";
    finish_max_actions: usize = "finish_max_actions";
}

/// The optional `seed` argument (`None` keeps the env's stream).
pub fn opt_seed(obj: &Bound<'_, PyAny>) -> PyResult<Option<u64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        seed(obj).map(Some)
    }
}

/// The optional `max_steps` setting of `EnvConfig` (`None`: the default).
pub fn opt_max_steps(obj: &Bound<'_, PyAny>) -> PyResult<Option<u32>> {
    if obj.is_none() {
        Ok(None)
    } else {
        max_steps(obj).map(Some)
    }
}

/// The optional `recovery_tries` setting of `EnvConfig` (`None`: the default).
pub fn opt_recovery_tries(obj: &Bound<'_, PyAny>) -> PyResult<Option<u32>> {
    if obj.is_none() {
        Ok(None)
    } else {
        recovery_tries(obj).map(Some)
    }
}

/// A sequence of integers named `name` (`seeds[3]` in messages).
fn int_list(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<u64>> {
    let mut out = Vec::new();
    for (i, item) in obj.try_iter()?.enumerate() {
        out.push(read_u64(&item?, &format!("{name}[{i}]"))?);
    }
    Ok(out)
}

/// The `seeds` argument of `VecEnv.reset_seeds`.
pub fn seeds(obj: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
    int_list(obj, "seeds")
}

/// The optional `draws` argument of `record_mcap`.
pub fn opt_draws(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<u64>>> {
    if obj.is_none() {
        Ok(None)
    } else {
        int_list(obj, "draws").map(Some)
    }
}
