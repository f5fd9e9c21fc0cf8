//! `InternalCost` (thesis 4.4): how far a predicted next state is from s_des,
//! Σ over corrected k of |φ_k(ŝ') − s_des_k|.

/// The thesis' L1 internal cost of predicted features `phi` against `desired`.
pub fn internal_cost(phi: &[f32], desired: &[Option<f32>]) -> f32 {
    phi.iter()
        .zip(desired)
        .filter_map(|(&p, d)| d.map(|d| (p - d).abs()))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncorrected_features_do_not_count() {
        assert_eq!(
            internal_cost(&[1.0, 5.0, -1.0], &[Some(0.5), None, Some(1.0)]),
            2.5
        );
    }
}
