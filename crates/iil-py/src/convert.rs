//! The one place where Python values become env values and back: observations and images to
//! numpy arrays, actions from ints, numpy arrays or sequences, spaces to dicts, option dicts
//! and JSON-compatible dicts to `serde_json` values.

use iil_envs::{Action, EnvSpec, Image, Observation, Options, Space};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::error::Error;

/// A Python exception raised while converting, as a value error with its message.
pub fn py_value(e: PyErr) -> Error {
    Error::Value(e.to_string())
}

/// A JSON-compatible Python value (dicts, lists, numbers, strings, None) as JSON, through
/// the standard `json` module, so every rule of Python's JSON applies.
pub fn to_json(value: &Bound<'_, PyAny>) -> Result<serde_json::Value, Error> {
    let json = value
        .py()
        .import("json")
        .and_then(|m| m.call_method1("dumps", (value,)));
    let text: String = json.and_then(|s| s.extract()).map_err(py_value)?;
    serde_json::from_str(&text).map_err(|e| Error::Value(format!("{text}: {e}")))
}

/// JSON text as the Python value `json.loads` makes of it.
pub fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A Python dict of options as the JSON object the envs take.
pub fn to_options(dict: &Bound<'_, PyDict>) -> Result<Options, Error> {
    match to_json(dict.as_any())? {
        serde_json::Value::Object(map) => Ok(map),
        other => Err(Error::Value(format!("options must be a dict, got {other}"))),
    }
}

/// An image as a `height × width × 3` uint8 array.
pub fn image_to_py<'py>(py: Python<'py>, image: &Image) -> Result<Bound<'py, PyAny>, Error> {
    PyArray1::from_slice(py, &image.rgb)
        .reshape([image.height, image.width, 3])
        .map(Bound::into_any)
        .map_err(py_value)
}

/// An observation as a float32 vector or a uint8 image array.
pub fn obs_to_py<'py>(py: Python<'py>, obs: &Observation) -> Result<Bound<'py, PyAny>, Error> {
    match obs {
        Observation::Vector(v) => Ok(PyArray1::from_slice(py, v).into_any()),
        Observation::Image(image) => image_to_py(py, image),
    }
}

/// An action as an int or a float32 array.
pub fn action_to_py<'py>(py: Python<'py>, action: &Action) -> PyResult<Bound<'py, PyAny>> {
    match action {
        Action::Discrete(i) => Ok(i.into_pyobject(py)?.into_any()),
        Action::Continuous(a) => Ok(PyArray1::from_slice(py, a).into_any()),
    }
}

/// An action of `spec`'s action space from an int (a numpy integer too), a float32 or
/// float64 array or a sequence of floats. The env checks its range.
pub fn to_action(spec: &EnvSpec, value: &Bound<'_, PyAny>) -> Result<Action, Error> {
    let unreadable = || {
        Error::Value(format!(
            "{}: action {value} is not in the action space {}",
            spec.id, spec.action_space
        ))
    };
    match spec.action_space {
        Space::Discrete { .. } => value
            .extract::<usize>()
            .map(Action::Discrete)
            .map_err(|_| unreadable()),
        _ => continuous(value)
            .ok_or_else(unreadable)
            .map(Action::Continuous),
    }
}

/// The values of a 1-d float32 / float64 array (without a round trip through Python floats)
/// or of a sequence of numbers.
pub fn continuous(value: &Bound<'_, PyAny>) -> Option<Vec<f32>> {
    if let Ok(a) = value.extract::<PyReadonlyArray1<'_, f32>>() {
        return Some(a.as_array().to_vec());
    }
    if let Ok(a) = value.extract::<PyReadonlyArray1<'_, f64>>() {
        return Some(a.as_array().iter().map(|&x| x as f32).collect());
    }
    value.extract::<Vec<f32>>().ok()
}

/// The values of a 1-d array of `n` integers (any integer dtype) or a sequence of ints.
pub fn indices(value: &Bound<'_, PyAny>, n: usize) -> Option<Vec<usize>> {
    let all = |v: Vec<i64>| v.into_iter().map(|i| usize::try_from(i).ok()).collect();
    let values: Option<Vec<usize>> = if let Ok(a) = value.extract::<PyReadonlyArray1<'_, i64>>() {
        all(a.as_array().to_vec())
    } else if let Ok(a) = value.extract::<PyReadonlyArray1<'_, i32>>() {
        all(a.as_array().iter().map(|&i| i64::from(i)).collect())
    } else {
        value.extract::<Vec<usize>>().ok()
    };
    values.filter(|v| v.len() == n)
}

/// The shape of a batch of `n` observations of `space`.
pub fn batch_shape(space: &Space, n: usize) -> Vec<usize> {
    match space {
        Space::Image { height, width } => vec![n, *height, *width, 3],
        _ => vec![n, space.flat_dim()],
    }
}

/// A space as a dict: `{"kind": "discrete", "n"}`, `{"kind": "box", "low", "high"}` or
/// `{"kind": "image", "shape"}`.
pub fn space_dict<'py>(py: Python<'py>, space: &Space) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    match space {
        Space::Discrete { n } => {
            dict.set_item("kind", "discrete")?;
            dict.set_item("n", n)?;
        }
        Space::Box { low, high } => {
            dict.set_item("kind", "box")?;
            dict.set_item("low", PyList::new(py, low)?)?;
            dict.set_item("high", PyList::new(py, high)?)?;
        }
        Space::Image { height, width } => {
            dict.set_item("kind", "image")?;
            dict.set_item("shape", (height, width, 3))?;
        }
    }
    Ok(dict)
}

/// A spec as a dict: `id`, `observation_space` and `action_space` (as [`space_dict`]),
/// `max_episode_steps`, `solved_threshold`, `control_dt`, `state_names`, `render_modes`.
pub fn spec_dict<'py>(py: Python<'py>, spec: &EnvSpec) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("id", spec.id)?;
    dict.set_item(
        "observation_space",
        space_dict(py, &spec.observation_space)?,
    )?;
    dict.set_item("action_space", space_dict(py, &spec.action_space)?)?;
    dict.set_item("max_episode_steps", spec.max_episode_steps)?;
    dict.set_item("solved_threshold", spec.solved_threshold)?;
    dict.set_item("control_dt", spec.control_dt)?;
    dict.set_item("state_names", spec.state_names.clone())?;
    dict.set_item("render_modes", spec.render_modes.to_vec())?;
    Ok(dict)
}
