//! The seeded random-number generator.
//!
//! Every random choice in zerodrive flows from one [`Rng`], a PCG-32 stream (`rand_pcg`), so the
//! same seed gives the same bits on every platform. Normal variates use the Box–Muller transform
//! computed with `libm` (no `std`) — on Arm its cosine in fixed point ([`crate::soft_cos`], the
//! same bits on every argument it can get, checked exhaustively); each call consumes exactly two
//! 32-bit outputs, so how many numbers a step draws never depends on their values.

use core::convert::Infallible;

use rand_core::{Rng as _, TryRng};
use rand_pcg::Pcg32;

/// A seeded, reproducible random-number generator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    inner: Pcg32,
}

impl Rng {
    /// A generator seeded from one 64-bit seed (stream 0).
    pub fn from_seed(seed: u64) -> Self {
        Self::with_stream(seed, 0)
    }

    /// A generator on stream `stream` of `seed`: different streams are independent sequences,
    /// used to give the traffic and an agent their own random numbers.
    pub fn with_stream(seed: u64, stream: u64) -> Self {
        // Mixing the seed first makes neighbouring seeds (1, 2, 3…) start far apart.
        let state = splitmix64(seed);
        Self {
            inner: Pcg32::new(state, splitmix64(stream ^ 0xda3e_39cb_94b9_5bdb)),
        }
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        self.inner.next_u32()
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in `[0, 1)` with 24 bits of resolution.
    pub fn uniform(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in `(0, 1]`, safe as the argument of a logarithm.
    fn uniform_open0(&mut self) -> f32 {
        ((self.next_u32() >> 8) + 1) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform integer in `0..n` (`n > 0`; `n == 0` gives 0). Uses the widening-multiply method,
    /// whose bias (at most n / 2^32) is irrelevant for the small `n` used here.
    pub fn below(&mut self, n: u32) -> u32 {
        ((self.next_u32() as u64 * n as u64) >> 32) as u32
    }

    /// A standard normal variate, N(0, 1).
    pub fn normal(&mut self) -> f32 {
        let u1 = self.uniform_open0();
        let u2 = self.uniform();
        libm::sqrtf(-2.0 * libm::logf(u1)) * box_muller_cos(core::f32::consts::TAU * u2)
    }

    /// A Gamma(shape, 1) variate (Marsaglia–Tsang; shapes below 1 by the `U^(1/shape)` boost),
    /// for the root's Dirichlet noise. A non-positive or non-finite shape gives 0. The rejection
    /// loop is bounded (it accepts with probability > 0.95 per try); after 64 rejections the mode
    /// is returned, so the call always ends.
    pub fn gamma(&mut self, shape: f32) -> f32 {
        if !(shape > 0.0 && shape.is_finite()) {
            return 0.0;
        }
        if shape < 1.0 {
            let boost = libm::powf(self.uniform_open0(), 1.0 / shape);
            return self.gamma(shape + 1.0) * boost;
        }
        let d = shape - 1.0 / 3.0;
        let c = 1.0 / libm::sqrtf(9.0 * d);
        for _ in 0..64 {
            let x = self.normal();
            let v = 1.0 + c * x;
            if v <= 0.0 {
                continue;
            }
            let v = v * v * v;
            let u = self.uniform_open0();
            if libm::logf(u) < 0.5 * x * x + d - d * v + d * libm::logf(v) {
                return d * v;
            }
        }
        d
    }
}

/// `libm::cosf(x)` for the Box–Muller angle `x = τ·u`: on Arm the same bits computed without
/// `f64` arithmetic ([`crate::soft_cos`]; the Cortex-M4F has no double-precision FPU), elsewhere
/// `libm` itself.
#[inline]
fn box_muller_cos(x: f32) -> f32 {
    #[cfg(target_arch = "arm")]
    {
        crate::soft_cos::cosf(x)
    }
    #[cfg(not(target_arch = "arm"))]
    {
        libm::cosf(x)
    }
}

/// `rand_core`'s generator traits (0.10: `TryRng` with an infallible error, hence `rand_core::Rng`
/// by its blanket impl — the trait 0.9 called `RngCore`), so that a zerodrive [`Rng`] can drive
/// code written against them (e.g. `rand`'s distributions on the host). The 32- and 64-bit
/// outputs are the inherent methods' (the same stream); bytes come from `rand_pcg`'s
/// little-endian fill.
impl TryRng for Rng {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.inner.next_u32())
    }
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.inner.next_u64())
    }
    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Infallible> {
        self.inner.fill_bytes(dest);
        Ok(())
    }
}

/// SplitMix64, a bijective 64-bit mixer: turns structured seeds into well-spread ones.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `rand_core::Rng` impl is the same stream as the inherent methods.
    #[test]
    fn rng_core_is_the_same_stream() {
        let (mut a, mut b) = (Rng::from_seed(9), Rng::from_seed(9));
        assert_eq!(rand_core::Rng::next_u32(&mut a), b.next_u32());
        assert_eq!(rand_core::Rng::next_u64(&mut a), b.next_u64());
        let mut bytes = [0u8; 8];
        rand_core::Rng::fill_bytes(&mut a, &mut bytes);
        assert_eq!(u64::from_le_bytes(bytes), b.next_u64());
    }

    /// The stream itself, pinned: a dependency update that changed it would change every
    /// committed result (values recorded with rand_pcg 0.9).
    #[test]
    fn the_stream_is_pinned() {
        let mut a = Rng::with_stream(1, 3);
        let xs: [u32; 4] = core::array::from_fn(|_| a.next_u32());
        let mut bytes = [0u8; 5];
        rand_core::Rng::fill_bytes(&mut a, &mut bytes);
        assert_eq!(xs, [870_932_485, 3_362_365_233, 889_741_353, 2_900_300_352]);
        assert_eq!(bytes, [167, 126, 131, 206, 185]);
        assert_eq!(a.next_u64(), 7_605_119_355_790_009_928);
    }

    #[test]
    fn same_seed_same_bits_and_streams_differ() {
        let mut a = Rng::with_stream(7, 1);
        let mut b = Rng::with_stream(7, 1);
        let mut c = Rng::with_stream(7, 2);
        let xs: [u32; 4] = core::array::from_fn(|_| a.next_u32());
        let ys: [u32; 4] = core::array::from_fn(|_| b.next_u32());
        let zs: [u32; 4] = core::array::from_fn(|_| c.next_u32());
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut rng = Rng::from_seed(3);
        let n = 100_000;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let x = rng.normal() as f64;
            assert!(x.is_finite());
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }

    #[test]
    fn gamma_has_its_mean() {
        let mut rng = Rng::from_seed(9);
        for shape in [0.3f32, 1.0, 2.5] {
            let n = 50_000;
            let mean: f64 = (0..n).map(|_| rng.gamma(shape) as f64).sum::<f64>() / n as f64;
            assert!(
                (mean - shape as f64).abs() < 0.05 * shape as f64 + 0.01,
                "{shape}: {mean}"
            );
        }
        assert_eq!(rng.gamma(f32::NAN), 0.0);
        assert_eq!(rng.gamma(-1.0), 0.0);
    }

    #[test]
    fn below_stays_in_range() {
        let mut rng = Rng::from_seed(5);
        for n in 1..50 {
            assert!(rng.below(n) < n);
        }
        assert_eq!(rng.below(0), 0);
    }
}
