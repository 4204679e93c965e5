//! `dyndiag._dyndiag`: the native module of the `dyndiag` Python package (`python/dyndiag`).
//!
//! A thin layer over the library crates, as the command line is: it reads plants and graphs, designs
//! banks, simulates runs, runs campaigns, synthesises parallel models, and hands the results to
//! Python as plain objects (dicts, lists, floats, strings) or as the JSON documents the command line
//! writes (`results.json`, `dyndiag.paths.v1`, `dyndiag.parallel-model.v1`, …), serialised by the
//! same serde code. The Python package turns them into NumPy arrays and DataFrames.
//!
//! Every error is a Python exception derived from [`DyndiagError`], with the library's message text:
//! a plant or graph file's problems as `file:line:column: error: key: message` lines
//! ([`PlantFileError`], [`GraphFileError`], each with a `diagnostics` list), everything else (a bank
//! that cannot be designed, an option out of range, a run that diverged) as [`DyndiagError`].

#![forbid(unsafe_code)]

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

mod graph;
mod plant;

pyo3::create_exception!(
    dyndiag,
    DyndiagError,
    PyException,
    "Every error of dyndiag: the library's message, as the command line prints it."
);
pyo3::create_exception!(
    dyndiag,
    PlantFileError,
    DyndiagError,
    "A plant file (or text) with problems: one `file:line:column: error: key: message` line per problem; `diagnostics` lists them as dicts (file, line, column, key, message)."
);
pyo3::create_exception!(
    dyndiag,
    GraphFileError,
    DyndiagError,
    "An information graph (TOML or DOT) with problems: one `file:line:column: error: item: message` line per problem; `diagnostics` lists them as dicts (kind, file, line, column, item, message)."
);

/// A [`DyndiagError`] with `message`.
pub(crate) fn error(message: impl std::fmt::Display) -> PyErr {
    DyndiagError::new_err(message.to_string())
}

/// One diagnostic as a dict: `file`, `line`, `column` (None without a location) and `fields`.
fn diagnostic<'py>(
    py: Python<'py>,
    location: Option<&dyndiag_plant::Location>,
    fields: &[(&str, &str)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("file", location.map(|l| l.file.as_str()))?;
    d.set_item("line", location.map(|l| l.line))?;
    d.set_item("column", location.map(|l| l.column))?;
    for (k, v) in fields {
        d.set_item(*k, *v)?;
    }
    Ok(d)
}

/// A file error of class `E` with the diagnostics' text as its message and the list as its
/// `diagnostics` attribute.
fn file_error<E: pyo3::PyTypeInfo>(py: Python<'_>, text: String, items: Vec<Bound<'_, PyDict>>) -> PyErr {
    let built = (|| -> PyResult<PyErr> {
        let value = py.get_type::<E>().call1((text.clone(),))?;
        value.setattr("diagnostics", PyList::new(py, items)?)?;
        Ok(PyErr::from_value(value))
    })();
    built.unwrap_or_else(|e| e)
}

/// The problems of a plant file as a [`PlantFileError`].
pub(crate) fn plant_file_error(py: Python<'_>, d: &dyndiag_plant::Diagnostics) -> PyErr {
    let items = d
        .iter()
        .map(|x| {
            diagnostic(
                py,
                x.location.as_ref(),
                &[("key", &x.key), ("message", &x.message)],
            )
        })
        .collect::<PyResult<Vec<_>>>();
    match items {
        Ok(items) => file_error::<PlantFileError>(py, d.to_string(), items),
        Err(e) => e,
    }
}

/// `SelfLoop` as `self-loop`: a diagnostic's kind as Python sees it.
fn kebab(camel: &str) -> String {
    let mut out = String::new();
    for (i, c) in camel.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('-');
        }
        out.extend(c.to_lowercase());
    }
    out
}

/// The problems of a graph file as a [`GraphFileError`].
pub(crate) fn graph_file_error(py: Python<'_>, d: &dyndiag_graph::Diagnostics) -> PyErr {
    let items = d
        .iter()
        .map(|x| {
            let kind = kebab(&format!("{:?}", x.kind));
            diagnostic(
                py,
                x.location.as_ref(),
                &[("kind", &kind), ("item", &x.item), ("message", &x.message)],
            )
        })
        .collect::<PyResult<Vec<_>>>();
    match items {
        Ok(items) => file_error::<GraphFileError>(py, d.to_string(), items),
        Err(e) => e,
    }
}

/// A value serialised as the command line writes it (serde_json), for `json.loads` on the Python side.
pub(crate) fn to_json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(error)
}

/// The native module.
#[pymodule]
fn _dyndiag(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DyndiagError", py.get_type::<DyndiagError>())?;
    m.add("PlantFileError", py.get_type::<PlantFileError>())?;
    m.add("GraphFileError", py.get_type::<GraphFileError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<plant::Plant>()?;
    m.add_class::<graph::Graph>()?;
    m.add_class::<graph::Model>()?;
    Ok(())
}
