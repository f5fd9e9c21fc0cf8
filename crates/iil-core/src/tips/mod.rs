//! TIPS (thesis Table 4.1): corrective feedback in state space, mapped to actions through a
//! learned forward dynamics model.
//!
//! ```text
//! pre-training: random policy for n_dyn steps into E; fit f on E for n_pre updates  pretrain
//! for t = 1, 2, ...:
//!     if h_t present:                                                    feedback
//!         s_des = φ(s_t) + e·h_t          (corrected features only)      label: StateCorrection
//!         a_des = argmin_a cost(φ(f(s_t, a)), s_des)                     label: ActionEncoder
//!         append (s_t, a_des) to D; immediate + batch updates of π       learn
//!         execute a_des
//!     else: execute π(s_t)
//!     append (s_t, a_t, s_t+1) to E; if t mod b == 0: batch update of π  step_done
//!     at episode end: n_fdm minibatch updates of f from E                end_episode
//! ```
//!
//! Differences from the thesis code: features that a correction leaves alone stay out of the
//! cost (`docs/algorithms.md`, "Internal cost") instead of being set to 0 (LunarLanderContinuous,
//! thesis 4.4.3 B); the encoder can be the QP on the linearised model instead of sampling;
//! the correction can start from the model's next state under the proposed action instead of
//! s_t ([`CorrectionReference::PredictedNext`], for teachers that compare next states).

mod config;
mod encoder;
mod encoding_qp;
mod features;
mod forward_dynamics;
mod internal_cost;
mod qp_encoder;
mod standardise;
mod state_correction;

pub use config::{CorrectionReference, EncoderConfig, TipsConfig};
pub use encoder::{ActionEncoder, Candidates, EncodeRequest, Encoded, SamplingEncoder};
pub use encoding_qp::{Deviation, EncodingQp, Linearised};
pub use features::{ObsComponents, StateFeatures};
pub use forward_dynamics::{DynamicsConfig, ForwardDynamics};
pub use internal_cost::internal_cost;
pub use qp_encoder::{QpConfig, QpEncoder};
pub use state_correction::StateCorrection;

use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use crate::agent::{Agent, Mode, Moment, Transition};
use crate::checkpoint::{CheckpointReader, CheckpointWriter};
use crate::learner::Append;
use crate::{
    Action, ActionSpace, CoreError, ExperienceBuffer, Feedback, Label, PolicyLearner, Updates,
};

/// What a TIPS checkpoint must match.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Identity {
    obs_dim: usize,
    space: ActionSpace,
    features: usize,
    config: TipsConfig,
}

/// A TIPS agent.
pub struct Tips {
    id: Identity,
    learner: PolicyLearner,
    dynamics: ForwardDynamics,
    experience: ExperienceBuffer,
    features: Box<dyn StateFeatures>,
    correction: StateCorrection,
    encoder: Box<dyn ActionEncoder>,
    rng: Pcg64,
    /// Steps taken (Table 4.1's t).
    t: u64,
    /// Pre-training transitions received.
    pretrained: usize,
    phi: Vec<f32>,
    action_vector: Vec<f32>,
    /// The predicted s' of [`Self::predicted_features`].
    next: Vec<f32>,
}

impl Tips {
    /// A fresh agent for `obs_dim` observations in `space`, with the env's φ; `seed` seeds its
    /// one PRNG.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        features: Box<dyn StateFeatures>,
        config: TipsConfig,
        seed: u64,
    ) -> Result<Self, CoreError> {
        space.validate("space")?;
        config.validate(&space, features.dim())?;
        let width = space.policy_outputs();
        let (learner, mut rng) = PolicyLearner::seeded(obs_dim, &space, &config.learner, seed)?;
        let dynamics = ForwardDynamics::new(obs_dim, width, &config.dynamics, &mut rng)?;
        Ok(Tips {
            experience: ExperienceBuffer::new(obs_dim, width, config.dynamics.buffer_capacity),
            correction: StateCorrection::new(config.error_constant.clone()),
            encoder: config.encoder.build(),
            phi: vec![0.0; features.dim()],
            action_vector: vec![0.0; width],
            next: Vec::new(),
            id: Identity {
                obs_dim,
                space,
                features: features.dim(),
                config,
            },
            learner,
            dynamics,
            features,
            rng,
            t: 0,
            pretrained: 0,
        })
    }

    /// The policy learner (π, its optimiser, D).
    pub fn learner(&self) -> &PolicyLearner {
        &self.learner
    }

    /// The forward dynamics model.
    pub fn dynamics(&self) -> &ForwardDynamics {
        &self.dynamics
    }

    /// The experience buffer E.
    pub fn experience(&self) -> &ExperienceBuffer {
        &self.experience
    }

    fn record(&mut self, transition: Transition<'_>) -> Result<(), CoreError> {
        self.id.space.check("executed action", transition.action)?;
        let n = self.id.obs_dim;
        if transition.obs.len() != n || transition.next_obs.len() != n {
            return Err(CoreError::shape(
                "transition observations",
                n,
                transition.obs.len().max(transition.next_obs.len()),
            ));
        }
        transition.action.write_vector(&mut self.action_vector);
        self.experience
            .push(transition.obs, &self.action_vector, transition.next_obs);
        Ok(())
    }

    /// φ(f(s_t, a_t)) of the moment `at` into `phi`.
    fn predicted_features(&mut self, at: Moment<'_>) -> Result<(), CoreError> {
        self.id.space.check("proposed action", at.action)?;
        at.action.write_vector(&mut self.action_vector);
        self.next.resize(self.id.obs_dim, 0.0);
        self.dynamics
            .predict(at.obs, &self.action_vector, 1, &mut self.next);
        self.features.eval(&self.next, &mut self.phi);
        Ok(())
    }

    fn fit_dynamics(&mut self, iterations: usize) -> Updates {
        let batch = self.id.config.dynamics.batch_size;
        let (dynamics, dynamics_loss) =
            self.dynamics
                .train(&self.experience, iterations, batch, &mut self.rng);
        Updates {
            dynamics,
            dynamics_loss,
            ..Updates::default()
        }
    }
}

impl Agent for Tips {
    fn algorithm(&self) -> &'static str {
        "tips"
    }

    fn act(&mut self, obs: &[f32], mode: Mode) -> Result<Action, CoreError> {
        self.learner.act(obs, mode, &mut self.rng)
    }

    fn label(&mut self, at: Moment<'_>, feedback: &Feedback) -> Result<Label, CoreError> {
        let Feedback::State(h) = feedback else {
            return Err(CoreError::Feedback {
                algorithm: "TIPS",
                feedback: feedback.kind(),
                reason: "TIPS learns from state-space corrections".into(),
            });
        };
        if at.obs.len() != self.id.obs_dim {
            return Err(CoreError::shape(
                "observation",
                self.id.obs_dim,
                at.obs.len(),
            ));
        }
        let desired = match self.id.config.reference {
            CorrectionReference::Current => {
                self.features.eval(at.obs, &mut self.phi);
                self.correction.desired(&self.phi, h)?
            }
            CorrectionReference::PredictedNext => {
                self.predicted_features(at)?;
                self.correction.desired_from_next(&self.phi, h)?
            }
        };
        let request = EncodeRequest {
            state: at.obs,
            desired: &desired,
            proposed: at.action,
            space: &self.id.space,
        };
        let encoded = self.encoder.encode(
            request,
            &mut self.dynamics,
            self.features.as_ref(),
            &mut self.rng,
        )?;
        Ok(Label {
            action: encoded.action,
            desired_state: Some(desired),
            cost: Some(encoded.cost),
        })
    }

    fn learn(&mut self, obs: &[f32], label: &Label) -> Result<Updates, CoreError> {
        self.learner
            .learn(obs, &label.action, Append::BeforeUpdates, &mut self.rng)
    }

    fn set_group(&mut self, group: u16) {
        self.learner.set_group(group);
    }

    fn step_done(&mut self, transition: Transition<'_>) -> Result<Updates, CoreError> {
        self.record(transition)?;
        self.t += 1;
        Ok(self.learner.interval_update(self.t, &mut self.rng))
    }

    fn end_episode(&mut self) -> Result<Updates, CoreError> {
        Ok(self.fit_dynamics(self.id.config.dynamics.episode_iterations))
    }

    fn pretraining_steps(&self) -> usize {
        self.id.config.dynamics.pretraining_steps
    }

    fn pretrain(&mut self, transition: Transition<'_>) -> Result<Option<Updates>, CoreError> {
        let wanted = self.pretraining_steps();
        if self.pretrained >= wanted {
            return Err(CoreError::Feedback {
                algorithm: "TIPS",
                feedback: "pre-training",
                reason: format!("all {wanted} pre-training transitions were already given"),
            });
        }
        self.record(transition)?;
        self.pretrained += 1;
        if self.pretrained < wanted {
            return Ok(None);
        }
        self.dynamics.normalise_from(&self.experience);
        Ok(Some(self.fit_dynamics(
            self.id.config.dynamics.pretraining_iterations,
        )))
    }

    fn save(&self) -> Result<Vec<u8>, CoreError> {
        let mut w = CheckpointWriter::new(self.algorithm());
        w.json("identity", &self.id)?;
        w.json("t", &self.t)?;
        w.json("pretrained", &self.pretrained)?;
        w.json("rng", &self.rng)?;
        self.learner.save(&mut w, "policy");
        self.dynamics.save(&mut w, "dynamics");
        let [s, a, s1] = self.experience.to_flat();
        w.f32s("experience.states", &s);
        w.f32s("experience.actions", &a);
        w.f32s("experience.next_states", &s1);
        w.finish()
    }

    fn load(&mut self, checkpoint: &[u8]) -> Result<(), CoreError> {
        let r = CheckpointReader::new(checkpoint, self.algorithm())?;
        r.expect_json("identity", &self.id)?;
        let (mut learner, mut dynamics) = (self.learner.clone(), self.dynamics.clone());
        learner.load(&r, "policy")?;
        dynamics.load(&r, "dynamics")?;
        let (s, a, s1) = (
            r.f32s("experience.states")?,
            r.f32s("experience.actions")?,
            r.f32s("experience.next_states")?,
        );
        let (n, m) = self.experience.widths();
        if s.len() != s1.len() || s.len() % n != 0 || a.len() % m != 0 || s.len() / n != a.len() / m
        {
            return Err(CoreError::Checkpoint(
                "experience: s, a and s' do not pair up".into(),
            ));
        }
        let mut experience = ExperienceBuffer::new(n, m, self.id.config.dynamics.buffer_capacity);
        experience.extend_flat(&s, &a, &s1);
        let (t, pretrained, rng) = (r.json("t")?, r.json("pretrained")?, r.json("rng")?);
        (self.t, self.pretrained, self.rng) = (t, pretrained, rng);
        (self.learner, self.dynamics, self.experience) = (learner, dynamics, experience);
        Ok(())
    }
}
