//! Python values to the core's argument types. Only the conversion lives here: what the values may be
//! is `deepsea_core::io::env`'s to check. A value of the wrong Python type raises ConfigError naming the
//! argument (not pyo3's TypeError), as every other bad argument does.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};

use deepsea_core::io::env::LooseTable;

use crate::ConfigError;

fn wrong(name: &str, value: &Bound<'_, PyAny>, what: &str) -> PyErr {
    let shown = value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    ConfigError::new_err(format!("<env kwargs>: {name} = {shown}: must be {what}"))
}

/// An integer (Python int or numpy integer; not a bool, not a float).
pub fn int_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<i64> {
    if value.is_instance_of::<PyBool>() || value.is_instance_of::<PyFloat>() {
        return Err(wrong(name, value, "an integer"));
    }
    if !value.is_instance_of::<PyInt>() && !value.hasattr("__index__")? {
        return Err(wrong(name, value, "an integer"));
    }
    value.extract::<i64>().map_err(|_| wrong(name, value, "a 64-bit integer (-2^63 to 2^63 - 1)"))
}

/// A number (int or float, numpy ones too; not a bool).
pub fn float_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    if value.is_instance_of::<PyBool>() || value.is_instance_of::<PyString>() {
        return Err(wrong(name, value, "a number"));
    }
    value.extract::<f64>().map_err(|_| wrong(name, value, "a number"))
}

/// A string, or an os.PathLike (a path file).
pub fn str_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(s.to_string());
    }
    if value.hasattr("__fspath__")? {
        if let Ok(s) = value.call_method0("__fspath__")?.extract::<String>() {
            return Ok(s);
        }
    }
    Err(wrong(name, value, "a string (a name) or a path"))
}

/// A table argument (a dict of names to numbers, strings, booleans, lists and dicts) as the core's loose
/// table; what its names and values may be is the core's to check.
pub fn table_arg(name: &str, value: &Bound<'_, PyAny>) -> PyResult<LooseTable> {
    pythonize::depythonize::<LooseTable>(value).map_err(|e| {
        wrong(name, value, &format!("a dict of names to numbers, strings, booleans, lists and dicts ({e})"))
    })
}

/// The `randomize` argument: a bool (the env config's ranges on or off), or a dict of ranges replacing them
/// (which turns it on).
pub fn randomize_arg(value: &Bound<'_, PyAny>) -> PyResult<(bool, Option<LooseTable>)> {
    if value.is_instance_of::<PyBool>() {
        return Ok((value.extract()?, None));
    }
    pythonize::depythonize::<LooseTable>(value)
        .map(|ranges| (true, Some(ranges)))
        .map_err(|e| wrong("randomize", value, &format!("True, False or a dict of ranges by name ({e})")))
}
