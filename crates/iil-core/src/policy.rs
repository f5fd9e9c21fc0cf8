//! The policy network π(o): continuous (tanh output scaled to the action box) or discrete (one
//! output per action, trained towards one-hot labels by MSE, action = argmax).

use rand_pcg::Pcg64;

use crate::config::NetworkConfig;
use crate::nn::{Activation, Network};
use crate::{Action, ActionSpace, CoreError};

/// π(o) and the map between actions and network vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct Policy {
    net: Network,
    space: ActionSpace,
    obs_dim: usize,
}

impl Policy {
    /// A fresh network `obs_dim → (convolutions) → hidden → space.policy_outputs()`; a tanh
    /// output for a box, a linear one for a discrete space.
    pub fn new(
        obs_dim: usize,
        space: ActionSpace,
        cfg: &NetworkConfig,
        rng: &mut Pcg64,
    ) -> Result<Self, CoreError> {
        let output_activation = match space {
            ActionSpace::Box { .. } => Activation::Tanh,
            ActionSpace::Discrete { .. } => Activation::Identity,
        };
        let net = cfg.build(
            "policy",
            obs_dim,
            space.policy_outputs(),
            output_activation,
            rng,
        )?;
        Ok(Policy {
            net,
            space,
            obs_dim,
        })
    }

    /// The action space.
    pub fn space(&self) -> &ActionSpace {
        &self.space
    }

    /// Length of the observations π takes.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The deterministic action π(o): the scaled tanh output, or the argmax.
    pub fn mean(&mut self, obs: &[f32]) -> Result<Action, CoreError> {
        if obs.len() != self.obs_dim {
            return Err(CoreError::shape("observation", self.obs_dim, obs.len()));
        }
        let out = self.net.forward(obs, 1);
        Ok(match &self.space {
            ActionSpace::Discrete { .. } => Action::Discrete(argmax(out)),
            ActionSpace::Box { low, high } => Action::Continuous(
                out.iter()
                    .zip(low.iter().zip(high))
                    .map(|(&y, (&l, &h))| l + (y + 1.0) * 0.5 * (h - l))
                    .collect(),
            ),
        })
    }

    /// Writes the network target for the label `action`: one-hot for a discrete action, the
    /// action mapped from the box to tanh's [−1, 1] for a continuous one.
    pub fn target(&self, action: &Action, out: &mut [f32]) -> Result<(), CoreError> {
        self.space.check("label", action)?;
        action.write_vector(out);
        if let ActionSpace::Box { low, high } = &self.space {
            for ((y, &l), &h) in out.iter_mut().zip(low).zip(high) {
                *y = (2.0 * (*y - l) / (h - l) - 1.0).clamp(-1.0, 1.0);
            }
        }
        Ok(())
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The network, for training and loading.
    pub fn network_mut(&mut self) -> &mut Network {
        &mut self.net
    }
}

/// Index of the largest value (the first one on ties).
pub fn argmax(values: &[f32]) -> usize {
    values
        .iter()
        .enumerate()
        .fold(0, |best, (i, &v)| if v > values[best] { i } else { best })
}
