//! Mean squared error.

/// `L = mean((prediction − target)²)` over all elements; writes `grad = dL/dprediction
/// = 2 (prediction − target) / n` and returns `L`.
///
/// # Panics
/// If the three slices differ in length.
pub fn mse(prediction: &[f32], target: &[f32], grad: &mut [f32]) -> f32 {
    assert!(
        prediction.len() == target.len() && target.len() == grad.len(),
        "mse: prediction {}, target {}, grad {} values",
        prediction.len(),
        target.len(),
        grad.len()
    );
    let n = prediction.len() as f32;
    let mut sum = 0.0;
    for ((g, &p), &t) in grad.iter_mut().zip(prediction).zip(target) {
        let d = p - t;
        sum += d * d;
        *g = 2.0 * d / n;
    }
    sum / n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mse_value_and_gradient() {
        let mut grad = [0.0; 4];
        let loss = mse(&[1.0, 2.0, 3.0, 4.0], &[0.0, 2.0, 5.0, 4.5], &mut grad);
        // (1 + 0 + 4 + 0.25) / 4
        assert_eq!(loss, 1.3125);
        assert_eq!(grad, [0.5, 0.0, -1.0, -0.25]);
    }
}
