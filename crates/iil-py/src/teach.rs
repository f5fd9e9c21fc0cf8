//! Teaching from Python: run configs, sessions (scripted or Python teachers) and experiments,
//! all on iil-teach's one `Session` loop. Results cross as JSON of the Rust records' serde
//! forms, which the `iil.teach` module turns into dataclasses.

use std::ffi::CString;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use iil_teach::contract::RunError;
use iil_teach::log::RunLog;
use iil_teach::records::RunSummary;
use iil_teach::results::ExperimentSummary;
use iil_teach::run_config::{ResolvedRun, RunConfig};
use iil_teach::session::Session;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{from_json, to_json};
use crate::error::Error;
use crate::py_teacher::{Failure, PyTeacher};

/// A run's configuration (iil-teach's `RunConfig`: a TOML file's keys).
#[pyclass(name = "RunConfig", module = "iil._iil", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyRunConfig {
    inner: RunConfig,
}

fn json_text<T: serde::Serialize>(value: &T) -> Result<String, Error> {
    serde_json::to_string(value).map_err(|e| Error::Value(e.to_string()))
}

#[pymethods]
impl PyRunConfig {
    /// The TOML file at `path` (or, if there is none, the shipped config of that name; or the
    /// defaults) with `overrides` replacing its top-level keys.
    #[new]
    #[pyo3(signature = (path = None, overrides = None))]
    fn new(path: Option<PathBuf>, overrides: Option<&Bound<'_, PyDict>>) -> Result<Self, Error> {
        let base = match path {
            Some(path) => RunConfig::load(&path)?,
            None => RunConfig::default(),
        };
        let Some(overrides) = overrides else {
            return Ok(PyRunConfig { inner: base });
        };
        let mut value = serde_json::to_value(&base).map_err(|e| Error::Value(e.to_string()))?;
        if let (Some(map), serde_json::Value::Object(o)) =
            (value.as_object_mut(), to_json(overrides.as_any())?)
        {
            map.extend(o);
        }
        let inner =
            serde_json::from_value(value).map_err(|e| Error::Value(format!("run config: {e}")))?;
        Ok(PyRunConfig { inner })
    }

    /// The config's keys as a dict (the TOML file's form).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &json_text(&self.inner)?)
    }

    /// The run with every default filled in and checked (what the log's config record holds).
    fn resolve<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &json_text(&self.inner.resolve().map_err(Error::from)?)?)
    }

    /// The configs of an experiment over `n` seeds (`seed`, `seed + 1`, ...).
    fn seeds(&self, n: u64) -> Vec<PyRunConfig> {
        self.inner
            .seeds(n)
            .into_iter()
            .map(|inner| PyRunConfig { inner })
            .collect()
    }

    fn __repr__(&self) -> Result<String, Error> {
        Ok(format!("RunConfig({})", json_text(&self.inner)?))
    }
}

/// Where a session's log goes: the run's log file, or nowhere.
type LogOut = Box<dyn Write + Send>;

/// A scripted session, or one taught by `teacher` (a Python callable), logging to a new file
/// (`ResolvedRun::create_log`: never over an existing one) or, without `log`, nowhere. With
/// it, what to tell the user when the log did not go where asked.
fn start(
    config: &RunConfig,
    teacher: Option<Py<PyAny>>,
    log: bool,
    failure: &Failure,
) -> Result<(Session<RunLog<LogOut>>, Option<String>), Error> {
    let mut run = config.resolve()?;
    if !log {
        let path = run.log_path.clone();
        let session = begin(run, Box::new(std::io::sink()), &path, teacher, failure)?;
        return Ok((session, None));
    }
    let new_log = run.create_log().map_err(|e| Error::Io(e.to_string()))?;
    let note = new_log.note();
    let session = new_log
        .start(|file, path| begin(run, Box::new(BufWriter::new(file)), path, teacher, failure))?;
    Ok((session, note))
}

/// The session of `run` logging to `out` (`path` names it), with its scripted teacher or
/// `teacher`.
fn begin(
    run: ResolvedRun,
    out: LogOut,
    path: &Path,
    teacher: Option<Py<PyAny>>,
    failure: &Failure,
) -> Result<Session<RunLog<LogOut>>, Error> {
    Ok(match teacher {
        None => Session::scripted(run, out, path)?,
        Some(callback) => {
            let teacher =
                PyTeacher::new(callback, run.algorithm.name().feedback(), failure.clone());
            Session::with_teacher(run, out, path, |_, _| Ok(Box::new(teacher)))?
        }
    })
}

/// Tells the user, as a Python `UserWarning`, where a log went when its file was taken.
fn warn_of(py: Python<'_>, note: Option<String>) -> PyResult<()> {
    let Some(note) = note else { return Ok(()) };
    let message = CString::new(note).map_err(|e| Error::Value(e.to_string()))?;
    PyErr::warn(py, &py.get_type::<PyUserWarning>(), &message, 1)
}

/// A session and whether its pre-training has run.
struct Running {
    session: Session<RunLog<LogOut>>,
    pretrained: bool,
}

impl Running {
    /// The session, pre-trained (once) so that a taught or test episode may start.
    fn ready(&mut self) -> Result<&mut Session<RunLog<LogOut>>, RunError> {
        if !self.pretrained {
            self.session.pretrain()?;
            self.pretrained = true;
        }
        Ok(&mut self.session)
    }
}

/// One teaching run in progress, phase by phase, without the GIL while Rust works.
#[pyclass(name = "Session", module = "iil._iil")]
pub struct PySession {
    inner: Mutex<Option<Running>>,
    failure: Failure,
}

impl PySession {
    /// Runs `f` on the session without the GIL; a Python teacher's exception is re-raised.
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Running) -> Result<T, RunError> + Send,
    ) -> PyResult<T> {
        let mut guard = self.inner.try_lock().map_err(|_| {
            Error::State(
                "the session is busy: a teacher may not call back into its own session".into(),
            )
        })?;
        let running = guard
            .as_mut()
            .ok_or_else(|| Error::State("the session is finished".into()))?;
        let result = py.detach(|| f(running));
        result.map_err(|e| self.raised(e))
    }

    /// The Python teacher's own exception if it caused `error`, else `error`.
    fn raised(&self, error: RunError) -> PyErr {
        match self.failure.lock().ok().and_then(|mut f| f.take()) {
            Some(e) => e,
            None => Error::Run(error).into(),
        }
    }
}

#[pymethods]
impl PySession {
    /// A session of `config`; `teacher` (a callable) replaces the run's scripted teacher;
    /// `log=False` writes no log file.
    #[new]
    #[pyo3(signature = (config, teacher = None, log = true))]
    fn new(
        py: Python<'_>,
        config: &PyRunConfig,
        teacher: Option<Py<PyAny>>,
        log: bool,
    ) -> PyResult<Self> {
        let failure = Failure::default();
        let (session, note) = start(&config.inner, teacher, log, &failure)?;
        warn_of(py, note)?;
        Ok(PySession {
            inner: Mutex::new(Some(Running {
                session,
                pretrained: false,
            })),
            failure,
        })
    }

    /// The resolved run (a dict).
    fn run_config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let guard = self
            .inner
            .try_lock()
            .map_err(|_| Error::State("the session is busy".into()))?;
        let running = guard
            .as_ref()
            .ok_or_else(|| Error::State("the session is finished".into()))?;
        from_json(py, &json_text(running.session.run_config())?)
    }

    /// The random-policy pre-training (TIPS; nothing for the others). Runs once; the first
    /// taught or test episode runs it if it has not run.
    fn pretrain(&self, py: Python<'_>) -> PyResult<()> {
        self.with(py, |r| r.ready().map(|_| ()))
    }

    /// One taught episode and its evaluation: the training record as JSON.
    fn train_episode(&self, py: Python<'_>) -> PyResult<String> {
        let record = self.with(py, |r| r.ready()?.train_episode())?;
        Ok(json_text(&record)?)
    }

    /// One test episode (frozen policy): its summary as JSON.
    fn test_episode(&self, py: Python<'_>) -> PyResult<String> {
        let summary = self.with(py, |r| r.ready()?.test_episode())?;
        Ok(json_text(&summary)?)
    }

    /// The whole protocol from where the session is: the pre-training if it has not run, the
    /// rest of the training episodes, the test phase; closes the log and returns the run's
    /// summary as JSON.
    fn run(&self, py: Python<'_>) -> PyResult<String> {
        self.with(py, |r| {
            let s = r.ready()?;
            let run = s.run_config().clone();
            for _ in s.summary().training.len()..run.episodes {
                s.train_episode()?;
            }
            for _ in s.summary().test_returns.len()..run.test_episodes {
                s.test_episode()?;
            }
            Ok(())
        })?;
        self.finish(py)
    }

    /// Attaches the agent's final state, closes the log: the run's summary as JSON.
    fn finish(&self, py: Python<'_>) -> PyResult<String> {
        let running = self
            .inner
            .try_lock()
            .map_err(|_| Error::State("the session is busy".into()))?
            .take()
            .ok_or_else(|| Error::State("the session is finished".into()))?;
        let (summary, _) = py
            .detach(|| running.session.finish())
            .map_err(|e| self.raised(e))?;
        Ok(json_text(&summary)?)
    }
}

/// The names of the run configs shipped with iil (`iil-teach configs`), sorted: each a `path`
/// of [`PyRunConfig::new`].
#[pyfunction]
pub fn configs() -> Vec<&'static str> {
    iil_teach::configs::names()
}

/// The runs of `configs` with their scripted teachers, `jobs` at a time on Rust threads
/// (the GIL released): each run's summary as JSON, in order.
#[pyfunction]
#[pyo3(signature = (configs, jobs = None, log = true))]
pub fn experiment(
    py: Python<'_>,
    configs: Vec<PyRunConfig>,
    jobs: Option<usize>,
    log: bool,
) -> PyResult<Vec<String>> {
    let configs: Vec<RunConfig> = configs.into_iter().map(|c| c.inner).collect();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = jobs.unwrap_or(cores).clamp(1, configs.len().max(1));
    // Each run's summary and the note on its log (said once the GIL is back).
    type Ran = Result<(String, Option<String>), Error>;
    let results: Vec<Ran> = py.detach(|| {
        let next = AtomicUsize::new(0);
        let slots: Vec<Mutex<Option<Ran>>> = configs.iter().map(|_| Mutex::new(None)).collect();
        std::thread::scope(|scope| {
            for _ in 0..jobs {
                scope.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(config) = configs.get(i) else { break };
                        let result = start(config, None, log, &Failure::default()).and_then(
                            |(session, note)| {
                                let (summary, _) = session.run()?;
                                Ok((json_text(&summary)?, note))
                            },
                        );
                        if let Ok(mut slot) = slots[i].lock() {
                            *slot = Some(result);
                        }
                    }
                });
            }
        });
        slots
            .into_iter()
            .map(|slot| {
                slot.into_inner()
                    .ok()
                    .flatten()
                    .unwrap_or_else(|| Err(Error::State("a run panicked".into())))
            })
            .collect()
    });
    results
        .into_iter()
        .map(|result| {
            let (summary, note) = result?;
            warn_of(py, note)?;
            Ok(summary)
        })
        .collect()
}

/// The summary of finished runs of one config (`iil-teach experiment --summary`'s): `runs`
/// are their summaries as JSON (a run's `RunSummary`), the result is JSON too.
#[pyfunction]
pub fn experiment_summary(config: &str, runs: Vec<String>) -> PyResult<String> {
    let runs = runs
        .iter()
        .map(|text| serde_json::from_str(text))
        .collect::<Result<Vec<RunSummary>, _>>()
        .map_err(|e| Error::Value(format!("not a run's summary: {e}")))?;
    Ok(json_text(&ExperimentSummary::new(config, &runs))?)
}
