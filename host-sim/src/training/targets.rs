//! The training targets of one finished episode (Algorithm 2): `z_i` of Eq. (6).

/// `z_i = Σ_{k=i}^{N_s−1} γ^{k−i} r_k + γ^{N_s−i} v_end` for `i = 0 … N_s−1` — Eq. (6).
///
/// `v_end` is 0 when the episode ended in a terminal state and `V(s_{N_s}, θ)` otherwise (the
/// continuous case's 200-step end, or the exit case's cap). Accumulated backwards in f64, so a
/// long episode loses no precision before the f32 targets are stored.
pub fn discounted_returns(rewards: &[f32], v_end: f32, gamma: f32) -> Vec<f32> {
    let mut z = vec![0.0; rewards.len()];
    let mut acc = v_end as f64;
    for (zi, &r) in z.iter_mut().zip(rewards).rev() {
        acc = r as f64 + gamma as f64 * acc;
        *zi = acc as f32;
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_steps_by_hand() {
        // r = (1, 0.5, 19), terminal: z2 = 19, z1 = 0.5 + 0.95·19 = 18.55,
        // z0 = 1 + 0.95·18.55 = 18.6225.
        let z = discounted_returns(&[1.0, 0.5, 19.0], 0.0, 0.95);
        assert_eq!(z.len(), 3);
        assert!((z[2] - 19.0).abs() < 1e-6 && (z[1] - 18.55).abs() < 1e-5);
        assert!((z[0] - 18.6225).abs() < 1e-5, "{z:?}");
        // Non-terminal end, bootstrapped: v_end = 10 → z1 = 0.8 + 0.95·10 = 10.3.
        let z = discounted_returns(&[0.9, 0.8], 10.0, 0.95);
        assert!((z[1] - 10.3).abs() < 1e-5 && (z[0] - (0.9 + 0.95 * 10.3)).abs() < 1e-5);
        assert!(discounted_returns(&[], 5.0, 0.95).is_empty());
    }
}
