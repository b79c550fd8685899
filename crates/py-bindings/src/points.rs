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

/// What a numpy masked array means for one input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Masked {
    /// Masked values are unknown (NaN): heights.
    Unknown,
    /// Masked values are refused (coordinates have no "unknown").
    Refused,
}

/// The numpy dtype kind of `obj` (an array's, or what `numpy.asarray` makes of a list), or
/// `None` when it is not array-like.
fn dtype_kind(obj: &Bound<'_, PyAny>) -> Option<String> {
    let dtype = match obj.getattr("dtype") {
        Ok(d) => d,
        Err(_) => {
            let np = obj.py().import("numpy").ok()?;
            np.call_method1("asarray", (obj,))
                .ok()?
                .getattr("dtype")
                .ok()?
        }
    };
    dtype.getattr("kind").ok()?.extract().ok()
}

/// Checks an array-like input before it is converted to float64, and returns what to convert:
/// complex, boolean, datetime and timedelta arrays are refused (numpy would silently turn
/// them into real parts, 0/1 and day counts); a numpy masked array becomes its data with the
/// masked values NaN ([`Masked::Unknown`]) or is refused when any value is masked
/// ([`Masked::Refused`]), instead of being silently unmasked.
pub fn checked_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    masked: Masked,
) -> PyResult<Bound<'py, PyAny>> {
    let what = match dtype_kind(obj).as_deref() {
        Some("c") => Some("complex numbers (numpy would drop the imaginary part)"),
        Some("b") => Some("booleans (numpy would read them as 0 and 1)"),
        Some("M") => Some("datetimes (numpy would read them as counts of time units)"),
        Some("m") => Some("timedeltas (numpy would read them as counts of time units)"),
        _ => None,
    };
    if let Some(what) = what {
        return Err(value_err(format!(
            "{name} must be real numbers, got an array of {what}"
        )));
    }
    let py = obj.py();
    let ma = py.import("numpy.ma")?;
    if !ma.call_method1("isMaskedArray", (obj,))?.is_truthy()? {
        return Ok(obj.clone());
    }
    let mask = ma.call_method1("getmaskarray", (obj,))?;
    let n_masked: usize = mask.call_method0("sum")?.extract()?;
    match masked {
        Masked::Unknown => {
            let as_float = obj.call_method1("astype", ("float64",))?;
            as_float.call_method1("filled", (f64::NAN,))
        }
        Masked::Refused if n_masked > 0 => Err(value_err(format!(
            "{name} is a masked array with {n_masked} masked value(s); expected every value given \
             (drop the masked rows, or pass the data with .filled(...))"
        ))),
        Masked::Refused => ma.call_method1("getdata", (obj,)),
    }
}

/// Reads an array-like of shape `(N, D)` or `(D,)` of numbers (any dtype numpy can convert to
/// float64, any memory order) into owned rows. The copy means later changes to the caller's
/// array, from any thread, cannot affect a computation in progress.
pub fn extract_points<const D: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Points<D>> {
    let checked = checked_array(obj, name, Masked::Refused)?;
    let obj = &checked;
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

/// Reads three numbers (weights, scales) from any sequence or array of three numbers.
pub fn extract_triple(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let p = extract_points::<3>(obj, name).map_err(|_| {
        value_err(format!(
            "{name} must be three numbers (a tuple, list or array), got {}",
            obj.repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "an unprintable object".into())
        ))
    })?;
    match p.rows.as_slice() {
        [row] if p.single => Ok(*row),
        _ => Err(value_err(format!(
            "{name} must be three numbers, got an array of {} rows of three",
            p.rows.len()
        ))),
    }
}
