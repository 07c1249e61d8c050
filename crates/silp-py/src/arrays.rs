//! Array arguments: float64 arrays of a required shape, with named errors otherwise.

use numpy::{PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::{shape_err, silp_err};

/// Reads `obj` as a contiguous float64 array, converting other real dtypes (float, integer,
/// bool) and sequences of them with `numpy.ascontiguousarray`. Anything else (complex,
/// strings, dates, objects) raises `ShapeError`: nothing is silently cast.
pub fn as_f64<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.is_c_contiguous() {
            return Ok(a.readonly());
        }
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let raw = np
        .call_method1("asarray", (obj,))
        .map_err(|e| silp_err("ShapeError", format!("{what} must be a float64 array: {e}")))?;
    let dtype = raw.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
        return Err(silp_err(
            "ShapeError",
            format!("{what} must hold real numbers, got dtype {}", dtype.str()?),
        ));
    }
    let converted = np
        .call_method1("ascontiguousarray", (raw, np.getattr("float64")?))
        .map_err(|e| silp_err("ShapeError", format!("{what} must be a float64 array: {e}")))?;
    let arr = converted
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| silp_err("ShapeError", format!("{what} must be a float64 array")))?;
    Ok(arr.readonly())
}

/// Checks the trailing dimension and returns (rows, flat slice). `batched` says whether
/// a leading batch axis was present.
pub fn rows<'a>(
    a: &'a PyReadonlyArrayDyn<'_, f64>,
    what: &str,
    width: usize,
) -> PyResult<(usize, bool, &'a [f64])> {
    let shape = a.shape();
    let (n, batched) = match shape {
        [w] if *w == width => (1, false),
        [n, w] if *w == width => (*n, true),
        _ => {
            return Err(shape_err(
                what,
                &format!("({width},) or (N, {width})"),
                shape,
            ))
        }
    };
    let s = a
        .as_slice()
        .map_err(|e| silp_err("ShapeError", format!("{what}: {e}")))?;
    Ok((n, batched, s))
}

/// Raises `NonFiniteError` naming the first NaN/inf entry.
pub fn check_finite(what: &str, s: &[f64], width: usize) -> PyResult<()> {
    if let Some(i) = s.iter().position(|v| !v.is_finite()) {
        return Err(silp_err(
            "NonFiniteError",
            format!(
                "{what}[{}, {}] is not finite ({})",
                i / width,
                i % width,
                s[i]
            ),
        ));
    }
    Ok(())
}
