//! `iil._iil.Env`: an iil env with Gymnasium's calling conventions.

use iil_envs::Env;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    action_to_py, from_json, image_to_py, obs_to_py, py_value, space_dict, spec_dict, to_action,
    to_options,
};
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

/// What the env `id` is under `options`, without building it: the dict of `spec_dict` and
/// `options`, the options the env takes by name (each with its `default` and JSON `schema`).
#[pyfunction]
#[pyo3(signature = (id, options = None))]
pub fn spec<'py>(
    py: Python<'py>,
    id: &str,
    options: Option<&Bound<'py, PyDict>>,
) -> Result<Bound<'py, PyDict>, Error> {
    let options = options.map(to_options).transpose()?.unwrap_or_default();
    let registration = iil_envs::registration(id)?;
    let dict = spec_dict(py, &registration.spec(&options)?).map_err(py_value)?;
    let schema: serde_json::Map<String, serde_json::Value> = registration
        .options()
        .into_iter()
        .map(|o| {
            let entry = serde_json::json!({"default": o.default, "schema": o.schema});
            (o.name, entry)
        })
        .collect();
    let schema = from_json(py, &serde_json::Value::Object(schema).to_string());
    dict.set_item("options", schema.map_err(py_value)?)
        .map_err(py_value)?;
    Ok(dict)
}

/// The registered env ids.
#[pyfunction]
pub fn ids() -> Vec<&'static str> {
    iil_envs::ids().collect()
}

/// The info dict of a step: the env's extra figures.
pub fn info_dict<'py>(
    py: Python<'py>,
    info: &[(&'static str, f64)],
) -> Result<Bound<'py, PyDict>, Error> {
    let dict = PyDict::new(py);
    for (key, value) in info {
        dict.set_item(key, value)
            .map_err(crate::convert::py_value)?;
    }
    Ok(dict)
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

    /// The (width, height) of `render()`'s pictures.
    #[getter]
    fn frame_size(&self) -> (usize, usize) {
        self.inner.frame_size()
    }

    #[getter]
    fn max_episode_steps(&self) -> Option<usize> {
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

    /// Gymnasium's render modes: `["rgb_array"]` if `render()` draws a picture, else empty.
    #[getter]
    fn render_modes(&self) -> Vec<&'static str> {
        self.inner.spec().render_modes.to_vec()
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
        Ok((obs_to_py(py, &obs)?, PyDict::new(py)))
    }

    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> Result<(Bound<'py, PyAny>, f64, bool, bool, Bound<'py, PyDict>), Error> {
        let action = to_action(self.inner.spec(), action)?;
        let step = self.inner.step(&action)?;
        Ok((
            obs_to_py(py, &step.obs)?,
            step.reward,
            step.terminated,
            step.truncated,
            info_dict(py, &step.info)?,
        ))
    }

    /// The env's picture of its current state (uint8, height × width × 3), or None for an env
    /// that draws none.
    fn render<'py>(&mut self, py: Python<'py>) -> Result<Option<Bound<'py, PyAny>>, Error> {
        self.inner
            .render()
            .map(|image| image_to_py(py, &image))
            .transpose()
    }

    /// The privileged physical state (names in `state_names`).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.inner.state())
    }

    /// The expert's action for the current state: an int or a float32 array.
    fn expert<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        action_to_py(py, &self.inner.expert())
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
