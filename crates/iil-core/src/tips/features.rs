//! `StateFeatures`: φ, the features of an observation a TIPS teacher corrects (the env
//! provides them: the tip velocity for CartPole, the fingertip position for Reacher, ...).

/// φ(obs) and its Jacobian.
pub trait StateFeatures: Send + Sync {
    /// Number of features.
    fn dim(&self) -> usize;

    /// Writes φ(obs) to `out` (`out.len() == dim()`); also used on predicted observations.
    fn eval(&self, obs: &[f32], out: &mut [f32]);

    /// The observation components [`eval`](Self::eval) reads, if it reads only some (`None`:
    /// it may read any). The sampling encoder predicts only these components of each
    /// candidate's next state.
    fn components_read(&self) -> Option<&[usize]> {
        None
    }

    /// Writes ∂φ/∂obs at `obs`, row-major `dim() × obs.len()`. The default uses central
    /// differences with step 1e-3; implementations with a closed form should override it.
    fn jacobian(&self, obs: &[f32], out: &mut [f32]) {
        const STEP: f32 = 1e-3;
        let (k, n) = (self.dim(), obs.len());
        let mut x = obs.to_vec();
        let (mut plus, mut minus) = (vec![0.0; k], vec![0.0; k]);
        for j in 0..n {
            x[j] = obs[j] + STEP;
            self.eval(&x, &mut plus);
            x[j] = obs[j] - STEP;
            self.eval(&x, &mut minus);
            x[j] = obs[j];
            for i in 0..k {
                out[i * n + j] = (plus[i] - minus[i]) / (2.0 * STEP);
            }
        }
    }
}

/// φ = chosen components of the observation (LunarLander's vertical and angular velocity).
#[derive(Clone, Debug, PartialEq)]
pub struct ObsComponents(pub Vec<usize>);

impl StateFeatures for ObsComponents {
    fn dim(&self) -> usize {
        self.0.len()
    }

    fn eval(&self, obs: &[f32], out: &mut [f32]) {
        for (o, &i) in out.iter_mut().zip(&self.0) {
            *o = obs[i];
        }
    }

    fn components_read(&self) -> Option<&[usize]> {
        Some(&self.0)
    }

    fn jacobian(&self, obs: &[f32], out: &mut [f32]) {
        out.fill(0.0);
        for (row, &i) in self.0.iter().enumerate() {
            out[row * obs.len() + i] = 1.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// φ(x) = (x0·x1, x1²): a nonlinear map with a known Jacobian.
    struct Product;
    impl StateFeatures for Product {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&self, obs: &[f32], out: &mut [f32]) {
            out[0] = obs[0] * obs[1];
            out[1] = obs[1] * obs[1];
        }
    }

    #[test]
    fn finite_difference_jacobian_matches_the_closed_form() {
        let mut j = [0.0; 4];
        Product.jacobian(&[2.0, -3.0], &mut j);
        let want = [-3.0, 2.0, 0.0, -6.0];
        assert!(
            j.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-2),
            "{j:?}"
        );
    }

    #[test]
    fn components_pick_and_differentiate() {
        let phi = ObsComponents(vec![2, 0]);
        let mut v = [0.0; 2];
        phi.eval(&[1.0, 2.0, 3.0], &mut v);
        assert_eq!(v, [3.0, 1.0]);
        let mut j = [9.0; 6];
        phi.jacobian(&[1.0, 2.0, 3.0], &mut j);
        assert_eq!(j, [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
    }
}
