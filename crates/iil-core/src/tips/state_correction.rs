//! `StateCorrection` (thesis 4.1): s_des = φ(s) + e·h, only for the corrected features.

use crate::{CoreError, FeatureCorrection};

/// The state correction function with one error constant per feature of φ.
#[derive(Clone, Debug, PartialEq)]
pub struct StateCorrection {
    error_constant: Vec<f32>,
}

impl StateCorrection {
    /// `error_constant[k]` is e for feature k (validated > 0 by the config).
    pub fn new(error_constant: Vec<f32>) -> Self {
        StateCorrection { error_constant }
    }

    /// s_des for features `phi` under correction `h`: `Some(φ_k + e_k·h_k)` for corrected
    /// features, `None` for the others. An empty correction is an error.
    pub fn desired(
        &self,
        phi: &[f32],
        h: &FeatureCorrection,
    ) -> Result<Vec<Option<f32>>, CoreError> {
        if h.len() != phi.len() || phi.len() != self.error_constant.len() {
            return Err(CoreError::shape(
                "state correction h",
                self.error_constant.len(),
                h.len(),
            ));
        }
        if h.iter().all(Option::is_none) {
            return Err(CoreError::Feedback {
                algorithm: "TIPS",
                feedback: "state-space",
                reason: "the correction corrects no feature".into(),
            });
        }
        Ok(h.iter()
            .zip(phi)
            .zip(&self.error_constant)
            .map(|((h, &p), &e)| h.map(|h| p + e * h))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_corrected_features_get_a_target() {
        let c = StateCorrection::new(vec![0.1, 0.5, 2.0]);
        let des = c
            .desired(&[1.0, 1.0, 1.0], &vec![Some(-1.0), None, Some(0.0)])
            .unwrap();
        assert_eq!(des, vec![Some(0.9), None, Some(1.0)]);
        assert!(
            c.desired(&[1.0, 1.0, 1.0], &vec![None, None, None])
                .is_err()
        );
        assert!(c.desired(&[1.0, 1.0], &vec![None, Some(1.0)]).is_err());
    }
}
