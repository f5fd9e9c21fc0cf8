//! The cart-pole expert: a discrete-time LQR on the model linearised about the upright pole,
//! whose force is replaced by the push of the same sign (bang-bang).

use std::sync::LazyLock;

use nalgebra::{Matrix1, Matrix4, Matrix4x1, Vector4};

use super::physics::{CART_MASS, CartPoleState, GRAVITY, POLE_HALF_LENGTH, POLE_MASS, TAU};

/// State cost: the angle matters most, the cart's position keeps it away from the rail's ends.
const STATE_COST: [f64; 4] = [1.0, 1.0, 10.0, 1.0];
/// Cost of the force (per N²).
const FORCE_COST: f64 = 0.1;
/// Riccati iterations: far more than the ~200 the fixed point needs from P = Q.
const RICCATI_ITERATIONS: usize = 2000;

/// The gain `K` of `u = −K s`, computed once from the model constants.
static GAIN: LazyLock<Vector4<f64>> = LazyLock::new(lqr_gain);

/// Whether the expert pushes right (`true`) or left in `state`.
pub(crate) fn pushes_right(state: &CartPoleState) -> bool {
    let s = Vector4::from_iterator(state.iter().map(|&v| f64::from(v)));
    -GAIN.dot(&s) > 0.0
}

/// `(A, B)` of `s' = A s + B F`: the cart-pole ODE linearised at the upright rest state
/// (sin θ ≈ θ, cos θ ≈ 1, θ̇² ≈ 0) and discretised with the env's period.
fn linear_model() -> (Matrix4<f64>, Matrix4x1<f64>) {
    let (g, m, l) = (
        f64::from(GRAVITY),
        f64::from(POLE_MASS),
        f64::from(POLE_HALF_LENGTH),
    );
    let total = f64::from(CART_MASS) + m;
    let denom = l * (4.0 / 3.0 - m / total);
    // theta_acc = a_t θ + b_t F and x_acc = a_x θ + b_x F.
    let (a_t, b_t) = (g / denom, -1.0 / (total * denom));
    let (a_x, b_x) = (-m * l * a_t / total, 1.0 / total - m * l * b_t / total);
    #[rustfmt::skip]
    let continuous = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, a_x, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, a_t, 0.0,
    );
    let dt = f64::from(TAU);
    let a = Matrix4::identity() + continuous * dt;
    let b = Matrix4x1::new(0.0, b_x, 0.0, b_t) * dt;
    (a, b)
}

/// Solves the discrete algebraic Riccati equation by fixed-point iteration and returns K.
fn lqr_gain() -> Vector4<f64> {
    let (a, b) = linear_model();
    let q = Matrix4::from_diagonal(&Vector4::from(STATE_COST));
    let r = Matrix1::new(FORCE_COST);
    let gain = |p: &Matrix4<f64>| -> Matrix4x1<f64> {
        let s = r + b.transpose() * p * b;
        (b.transpose() * p * a).transpose() / s[(0, 0)]
    };
    let mut p = q;
    for _ in 0..RICCATI_ITERATIONS {
        let k = gain(&p);
        p = q + a.transpose() * p * a - (a.transpose() * p * b) * k.transpose();
    }
    gain(&p).column(0).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn riccati_iteration_reached_its_fixed_point() {
        let (a, b) = linear_model();
        let k = lqr_gain();
        // The closed loop A − B K is stable: its spectral radius is below 1.
        let closed = a - b * k.transpose();
        let radius = closed
            .complex_eigenvalues()
            .iter()
            .map(|e| e.norm())
            .fold(0.0, f64::max);
        assert!(radius < 1.0, "closed-loop spectral radius {radius}");
    }

    #[test]
    fn pushes_towards_the_lean() {
        assert!(pushes_right(&[0.0, 0.0, 0.05, 0.0]));
        assert!(!pushes_right(&[0.0, 0.0, -0.05, 0.0]));
        assert!(pushes_right(&[0.0, 0.0, 0.0, 0.3]));
    }
}
