//! `iil._iil.VecEnv`: N copies of one env stepped in Rust in one call, with Gymnasium's
//! vector conventions (batched numpy arrays, next-step autoreset).

use iil_envs::{Action, Env, EnvSpec, Observation, Space};
use numpy::{Element, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{
    batch_shape, continuous, indices, py_value, space_dict, to_action, to_options,
};
use crate::error::Error;

/// `num_envs` envs of one id. `step(actions)` steps them all; an env whose episode ended at
/// the previous step is reset instead, with reward 0 and both flags false (Gymnasium's
/// `AutoresetMode.NEXT_STEP`, the default of its `SyncVectorEnv`).
#[pyclass(name = "VecEnv", module = "iil._iil")]
pub struct PyVecEnv {
    envs: Vec<Box<dyn Env>>,
    /// The env's episode ended at the last step: the next step resets it.
    autoreset: Vec<bool>,
}

/// Builds `num_envs` envs `id` with the same options.
#[pyfunction]
#[pyo3(signature = (id, num_envs, options = None))]
pub fn make_vec(
    id: &str,
    num_envs: usize,
    options: Option<&Bound<'_, PyDict>>,
) -> Result<PyVecEnv, Error> {
    if num_envs == 0 {
        return Err(Error::Value(format!("{id}: num_envs must be >= 1, got 0")));
    }
    let options = options.map(to_options).transpose()?.unwrap_or_default();
    let envs = (0..num_envs)
        .map(|_| iil_envs::make(id, &options))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PyVecEnv {
        autoreset: vec![false; num_envs],
        envs,
    })
}

/// The results of one batched call, gathered without the GIL.
struct Batch {
    obs: BatchObs,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    info: Vec<Vec<(&'static str, f64)>>,
}

/// The observations of a batch, flat, row by row.
enum BatchObs {
    Vector(Vec<f32>),
    Image(Vec<u8>),
}

impl BatchObs {
    fn new(space: &Space, n: usize) -> Self {
        match space {
            Space::Image { .. } => BatchObs::Image(Vec::with_capacity(n * space.flat_dim())),
            _ => BatchObs::Vector(Vec::with_capacity(n * space.flat_dim())),
        }
    }

    fn push(&mut self, obs: &Observation, id: &str) -> Result<(), Error> {
        match (self, obs) {
            (BatchObs::Vector(all), Observation::Vector(v)) => all.extend_from_slice(v),
            (BatchObs::Image(all), Observation::Image(image)) => all.extend_from_slice(&image.rgb),
            _ => {
                return Err(Error::Value(format!(
                    "{id}: an observation does not belong to the observation space"
                )));
            }
        }
        Ok(())
    }

    fn to_py<'py>(&self, py: Python<'py>, shape: &[usize]) -> Bound<'py, PyAny> {
        match self {
            BatchObs::Vector(v) => array(py, shape, v),
            BatchObs::Image(v) => array(py, shape, v),
        }
    }
}

/// A new numpy array of `shape` holding a copy of `data` (row-major).
fn array<'py, T: Element + Copy>(
    py: Python<'py>,
    shape: &[usize],
    data: &[T],
) -> Bound<'py, PyAny> {
    // SAFETY: the array is new, C-contiguous, of exactly `data.len()` elements (the callers'
    // shapes are batch_shape of the env's space), and no other reference to it exists while
    // its memory is filled.
    unsafe {
        let a = PyArrayDyn::<T>::new(py, shape, false);
        a.as_slice_mut()
            .expect("a new array is contiguous")
            .copy_from_slice(data);
        a.into_any()
    }
}

impl PyVecEnv {
    fn spec(&self) -> &EnvSpec {
        self.envs[0].spec()
    }

    /// The actions of every env from a batch, each checked against the action space before
    /// any env steps (a bad one leaves every env as it was).
    fn actions(&self, value: &Bound<'_, PyAny>) -> Result<Vec<Action>, Error> {
        let actions = self.read_actions(value)?;
        let spec = self.spec();
        for action in &actions {
            spec.action_space.check_action(spec.id, action)?;
        }
        Ok(actions)
    }

    /// The actions of every env from a batch: an integer array (Discrete) or a 2-d float
    /// array / sequence of rows (Box).
    fn read_actions(&self, value: &Bound<'_, PyAny>) -> Result<Vec<Action>, Error> {
        let spec = self.spec();
        let n = self.envs.len();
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

    fn batch_to_py<'py>(&self, py: Python<'py>, batch: Batch) -> Result<Bound<'py, PyAny>, Error> {
        let shape = batch_shape(&self.spec().observation_space, self.envs.len());
        let obs = batch.obs.to_py(py, &shape);
        let n = [self.envs.len()];
        let info = vector_info(py, &batch.info)?;
        (
            obs,
            array(py, &n, &batch.rewards),
            array(py, &n, &batch.terminated),
            array(py, &n, &batch.truncated),
            info,
        )
            .into_pyobject(py)
            .map(Bound::into_any)
            .map_err(py_value)
    }
}

/// Gymnasium's vector info: for each key some env reported, an array of its values and a
/// boolean mask `_key` of the envs that reported it.
fn vector_info<'py>(
    py: Python<'py>,
    info: &[Vec<(&'static str, f64)>],
) -> Result<Bound<'py, PyDict>, Error> {
    let dict = PyDict::new(py);
    let n = [info.len()];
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
        dict.set_item(key, array(py, &n, &values))
            .and_then(|()| dict.set_item(format!("_{key}"), array(py, &n, &mask)))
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
        self.envs.len()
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
    fn max_episode_steps(&self) -> usize {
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
        let seeds = seeds(seed, self.envs.len())?;
        let options = options.map(to_options).transpose()?;
        let space = self.spec().observation_space.clone();
        let id = self.spec().id;
        let envs = &mut self.envs;
        let obs = py.detach(|| {
            let mut obs = BatchObs::new(&space, envs.len());
            for (env, seed) in envs.iter_mut().zip(seeds) {
                obs.push(&env.reset(seed, options.as_ref())?, id)?;
            }
            Ok::<_, Error>(obs)
        })?;
        self.autoreset.fill(false);
        let shape = batch_shape(&space, self.envs.len());
        Ok((obs.to_py(py, &shape), PyDict::new(py)))
    }

    /// Steps every env with its action (an env whose episode ended is reset instead):
    /// `(obs, rewards, terminated, truncated, info)` as numpy arrays of the batch.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyAny>, Error> {
        let actions = self.actions(actions)?;
        let n = self.envs.len();
        let space = self.spec().observation_space.clone();
        let id = self.spec().id;
        let (envs, autoreset) = (&mut self.envs, &mut self.autoreset);
        let batch = py.detach(|| {
            let mut batch = Batch {
                obs: BatchObs::new(&space, n),
                rewards: vec![0.0; n],
                terminated: vec![false; n],
                truncated: vec![false; n],
                info: vec![Vec::new(); n],
            };
            for (i, (env, action)) in envs.iter_mut().zip(&actions).enumerate() {
                if autoreset[i] {
                    batch.obs.push(&env.reset(None, None)?, id)?;
                    autoreset[i] = false;
                    continue;
                }
                let step = env.step(action)?;
                batch.obs.push(&step.obs, id)?;
                batch.rewards[i] = step.reward;
                batch.terminated[i] = step.terminated;
                batch.truncated[i] = step.truncated;
                autoreset[i] = step.done();
                batch.info[i] = step.info;
            }
            Ok::<_, Error>(batch)
        })?;
        self.batch_to_py(py, batch)
    }

    /// Each env's picture of its current state (None for envs that draw none).
    fn render<'py>(&mut self, py: Python<'py>) -> Result<Option<Vec<Bound<'py, PyAny>>>, Error> {
        let images: Vec<_> = self.envs.iter_mut().map(|e| e.render()).collect();
        images
            .into_iter()
            .map(|i| {
                i.map(|image| crate::convert::image_to_py(py, &image))
                    .transpose()
            })
            .collect::<Result<Option<Vec<_>>, _>>()
    }

    fn __repr__(&self) -> String {
        format!("<iil VecEnv {} × {}>", self.envs.len(), self.spec().id)
    }
}
