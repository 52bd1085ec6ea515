//! The `set=` argument of `mbd.load` / `mbd.loads` / `Model.with_set`: a dict
//! `{"bodies[crank].mass": 2.0}`, a list of `"PATH=VALUE"` strings or of `(path, value)`
//! pairs, or one `"PATH=VALUE"` string; the paths of `mbd_model::overrides`.

use crate::errors::argument_error;
use mbd_model::Override;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// One override from a path and a Python number.
fn from_pair(py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<Override> {
    let v: f64 = value.extract().map_err(|_| {
        argument_error(
            py,
            format!("override `{path}`: the value {value} is not a number"),
        )
    })?;
    if !v.is_finite() {
        return Err(argument_error(
            py,
            format!("override `{path}`: the value must be finite, not {v}"),
        ));
    }
    Override::new(path.trim(), v).map_err(|m| argument_error(py, m))
}

/// One override from a `"PATH=VALUE"` string.
fn from_text(py: Python<'_>, text: &str) -> PyResult<Override> {
    text.parse::<Override>().map_err(|m| argument_error(py, m))
}

/// The overrides of a `set=` argument (module docs); `None` is none.
pub fn extract(py: Python<'_>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Override>> {
    let Some(set) = set else {
        return Ok(Vec::new());
    };
    if set.is_none() {
        return Ok(Vec::new());
    }
    if let Ok(text) = set.cast::<PyString>() {
        return Ok(vec![from_text(py, &text.to_cow()?)?]);
    }
    if let Ok(dict) = set.cast::<PyDict>() {
        let mut out = Vec::with_capacity(dict.len());
        for (k, v) in dict.iter() {
            let path: String = k
                .extract()
                .map_err(|_| argument_error(py, format!("override path {k} is not a string")))?;
            out.push(from_pair(py, &path, &v)?);
        }
        return Ok(out);
    }
    let items = set.try_iter().map_err(|_| {
        argument_error(
            py,
            format!(
                "set= takes a dict {{path: value}}, a list of \"PATH=VALUE\" strings or \
                 (path, value) pairs, not {}",
                set.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ),
        )
    })?;
    let mut out = Vec::new();
    for item in items {
        let item = item?;
        if let Ok(text) = item.cast::<PyString>() {
            out.push(from_text(py, &text.to_cow()?)?);
        } else if let Ok((path, value)) = item.extract::<(String, Bound<'_, PyAny>)>() {
            out.push(from_pair(py, &path, &value)?);
        } else {
            return Err(argument_error(
                py,
                format!("override {item}: expected \"PATH=VALUE\" or a (path, value) pair"),
            ));
        }
    }
    Ok(out)
}
