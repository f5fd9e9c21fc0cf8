//! `iil._iil.Env`: an iil env with Gymnasium's calling conventions.

use iil_envs::{Action, Env, Observation, Options, Space};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::error::Error;

/// An environment: `reset(seed, options) -> (obs, info)`, `step(action) -> (obs, reward,
/// terminated, truncated, info)`.
#[pyclass(name = "Env", module = "iil._iil")]
pub struct PyEnv {
    inner: Box<dyn Env>,
}

/// Builds the env `id`; `options` is a JSON-compatible dict of the env's options.
#[pyfunction]
#[pyo3(signature = (id, options = None))]
pub fn make(id: &str, options: Option<&Bound<'_, PyDict>>) -> Result<PyEnv, Error> {
    let options = options.map(to_options).transpose()?.unwrap_or_default();
    Ok(PyEnv {
        inner: iil_envs::make(id, &options)?,
    })
}

/// The registered env ids.
#[pyfunction]
pub fn ids() -> Vec<&'static str> {
    iil_envs::ids().collect()
}

#[pymethods]
impl PyEnv {
    /// The env id, e.g. "CartPole-v0".
    #[getter]
    fn id(&self) -> &'static str {
        self.inner.spec().id
    }

    /// The observation space as a dict: {"kind": "discrete"|"box"|"image", ...}.
    #[getter]
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_dict(py, &self.inner.spec().observation_space)
    }

    /// The action space as a dict: {"kind": "discrete"|"box", ...}.
    #[getter]
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_dict(py, &self.inner.spec().action_space)
    }

    #[getter]
    fn max_episode_steps(&self) -> usize {
        self.inner.spec().max_episode_steps
    }

    #[getter]
    fn solved_threshold(&self) -> f64 {
        self.inner.spec().solved_threshold
    }

    #[getter]
    fn control_dt(&self) -> f64 {
        self.inner.spec().control_dt
    }

    /// Names of the components of `state()`.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.inner.spec().state_names.clone()
    }

    #[pyo3(signature = (seed = None, options = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> Result<(Bound<'py, PyAny>, Bound<'py, PyDict>), Error> {
        let options = options.map(to_options).transpose()?;
        let obs = self.inner.reset(seed, options.as_ref())?;
        Ok((obs_to_py(py, obs)?, PyDict::new(py)))
    }

    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> Result<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>), Error> {
        let action = self.to_action(action)?;
        let step = self.inner.step(&action)?;
        let info = PyDict::new(py);
        for (key, value) in &step.info {
            info.set_item(key, value).map_err(py_value)?;
        }
        Ok((
            obs_to_py(py, step.obs)?,
            step.reward,
            step.terminated,
            step.truncated,
            info,
        ))
    }

    /// The privileged physical state (names in `state_names`).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.inner.state())
    }

    /// The expert's action for the current state: an int or a float32 array.
    fn expert<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        action_to_py(py, self.inner.expert())
    }

    /// A snapshot of the whole env (PRNG included).
    fn clone(&self) -> PyEnv {
        PyEnv {
            inner: self.inner.clone(),
        }
    }

    fn __repr__(&self) -> String {
        format!("<iil Env {}>", self.inner.spec().id)
    }
}

impl PyEnv {
    /// An action of this env's action space from an int or a sequence of floats.
    fn to_action(&self, value: &Bound<'_, PyAny>) -> Result<Action, Error> {
        let spec = self.inner.spec();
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
            _ => value
                .extract::<Vec<f32>>()
                .map(Action::Continuous)
                .map_err(|_| unreadable()),
        }
    }
}

fn py_value(e: PyErr) -> Error {
    Error::Value(e.to_string())
}

/// A Python dict of options as the JSON object the envs take.
fn to_options(dict: &Bound<'_, PyDict>) -> Result<Options, Error> {
    let json = dict
        .py()
        .import("json")
        .and_then(|m| m.call_method1("dumps", (dict,)));
    let text: String = json.and_then(|s| s.extract()).map_err(py_value)?;
    serde_json::from_str(&text).map_err(|e| Error::Value(format!("options: {e}")))
}

fn obs_to_py(py: Python<'_>, obs: Observation) -> Result<Bound<'_, PyAny>, Error> {
    match obs {
        Observation::Vector(v) => Ok(PyArray1::from_vec(py, v).into_any()),
        Observation::Image(image) => PyArray1::from_vec(py, image.rgb)
            .reshape([image.height, image.width, 3])
            .map(Bound::into_any)
            .map_err(py_value),
    }
}

fn action_to_py(py: Python<'_>, action: Action) -> PyResult<Bound<'_, PyAny>> {
    match action {
        Action::Discrete(i) => Ok(i.into_pyobject(py)?.into_any()),
        Action::Continuous(a) => Ok(PyArray1::from_vec(py, a).into_any()),
    }
}

fn space_dict<'py>(py: Python<'py>, space: &Space) -> PyResult<Bound<'py, PyDict>> {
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
