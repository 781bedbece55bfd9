//! The Gaussian-copula sampler of random drivers (paper Sect. "Episode implementation").
//!
//! `z ~ N(0, Σ)` in 8 dimensions with `Σ` = 1 on the diagonal and `ρ` elsewhere; `u_j = Φ(z_j)`;
//! `parameter_j = timid_j + u_j·(aggressive_j − timid_j)`. So every marginal is uniform between
//! the timid and the aggressive value, and the parameters move together: a driver with a high set
//! speed tends to keep short gaps. `z = L·w` with `L` the Cholesky factor of `Σ`, computed once
//! (nalgebra, no `std`).

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::error::{Error, Quantity};
use crate::params::DriverParams;
use crate::rng::Rng;

const D: usize = DriverParams::COUNT;

/// Draws random drivers from the Gaussian copula.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverSampler {
    cholesky: SMatrix<f32, D, D>,
    timid: [f32; D],
    aggressive: [f32; D],
}

/// Standard normal CDF `Φ(z) = (1 + erf(z/√2))/2`.
pub fn normal_cdf(z: f32) -> f32 {
    0.5 * (1.0 + libm::erff(z * core::f32::consts::FRAC_1_SQRT_2))
}

impl DriverSampler {
    /// A sampler with correlation `rho` between timid and aggressive drivers.
    ///
    /// `Σ` is positive definite only for `−1/7 < ρ < 1`; outside that the typed error says so.
    pub fn new(rho: f32, timid: DriverParams, aggressive: DriverParams) -> Result<Self, Error> {
        if !rho.is_finite() {
            return Err(Error::NonFinite(Quantity::CopulaCorrelation));
        }
        timid.validate()?;
        aggressive.validate()?;
        let sigma = SMatrix::<f32, D, D>::from_fn(|i, j| if i == j { 1.0 } else { rho });
        let chol = Cholesky::new(sigma).ok_or(Error::OutOfRange(Quantity::CopulaCorrelation))?;
        Ok(Self {
            cholesky: chol.l(),
            timid: timid.to_array(),
            aggressive: aggressive.to_array(),
        })
    }

    /// The paper's sampler: `ρ = 0.75` between [`DriverParams::TIMID`] and
    /// [`DriverParams::AGGRESSIVE`].
    pub fn paper() -> Self {
        match Self::new(0.75, DriverParams::TIMID, DriverParams::AGGRESSIVE) {
            Ok(s) => s,
            // 0.75 is inside (−1/7, 1) and the paper's drivers validate, so this is unreachable;
            // falling back to independent parameters keeps the function total without a panic.
            Err(_) => Self {
                cholesky: SMatrix::identity(),
                timid: DriverParams::TIMID.to_array(),
                aggressive: DriverParams::AGGRESSIVE.to_array(),
            },
        }
    }

    /// The copula's uniforms `u = Φ(L·w)` for one driver.
    pub fn sample_uniforms(&self, rng: &mut Rng) -> [f32; D] {
        let w = SVector::<f32, D>::from_fn(|_, _| rng.normal());
        let z = self.cholesky * w;
        core::array::from_fn(|j| normal_cdf(z[j]))
    }

    /// Maps copula uniforms to driver parameters.
    pub fn from_uniforms(&self, u: &[f32; D]) -> DriverParams {
        DriverParams::from_array(core::array::from_fn(|j| {
            self.timid[j] + u[j].clamp(0.0, 1.0) * (self.aggressive[j] - self.timid[j])
        }))
    }

    /// One random driver.
    pub fn sample(&self, rng: &mut Rng) -> DriverParams {
        self.from_uniforms(&self.sample_uniforms(rng))
    }

    /// The uniforms of a driver: where each parameter lies between timid (0) and aggressive (1).
    pub fn to_uniforms(&self, d: &DriverParams) -> [f32; D] {
        let p = d.to_array();
        core::array::from_fn(|j| (p[j] - self.timid[j]) / (self.aggressive[j] - self.timid[j]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_rho_is_a_typed_error() {
        let (t, a) = (DriverParams::TIMID, DriverParams::AGGRESSIVE);
        assert_eq!(
            DriverSampler::new(f32::NAN, t, a),
            Err(Error::NonFinite(Quantity::CopulaCorrelation))
        );
        assert_eq!(
            DriverSampler::new(1.0, t, a),
            Err(Error::OutOfRange(Quantity::CopulaCorrelation))
        );
        assert_eq!(
            DriverSampler::new(-0.5, t, a),
            Err(Error::OutOfRange(Quantity::CopulaCorrelation))
        );
    }

    #[test]
    fn samples_stay_between_timid_and_aggressive() {
        let s = DriverSampler::paper();
        let mut rng = Rng::from_seed(11);
        for _ in 0..1000 {
            let d = s.sample(&mut rng);
            assert!(d.validate().is_ok());
            assert!((19.4..=30.6).contains(&d.v_set));
            assert!((0.0..=0.1).contains(&d.politeness));
        }
    }

    /// Marginals uniform (Kolmogorov–Smirnov against U(0,1)) and pairwise Pearson correlation of
    /// the uniforms equal to the Gaussian copula's `(6/π)·asin(ρ/2)` = 0.7341 for ρ = 0.75.
    #[test]
    #[allow(clippy::needless_range_loop)] // columns of a row-major table
    fn copula_statistics() {
        const N: usize = 10_000;
        let s = DriverSampler::paper();
        let mut rng = Rng::from_seed(2019);
        let us: [[f32; D]; N] = core::array::from_fn(|_| s.to_uniforms(&s.sample(&mut rng)));
        for j in 0..D {
            let mut col: [f32; N] = core::array::from_fn(|i| us[i][j]);
            col.sort_unstable_by(f32::total_cmp);
            let ks = col
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    let lo = (x - i as f32 / N as f32).abs();
                    let hi = ((i + 1) as f32 / N as f32 - x).abs();
                    lo.max(hi)
                })
                .fold(0.0f32, f32::max);
            // 1.63/√N is the 1 % critical value; the seed is fixed, so this is deterministic.
            assert!(
                ks < 1.63 / (N as f32).sqrt(),
                "parameter {j}: KS statistic {ks}"
            );
        }
        let expected = 6.0 / core::f64::consts::PI * libm::asin(0.375);
        for a in 0..D {
            for b in a + 1..D {
                let (ma, mb) = (0.5, 0.5);
                let (mut sab, mut saa, mut sbb) = (0.0f64, 0.0f64, 0.0f64);
                for u in &us {
                    let (x, y) = (u[a] as f64 - ma, u[b] as f64 - mb);
                    sab += x * y;
                    saa += x * x;
                    sbb += y * y;
                }
                let r = sab / libm::sqrt(saa * sbb);
                assert!(
                    (r - expected).abs() < 0.02,
                    "corr({a},{b}) = {r}, expected {expected}"
                );
            }
        }
    }
}
