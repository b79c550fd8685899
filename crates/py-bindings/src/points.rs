//! Extraction of point arrays from Python objects.

use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::value_err;

/// Points given by the user: the array as `(N, dim)` rows, and whether it was a single point
/// (a 1-D array of length `dim`), so results can be returned in the same form.
pub struct Points<const D: usize> {
    pub rows: Vec<[f64; D]>,
    pub single: bool,
}

/// Reads an array-like of shape `(N, D)` or `(D,)` of numbers (any dtype numpy can convert to
/// float64, any memory order) into owned rows. The copy means later changes to the caller's
/// array, from any thread, cannot affect a computation in progress.
/// Refuses complex arrays: numpy would cast them to float by dropping the imaginary part.
pub fn reject_complex(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<()> {
    if let Ok(kind) = obj
        .getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract::<String>())
        && kind == "c"
    {
        return Err(value_err(format!(
            "{name} must be real numbers, got a complex array"
        )));
    }
    Ok(())
}

pub fn extract_points<const D: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Points<D>> {
    reject_complex(obj, name)?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        value_err(format!(
            "{name} must be an array of numbers of shape (N, {D}) or ({D},), got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "an unknown type".into())
        ))
    })?;
    let shape = arr.shape().to_vec();
    let view = arr.as_array();
    let (single, n) = match shape.as_slice() {
        [d] if *d == D => (true, 1),
        [n, d] if *d == D => (false, *n),
        _ => {
            return Err(value_err(format!(
                "{name} must have shape (N, {D}) or ({D},), got {shape:?}"
            )));
        }
    };
    let mut rows = Vec::with_capacity(n);
    if single {
        let mut r = [0.0; D];
        for (k, v) in view.iter().enumerate() {
            r[k] = *v;
        }
        rows.push(r);
    } else {
        for row in view.outer_iter() {
            let mut r = [0.0; D];
            for (k, v) in row.iter().enumerate() {
                r[k] = *v;
            }
            rows.push(r);
        }
    }
    Ok(Points { rows, single })
}

/// Reads one point `(x, y)` from any sequence of two numbers.
pub fn extract_xy(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 2]> {
    let p = extract_points::<2>(obj, name)?;
    if p.rows.len() != 1 {
        return Err(value_err(format!(
            "{name} must be one point (x, y), got {} points",
            p.rows.len()
        )));
    }
    let [x, y] = p.rows[0];
    if !(x.is_finite() && y.is_finite()) {
        return Err(value_err(format!("{name} must be finite, got ({x}, {y})")));
    }
    Ok([x, y])
}
