//! `iil._iil.VecEnv`: N copies of one env stepped in Rust in one call, with Gymnasium's
//! vector conventions (batched numpy arrays, next-step autoreset).

use iil_envs::{Action, EnvSpec, ObsRows, Space, StepRows, VecEnv};
use numpy::{Element, PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    batch_shape, continuous, indices, py_value, space_dict, to_action, to_options,
};
use crate::error::Error;

/// `num_envs` envs of one id, stepped by [`iil_envs::VecEnv`] (the cart-poles in one rapier
/// world). `step(actions)` steps them all; an env whose episode ended at the previous step is
/// reset instead, with reward 0 and both flags false (Gymnasium's `AutoresetMode.NEXT_STEP`,
/// the default of its `SyncVectorEnv`). Results are written straight into new numpy arrays.
#[pyclass(name = "VecEnv", module = "iil._iil")]
pub struct PyVecEnv {
    inner: Box<dyn VecEnv>,
    /// Scratch: each env's info of the last step.
    info: Vec<Vec<(&'static str, f64)>>,
}

/// Builds `num_envs` envs `id` with the same options.
#[pyfunction]
#[pyo3(signature = (id, num_envs, options = None))]
pub fn make_vec(
    id: &str,
    num_envs: usize,
    options: Option<&Bound<'_, PyDict>>,
) -> Result<PyVecEnv, Error> {
    let options = options.map(to_options).transpose()?.unwrap_or_default();
    Ok(PyVecEnv {
        inner: iil_envs::make_vec(id, num_envs, &options)?,
        info: vec![Vec::new(); num_envs],
    })
}

/// A new numpy batch of observations of `space` for `n` envs, and its rows to write.
fn obs_batch<'py>(py: Python<'py>, space: &Space, n: usize) -> ObsBatch<'py> {
    let shape = batch_shape(space, n);
    match space {
        Space::Image { .. } => ObsBatch::Image(PyArrayDyn::zeros(py, shape, false)),
        _ => ObsBatch::Vector(PyArrayDyn::zeros(py, shape, false)),
    }
}

/// A batch of observations as a numpy array: float32 vectors or uint8 images.
enum ObsBatch<'py> {
    Vector(Bound<'py, PyArrayDyn<f32>>),
    Image(Bound<'py, PyArrayDyn<u8>>),
}

impl<'py> ObsBatch<'py> {
    /// The array's memory as rows for the envs to write.
    ///
    /// # Safety
    /// No other reference to the array's memory may exist while the rows live (the array is
    /// new and not yet handed to Python).
    unsafe fn rows(&self) -> ObsRows<'_> {
        // SAFETY: new C-contiguous arrays, borrowed only here (the caller's contract).
        unsafe {
            match self {
                ObsBatch::Vector(a) => {
                    ObsRows::Vector(a.as_slice_mut().expect("a new array is contiguous"))
                }
                ObsBatch::Image(a) => {
                    ObsRows::Image(a.as_slice_mut().expect("a new array is contiguous"))
                }
            }
        }
    }

    fn into_any(self) -> Bound<'py, PyAny> {
        match self {
            ObsBatch::Vector(a) => a.into_any(),
            ObsBatch::Image(a) => a.into_any(),
        }
    }
}

/// A new 1-d numpy array of `n` zeros, for a batch's rewards or flags.
fn column<T: Element>(py: Python<'_>, n: usize) -> Bound<'_, PyArray1<T>> {
    PyArray1::zeros(py, n, false)
}

/// A new 1-d numpy array holding a copy of `data`.
fn array<'py, T: Element + Copy>(py: Python<'py>, data: &[T]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, data).into_any()
}

impl PyVecEnv {
    fn spec(&self) -> &EnvSpec {
        self.inner.spec()
    }

    /// The actions of every env from a batch: an integer array (Discrete) or a 2-d float
    /// array / sequence of rows (Box).
    fn read_actions(&self, value: &Bound<'_, PyAny>) -> Result<Vec<Action>, Error> {
        let spec = self.spec();
        let n = self.inner.num_envs();
        let bad = || {
            Error::Value(format!(
                "{}: actions {value} are not {n} actions of the action space {}",
                spec.id, spec.action_space
            ))
        };
        if let Space::Discrete { .. } = spec.action_space {
            return indices(value, n)
                .map(|v| v.into_iter().map(Action::Discrete).collect())
                .ok_or_else(bad);
        }
        let dim = spec.action_space.flat_dim();
        if let Some(flat) = value
            .call_method1("reshape", (-1,))
            .ok()
            .and_then(|flat| continuous(&flat))
            .filter(|flat| flat.len() == n * dim)
        {
            return Ok(flat
                .chunks(dim)
                .map(|row| Action::Continuous(row.to_vec()))
                .collect());
        }
        let rows: Vec<Bound<'_, PyAny>> = value.extract().map_err(|_| bad())?;
        if rows.len() != n {
            return Err(bad());
        }
        rows.iter().map(|row| to_action(spec, row)).collect()
    }
}

/// Gymnasium's vector info: for each key some env reported, an array of its values and a
/// boolean mask `_key` of the envs that reported it.
fn vector_info<'py>(
    py: Python<'py>,
    info: &[Vec<(&'static str, f64)>],
) -> Result<Bound<'py, PyDict>, Error> {
    let dict = PyDict::new(py);
    let mut keys: Vec<&'static str> = info.iter().flatten().map(|(k, _)| *k).collect();
    keys.sort_unstable();
    keys.dedup();
    for key in keys {
        let mut values = vec![0.0f64; info.len()];
        let mut mask = vec![false; info.len()];
        for (i, env_info) in info.iter().enumerate() {
            if let Some(&(_, v)) = env_info.iter().find(|(k, _)| *k == key) {
                (values[i], mask[i]) = (v, true);
            }
        }
        dict.set_item(key, array(py, &values))
            .and_then(|()| dict.set_item(format!("_{key}"), array(py, &mask)))
            .map_err(py_value)?;
    }
    Ok(dict)
}

/// Per-env seeds from None, an int (`seed + i`, as Gymnasium) or a sequence of ints / None.
fn seeds(value: Option<&Bound<'_, PyAny>>, n: usize) -> Result<Vec<Option<u64>>, Error> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(vec![None; n]);
    };
    if let Ok(seed) = value.extract::<u64>() {
        return Ok((0..n as u64).map(|i| Some(seed + i)).collect());
    }
    let list: Vec<Option<u64>> = value.extract().map_err(|_| {
        Error::Value(format!(
            "seed {value} is not None, an int >= 0 or a list of {n} of them"
        ))
    })?;
    if list.len() != n {
        return Err(Error::Value(format!(
            "{} seeds for {n} envs; give one per env",
            list.len()
        )));
    }
    Ok(list)
}

#[pymethods]
impl PyVecEnv {
    /// The env id.
    #[getter]
    fn id(&self) -> &'static str {
        self.spec().id
    }

    /// The number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    /// One env's observation space, as `Env.observation_space`.
    #[getter]
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_dict(py, &self.spec().observation_space)
    }

    /// One env's action space, as `Env.action_space`.
    #[getter]
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        space_dict(py, &self.spec().action_space)
    }

    #[getter]
    fn max_episode_steps(&self) -> Option<usize> {
        self.spec().max_episode_steps
    }

    /// Resets every env: `(obs batch, {})`.
    #[pyo3(signature = (seed = None, options = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> Result<(Bound<'py, PyAny>, Bound<'py, PyDict>), Error> {
        let seeds = seeds(seed, self.inner.num_envs())?;
        let options = options.map(to_options).transpose()?;
        let obs = obs_batch(py, &self.spec().observation_space, self.inner.num_envs());
        // SAFETY: the array is new; only these rows reach its memory until it is returned.
        let rows = unsafe { obs.rows() };
        let inner = &mut self.inner;
        py.detach(|| inner.reset(&seeds, options.as_ref(), rows))?;
        Ok((obs.into_any(), PyDict::new(py)))
    }

    /// Steps every env with its action (an env whose episode ended is reset instead):
    /// `(obs, rewards, terminated, truncated, info)` as numpy arrays of the batch.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyAny>, Error> {
        let actions = self.read_actions(actions)?;
        let n = self.inner.num_envs();
        let obs = obs_batch(py, &self.spec().observation_space, n);
        let (rewards, terminated, truncated) = (
            column::<f64>(py, n),
            column::<bool>(py, n),
            column::<bool>(py, n),
        );
        // SAFETY: the arrays are new; only these slices reach their memory until they are
        // returned.
        let out = unsafe {
            StepRows {
                obs: obs.rows(),
                rewards: rewards.as_slice_mut().expect("a new array is contiguous"),
                terminated: terminated
                    .as_slice_mut()
                    .expect("a new array is contiguous"),
                truncated: truncated.as_slice_mut().expect("a new array is contiguous"),
                info: &mut self.info,
            }
        };
        let inner = &mut self.inner;
        py.detach(|| inner.step(&actions, out))?;
        let info = vector_info(py, &self.info)?;
        (obs.into_any(), rewards, terminated, truncated, info)
            .into_pyobject(py)
            .map(Bound::into_any)
            .map_err(py_value)
    }

    /// Each env's picture of its current state (None for envs that draw none).
    fn render<'py>(&mut self, py: Python<'py>) -> Result<Option<Vec<Bound<'py, PyAny>>>, Error> {
        self.inner
            .render()
            .into_iter()
            .map(|i| {
                i.map(|image| crate::convert::image_to_py(py, &image))
                    .transpose()
            })
            .collect::<Result<Option<Vec<_>>, _>>()
    }

    fn __repr__(&self) -> String {
        format!(
            "<iil VecEnv {} × {}>",
            self.inner.num_envs(),
            self.spec().id
        )
    }
}
