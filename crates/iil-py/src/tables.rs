//! A log's tables ([`iil_teach::log::Tables`]) as Python values, ready for pandas: a numeric
//! or boolean column as one numpy array (no Python object per value), any other column as an
//! object array of the values `json.loads` would have given (gaps as NaN, as pandas fills a
//! missing key), which pandas then types as it types a frame of decoded records.

use std::collections::HashMap;

use iil_teach::log::columns::{Cell, CellReader, Cells, Column};
use iil_teach::log::{Table, Topic};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyModule, PyString};

use crate::convert::from_json;

/// `{topic: {column: values}}`, the columns in order of first appearance; each column is
/// converted and freed in turn, so the log's values are not held twice over.
pub fn tables_to_py(py: Python<'_>, tables: Vec<(Topic, Table)>) -> PyResult<Bound<'_, PyDict>> {
    let _paused = GcPaused::new(py)?;
    let dict = PyDict::new(py);
    for (topic, table) in tables {
        let columns = PyDict::new(py);
        for (name, column) in table.columns {
            columns.set_item(name, column_to_py(py, column)?)?;
            // The column is freed: its memory can hold the next one's Python objects.
            crate::return_freed_memory();
        }
        dict.set_item(topic.name(), columns)?;
    }
    Ok(dict)
}

/// Python's cyclic garbage collector, paused while the values are built: the millions of new
/// lists of a long log would set it off again and again (a third of the time) to find no
/// cycle, as the values hold none. Resumed on drop if it was running.
struct GcPaused<'py> {
    gc: Bound<'py, PyModule>,
    was_enabled: bool,
}

impl<'py> GcPaused<'py> {
    fn new(py: Python<'py>) -> PyResult<Self> {
        let gc = py.import("gc")?;
        let was_enabled = gc.call_method0("isenabled")?.extract()?;
        gc.call_method0("disable")?;
        Ok(GcPaused { gc, was_enabled })
    }
}

impl Drop for GcPaused<'_> {
    fn drop(&mut self) {
        if self.was_enabled {
            // Enabling the collector cannot fail; were it to, the log is still read.
            let _ = self.gc.call_method0("enable");
        }
    }
}

fn column_to_py(py: Python<'_>, column: Column) -> PyResult<Bound<'_, PyAny>> {
    Ok(match column {
        Column::Int(values) => PyArray1::from_vec(py, values).into_any(),
        Column::Float(values) => PyArray1::from_vec(py, values).into_any(),
        Column::Bool(values) => PyArray1::from_vec(py, values).into_any(),
        Column::Cells(cells) => cells_to_py(py, &cells)?.into_any(),
    })
}

/// The values of `cells` as an object array (which pandas types as it types a list: a column
/// of strings becomes strings).
fn cells_to_py<'py>(py: Python<'py>, cells: &Cells) -> PyResult<Bound<'py, PyArray1<Py<PyAny>>>> {
    let mut objects = Objects {
        py,
        gap: PyFloat::new(py, f64::NAN).into_any(),
        strings: HashMap::new(),
    };
    let mut reader = cells.reader();
    let mut values = Vec::with_capacity(cells.len());
    while let Some(cell) = reader.next() {
        values.push(objects.value(cell, &mut reader)?.unbind());
    }
    Ok(PyArray1::from_vec(py, values))
}

/// Makes the Python objects of cells, sharing what can be shared.
struct Objects<'py> {
    py: Python<'py>,
    /// NaN, the value of every gap.
    gap: Bound<'py, PyAny>,
    /// Each distinct string of a stream (by where the stream keeps it) as one object: the
    /// rows of a column mostly repeat a few (a run's name, a phase).
    strings: HashMap<*const u8, Bound<'py, PyAny>>,
}

impl<'py> Objects<'py> {
    /// The object of `cell`, read from `reader` (a list's items follow it there).
    fn value(
        &mut self,
        cell: Cell<'_>,
        reader: &mut CellReader<'_>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = self.py;
        Ok(match cell {
            Cell::Missing => self.gap.clone(),
            Cell::Null => py.None().into_bound(py),
            Cell::Bool(b) => PyBool::new(py, b).to_owned().into_any(),
            Cell::Int(i) => i.into_pyobject(py)?.into_any(),
            Cell::Float(f) => PyFloat::new(py, f).into_any(),
            Cell::Str(s) => self
                .strings
                .entry(s.as_ptr())
                .or_insert_with(|| PyString::new(py, s).into_any())
                .clone(),
            Cell::List(n) => {
                // Built straight from the items (no vector per list: a long log has millions
                // of lists); the first error, if any, is kept and raised after.
                let items = reader.items();
                let mut failed = None;
                let values = (0..n).map(|_| {
                    let item = items.next().expect("a list's items follow it");
                    self.value(item, items).unwrap_or_else(|e| {
                        failed.get_or_insert(e);
                        py.None().into_bound(py)
                    })
                });
                let list = PyList::new(py, values)?;
                if let Some(e) = failed {
                    return Err(e);
                }
                list.into_any()
            }
            Cell::Json(value) => from_json(py, &value.to_string())?,
            Cell::Image(image) => PyArray1::from_slice(py, &image.pixels)
                .reshape(image.shape.as_slice())?
                .into_any(),
        })
    }
}
