//! A teacher written in Python: a callable plugged into the Rust teaching loop as a
//! [`Teacher`]. The loop runs without the GIL; each step re-acquires it to call the teacher.

use std::sync::{Arc, Mutex};

use iil_core::{ActionCorrection, Feedback, FeedbackKind};
use iil_envs::Space;
use iil_teach::contract::{Observer, Teacher, TeacherError, TeacherView};
use iil_teach::convert::to_env_action;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::convert::{action_to_py, continuous, to_action};

/// The teacher takes over: `action` is executed and learned (HG-DAgger, BC).
#[pyclass(name = "Intervention", module = "iil._iil", frozen)]
pub struct PyIntervention {
    /// The teacher's action: an int (Discrete) or a sequence of floats (Box).
    #[pyo3(get)]
    action: Py<PyAny>,
}

#[pymethods]
impl PyIntervention {
    #[new]
    fn new(action: Py<PyAny>) -> Self {
        PyIntervention { action }
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Intervention({})", self.action.bind(py))
    }
}

/// The Python exception a teacher raised, kept for the caller of the session.
pub type Failure = Arc<Mutex<Option<PyErr>>>;

/// `callback(obs, proposed, episode, step)` answering None, a correction h (a sequence of
/// floats: in action space for D-COACH, in state space for TIPS, 0 or None leaving a
/// component alone; one that corrects nothing is no feedback), an int (D-COACH in a
/// discrete action space: the corrected action) or a [`PyIntervention`].
pub struct PyTeacher {
    callback: Py<PyAny>,
    /// The feedback the run's algorithm learns from.
    feedback: FeedbackKind,
    /// Training episodes begun, the current one counted from 0 (-1 before the first).
    episode: i64,
    /// Steps of the current training episode so far.
    step: u64,
    failure: Failure,
}

impl PyTeacher {
    /// A teacher calling `callback`, for a run whose algorithm learns from `feedback`; a
    /// Python exception is left in `failure`.
    pub fn new(callback: Py<PyAny>, feedback: FeedbackKind, failure: Failure) -> Self {
        PyTeacher {
            callback,
            feedback,
            episode: -1,
            step: 0,
            failure,
        }
    }

    fn ask(&self, py: Python<'_>, view: &TeacherView<'_>) -> PyResult<Option<Feedback>> {
        let spec = view.env.spec();
        let obs = PyArray1::from_slice(py, view.obs);
        let obs = match spec.observation_space {
            Space::Image { height, width } => obs.reshape([height, width, 3])?.into_any(),
            _ => obs.into_any(),
        };
        let proposed = action_to_py(py, &to_env_action(view.proposed))?;
        let answer = self
            .callback
            .bind(py)
            .call1((obs, proposed, self.episode, self.step))?;
        if answer.is_none() {
            return Ok(None);
        }
        if let Ok(intervention) = answer.cast::<PyIntervention>() {
            let action = to_action(spec, intervention.get().action.bind(py))?;
            return Ok(Some(Feedback::Intervention(
                iil_teach::convert::to_core_action(&action),
            )));
        }
        if let Space::Discrete { n } = spec.action_space
            && self.feedback == FeedbackKind::Action
        {
            let Ok(action) = answer.extract::<usize>() else {
                return Err(PyTypeError::new_err(format!(
                    "the teacher returned {answer}; expected None or, in this discrete action \
                     space, the corrected action: an int in 0..{n}"
                )));
            };
            return Ok(Some(Feedback::Action(ActionCorrection::Discrete {
                action,
            })));
        }
        // A 0 in a sequence of floats leaves its component uncorrected (COACH's h = 0); beside
        // a None it is "stay here" for a state correction, and uncorrected in action space.
        let h: Vec<Option<f32>> = match continuous(&answer) {
            Some(h) => h.into_iter().map(|x| (x != 0.0).then_some(x)).collect(),
            None => answer
                .extract::<Vec<Option<f32>>>()
                .map(|h| match self.feedback {
                    FeedbackKind::Action => {
                        h.into_iter().map(|x| x.filter(|&x| x != 0.0)).collect()
                    }
                    _ => h,
                })
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "the teacher returned {answer}; expected None, a correction h (a sequence \
                     of floats), an int (the corrected action of a discrete space) or an \
                     iil.Intervention"
                    ))
                })?,
        };
        if h.iter().all(Option::is_none) {
            // h = 0 everywhere corrects nothing: no feedback, as COACH defines h = 0.
            return Ok(None);
        }
        Ok(Some(match self.feedback {
            FeedbackKind::State => Feedback::State(h),
            FeedbackKind::Action => Feedback::Action(ActionCorrection::Shift { h }),
            FeedbackKind::Intervention => {
                return Err(PyTypeError::new_err(format!(
                    "the teacher returned {answer}, a correction; this run's algorithm learns \
                     from interventions: return iil.Intervention(action) or None"
                )));
            }
        }))
    }
}

impl Observer for PyTeacher {}

impl Teacher for PyTeacher {
    fn new_episode(&mut self) {
        self.episode += 1;
        self.step = 0;
    }

    fn feedback(&mut self, view: TeacherView<'_>) -> Result<Option<Feedback>, TeacherError> {
        let answer = Python::attach(|py| self.ask(py, &view));
        self.step += 1;
        answer.map_err(|e| {
            let reason = e.to_string();
            if let Ok(mut slot) = self.failure.lock() {
                *slot = Some(e);
            }
            TeacherError::External {
                teacher: "python callable".into(),
                reason,
            }
        })
    }
}
