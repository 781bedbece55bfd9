//! The belief over the surrounding drivers: a particle filter factorised per tracked vehicle
//! (MODEL.md §4, paper Sect. "Belief state estimator").
//!
//! A fixed arena of `N_max` tracks × `M` particles of the eight driver parameters. Per
//! observation, for every vehicle seen both now and at the previous observation:
//! 1. **resample** `M` particles in proportion to the weights (low-variance resampling);
//! 2. **predict** the vehicle's speed and lane one step on from the *previous observed scene*
//!    with each particle's parameters: MOBIL for the lane (a car already between lanes moves on),
//!    then the IDM towards its leader in the lanes it then occupies, with the model's speed noise
//!    `(σ_vel/Δt)·w` and the `−b_max` limit. The other cars in that scene take their own track's
//!    most likely particle (fixed before any track is updated, so the order of tracks does not
//!    matter). The other cars' simultaneous moves and the noise cap of the full model are left
//!    out of the prediction;
//! 3. **weight** `W_k = exp(−(v' − v̂'_k)²/(2σ_vel²))`, times `γ_lane` = 0.2 when the predicted lane
//!    differs from the observed one, Eq. (18). Weights are kept as logarithms, so no product
//!    underflows; "every weight is zero" means every `W_k` would be below the smallest positive
//!    `f32`, and then the track is **reseeded** from the copula prior;
//! 4. **roughen**: Gaussian noise with a standard deviation of 0.2 × the particles' sample
//!    standard deviation is added to 10 % of the particles (every tenth, from a random offset),
//!    clipped to the timid–aggressive range, against particle deprivation.
//!
//! **Work.** Everything in steps 2–4 but the noise is a function of the particle alone, and
//! low-variance resampling draws the copies of a particle one after the other — of one particle
//! drawn again, and of particles that were already copies of each other (not roughened) — so a
//! particle equal to the one before it reuses that one's decoding, MOBIL decision and IDM
//! acceleration (and its shares of the mean and the variance): the same bits, less work the
//! fewer distinct particles there are, and one comparison per particle more when all of them are
//! distinct (the reseeding worst case).
//!
//! **Storage.** A particle is kept as eight `u16`s, each parameter a fixed-point fraction of its
//! timid–aggressive range (resolution 1/65 535 of the range, e.g. 0.17 mm/s of `v_set`). Every
//! particle lies in that range anyway (the prior samples inside it, roughening clips to it), so
//! this loses nothing but sub-resolution digits, and it halves the filter: 20 × 500 particles
//! take 160 kB instead of 320 kB, which is what keeps the whole paper-sized planner within
//! 1 MiB (`zerodrive footprint`). Arithmetic is done in f32 after decoding.
//!
//! A vehicle seen for the first time gets a free slot seeded from the prior; a track whose id is
//! no longer observed frees its slot. A rejected observation leaves the belief as it was.

use crate::copula::DriverSampler;
use crate::error::Error;
use crate::idm::{self, Leader};
use crate::mobil;
use crate::model::{GenerativeModel, integrate};
use crate::observation::Observation;
use crate::params::DriverParams;
use crate::rng::Rng;
use crate::scene::{Drivers, N_MAX, Scene};

const D: usize = DriverParams::COUNT;

/// A particle: the eight driver parameters as fixed-point fractions of their ranges.
type Particle = [u16; D];

/// Full scale of the fixed-point fractions.
const FULL_SCALE: f32 = u16::MAX as f32;

/// Parameters → fixed point, clipped to the timid–aggressive range, rounded to nearest.
fn encode(x: [f32; D]) -> Particle {
    let (lo, hi) = bounds();
    core::array::from_fn(|d| {
        let span = hi[d] - lo[d];
        let t = if span > 0.0 {
            (x[d] - lo[d]) / span
        } else {
            0.0
        };
        // NaN stays NaN through `clamp`, and a NaN cast to u16 is 0: every input encodes.
        (t.clamp(0.0, 1.0) * FULL_SCALE + 0.5) as u16
    })
}

/// Fixed point → parameters.
fn decode(q: &Particle) -> [f32; D] {
    let (lo, hi) = bounds();
    core::array::from_fn(|d| lo[d] + q[d] as f32 * ((hi[d] - lo[d]) / FULL_SCALE))
}

/// Penalty factor on a particle whose predicted lane differs from the observed one, `γ_lane`.
pub const GAMMA_LANE: f32 = 0.2;
/// Fraction of particles roughened each update.
pub const ROUGHEN_EVERY: usize = 10;
/// Roughening standard deviation relative to the particles' sample standard deviation.
pub const ROUGHEN_SCALE: f32 = 0.2;

/// `ln` of the smallest positive normal `f32`: a weight below this is zero in `f32`.
const LN_MIN_WEIGHT: f32 = -87.3;

/// The particles of one tracked vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct Track<const M: usize> {
    id: u32,
    active: bool,
    observations: u32,
    particles: [Particle; M],
    log_weights: [f32; M],
}

impl<const M: usize> Track<M> {
    const EMPTY: Self = Self {
        id: 0,
        active: false,
        observations: 0,
        particles: [[0; D]; M],
        log_weights: [0.0; M],
    };

    /// The track id.
    pub fn id(&self) -> u32 {
        self.id
    }

    /// How many observations of the vehicle the track has absorbed (1 after the first).
    pub fn observations(&self) -> u32 {
        self.observations
    }

    /// The particle with the highest weight, `ŝ^d_max` (ties: the lowest index).
    pub fn most_likely(&self) -> DriverParams {
        let mut best = 0;
        for k in 1..M {
            if self.log_weights[k] > self.log_weights[best] {
                best = k;
            }
        }
        DriverParams::from_array(self.particles.get(best).map_or([0.0; D], decode))
    }

    /// Particle `k`'s driver parameters (`None` past the end).
    pub fn particle(&self, k: usize) -> Option<DriverParams> {
        self.particles
            .get(k)
            .map(|q| DriverParams::from_array(decode(q)))
    }

    /// The normalised weights, written into `out`.
    pub fn weights(&self, out: &mut [f32; M]) {
        normalised_weights(&self.log_weights, out);
    }
}

fn normalised_weights<const M: usize>(log_w: &[f32; M], out: &mut [f32; M]) {
    let max = log_w.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for (o, &l) in out.iter_mut().zip(log_w) {
        *o = libm::expf(l - max);
        sum += *o;
    }
    if sum > 0.0 && sum.is_finite() {
        out.iter_mut().for_each(|w| *w /= sum);
    } else {
        out.iter_mut().for_each(|w| *w = 1.0 / M as f32);
    }
}

/// The last observation and its scene, if any: an `Option` spelled out so that "none" is all
/// zero bytes (an `Option<(Observation, Scene)>` marks `None` with a `2` in a `bool`'s niche,
/// which alone would move a `static` filter from `.bss` into `.data` and a copy into flash).
#[derive(Clone, Debug, PartialEq)]
struct Previous {
    pair: (Observation, Scene),
    valid: bool,
}

impl Previous {
    const NONE: Self = Self {
        pair: (Observation::EMPTY, Scene::EMPTY),
        valid: false,
    };

    fn as_ref(&self) -> Option<&(Observation, Scene)> {
        self.valid.then_some(&self.pair)
    }

    fn set(&mut self, obs: Observation, scene: Scene) {
        self.pair = (obs, scene);
        self.valid = true;
    }

    fn clear(&mut self) {
        self.valid = false;
    }
}

/// The factorised particle filter: `N_max` tracks of `M` particles.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleFilter<const M: usize> {
    tracks: [Track<M>; N_MAX],
    scratch: [Particle; M],
    previous: Previous,
    rng: Option<Rng>,
    seed: u64,
    sampler: Option<DriverSampler>,
    reseeds: u32,
}

/// The paper's filter: 500 particles per track.
pub type PaperFilter = ParticleFilter<500>;

impl<const M: usize> Default for ParticleFilter<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const M: usize> ParticleFilter<M> {
    /// An empty filter; `const`, so it can live in a `static`. Seed 0 until [`Self::reseed`].
    pub const fn new() -> Self {
        Self {
            tracks: [const { Track::EMPTY }; N_MAX],
            scratch: [[0; D]; M],
            previous: Previous::NONE,
            rng: None,
            seed: 0,
            sampler: None,
            reseeds: 0,
        }
    }

    /// Forgets every track and restarts the random stream from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.tracks.iter_mut().for_each(|t| t.active = false);
        self.previous.clear();
        self.seed = seed;
        self.rng = Some(Rng::with_stream(seed, 0xbe11ef));
        self.reseeds = 0;
    }

    /// The active tracks.
    pub fn tracks(&self) -> impl Iterator<Item = &Track<M>> {
        self.tracks.iter().filter(|t| t.active)
    }

    /// The track of vehicle `id`, if any.
    pub fn track(&self, id: u32) -> Option<&Track<M>> {
        self.tracks().find(|t| t.id == id)
    }

    /// How often a track was reseeded because every weight vanished.
    pub fn reseed_count(&self) -> u32 {
        self.reseeds
    }

    /// The scene of the last observation (vehicles in observation order), if any.
    pub fn last_scene(&self) -> Option<&Scene> {
        self.previous.as_ref().map(|(_, s)| s)
    }

    /// The most likely drivers for the vehicles of the last observation, in its order: the
    /// drivers the search assumes.
    pub fn most_likely_drivers(&self) -> Drivers {
        let mut d = Drivers::default();
        if let Some((obs, _)) = self.previous.as_ref() {
            for v in &obs.vehicles {
                let p = self
                    .track(v.id)
                    .map_or(DriverParams::NORMAL, Track::most_likely);
                let _ = d.push(p);
            }
        }
        d
    }

    /// Takes in one observation. Invalid input is refused and leaves the belief unchanged.
    ///
    /// Numbered frames ([`Observation::sequence`]) must follow each other: a repeated or
    /// backwards number is refused with [`Error::StaleObservation`]. After a gap (frames
    /// dropped), there is no one-step prediction to weigh the particles with, so this
    /// observation only re-anchors the tracks (they keep their particles and are updated again
    /// from the next consecutive frame); new vehicles get tracks as usual.
    pub fn observe(&mut self, obs: &Observation, model: &GenerativeModel) -> Result<(), Error> {
        let scene = obs.to_scene(model.params())?;
        let last = self.previous.as_ref().and_then(|(o, _)| o.sequence);
        let gap = match (last, obs.sequence) {
            (Some(l), Some(n)) if n <= l => return Err(Error::StaleObservation),
            (Some(l), Some(n)) => n - l > 1,
            _ => false,
        };
        let seed = self.seed;
        if self.sampler.is_none() {
            self.sampler = Some(DriverSampler::paper());
        }
        let mut rng = self
            .rng
            .take()
            .unwrap_or_else(|| Rng::with_stream(seed, 0xbe11ef));

        // Drivers of the previous scene, fixed before any track moves.
        let previous_drivers = self.most_likely_drivers();
        // Free the tracks of vehicles no longer observed before placing new ones, so a new
        // vehicle always finds a slot (at most N_max vehicles are observed, N_max slots exist).
        for t in self.tracks.iter_mut() {
            if t.active && !obs.vehicles.iter().any(|v| v.id == t.id) {
                t.active = false;
            }
        }
        let mut seen = [false; N_MAX];
        for (j, v) in obs.vehicles.iter().enumerate() {
            let slot = match self.tracks.iter().position(|t| t.active && t.id == v.id) {
                Some(s) => s,
                None => match self.tracks.iter().position(|t| !t.active) {
                    Some(s) => {
                        self.seed_track(s, v.id, &mut rng);
                        s
                    }
                    // Cannot happen: stale tracks were freed above, and an observation holds at
                    // most N_max vehicles with distinct ids. Never panic all the same.
                    None => continue,
                },
            };
            seen[slot] = true;
            let Some(observed) = scene.others.get(j) else {
                continue;
            };
            let prev_index = self
                .previous
                .as_ref()
                .filter(|_| !gap)
                .and_then(|(po, _)| po.vehicles.iter().position(|w| w.id == v.id));
            if let (Some(k), Some((_, prev_scene))) = (prev_index, self.previous.as_ref()) {
                let prev_scene = prev_scene.clone();
                self.update_track(
                    slot,
                    &prev_scene,
                    k + 1,
                    &previous_drivers,
                    observed,
                    model,
                    &mut rng,
                );
            }
            if let Some(t) = self.tracks.get_mut(slot) {
                t.observations = t.observations.saturating_add(1);
            }
        }
        for (t, s) in self.tracks.iter_mut().zip(seen) {
            if !s {
                t.active = false;
            }
        }
        self.previous.set(obs.clone(), scene);
        self.rng = Some(rng);
        Ok(())
    }

    fn seed_track(&mut self, slot: usize, id: u32, rng: &mut Rng) {
        let Some(sampler) = &self.sampler else { return };
        if let Some(t) = self.tracks.get_mut(slot) {
            t.id = id;
            t.active = true;
            t.observations = 0;
            for p in t.particles.iter_mut() {
                *p = encode(sampler.sample(rng).to_array());
            }
            t.log_weights = [0.0; M];
        }
    }

    /// Resample, predict, weight and roughen one track; `i` is the vehicle's index in
    /// `prev_scene` (1-based, 0 is the ego).
    #[allow(clippy::too_many_arguments)]
    fn update_track(
        &mut self,
        slot: usize,
        prev_scene: &Scene,
        i: usize,
        prev_drivers: &Drivers,
        observed: &crate::scene::VehicleState,
        model: &GenerativeModel,
        rng: &mut Rng,
    ) {
        let p = model.params();
        let Some(track) = self.tracks.get_mut(slot) else {
            return;
        };

        // 1. Low-variance resampling into the scratch buffer.
        let mut w = [0.0f32; M];
        normalised_weights(&track.log_weights, &mut w);
        let step = 1.0 / M as f32;
        let mut u = rng.uniform() * step;
        let (mut j, mut cum) = (0usize, w.first().copied().unwrap_or(0.0));
        for m in 0..M {
            while u > cum && j + 1 < M {
                j += 1;
                cum += w[j];
            }
            self.scratch[m] = track.particles[j];
            u += step;
        }
        track.particles = self.scratch;

        // 2–3. Predict and weight.
        // The vehicle's neighbourhood does not depend on its own driver: find it once per track
        // (MOBIL's surroundings on both sides, and the leader after each possible lateral
        // move), then evaluate every particle against it. The particles differ only in the
        // driver, so this is the same arithmetic as stepping a scene copy per particle.
        let me = *prev_scene.vehicle(i);
        let sides = mobil::both_sides(prev_scene, prev_drivers, p, i);
        let mut scene = prev_scene.clone();
        let mut after = |dir: Option<i8>| {
            let mut v = me;
            if let Some(dir) = dir {
                v.shift_lateral(dir);
            }
            *scene.vehicle_mut(i) = v;
            let leader = scene.leader(i, p).map(|l| Leader { gap: l.gap, v: l.v });
            (v.half_lane, leader)
        };
        // Where it can be after its lateral move: in place, half a lane right, half a lane left
        // (a vehicle between lanes moves on by ±1: observations are validated).
        let stay = after(None);
        let right = after(Some(-1));
        let left = after(Some(1));
        let inv_two_var = 1.0 / (2.0 * p.sigma_vel * p.sigma_vel).max(1e-12);
        let ln_gamma_lane = libm::logf(GAMMA_LANE);
        let mut max_log = f32::NEG_INFINITY;
        // The particles' mean for step 4, summed here in the same order as a pass of its own
        // would (the same bits) while each particle is decoded anyway: one decoding less per
        // particle.
        let mut mean = [0.0f32; D];
        // Everything but the noise is a function of the particle alone: a copy of the particle
        // before it keeps that one's values (the module doc's "Work").
        let (mut share, mut predicted_lane, mut a_idm) = ([0.0f32; D], stay.0, 0.0f32);
        let mut before: Option<&Particle> = None;
        for (k, q) in track.particles.iter().enumerate() {
            if !before.is_some_and(|b| same(b, q)) {
                let part = decode(q);
                // One square root per particle for its three IDM evaluations (idm::Driver).
                let driver = idm::Driver::new(DriverParams::from_array(part));
                let dir = if me.is_between_lanes() {
                    Some(me.lane_change)
                } else {
                    mobil::decide_with(&sides, &driver)
                };
                let (lane, leader) = match dir.map(i8::signum) {
                    Some(-1) => right,
                    Some(1) => left,
                    _ => stay,
                };
                share = part.map(|x| x / M as f32);
                predicted_lane = lane;
                a_idm = driver.acceleration(me.v, leader);
            }
            before = Some(q);
            for d in 0..D {
                mean[d] += share[d];
            }
            let a = a_idm + p.sigma_vel / p.dt * rng.normal();
            let (_, v_pred) = integrate(me.v, a.max(-p.b_max), p.dt);
            let dv = observed.v - v_pred;
            let mut log_w = -dv * dv * inv_two_var;
            if predicted_lane != observed.half_lane {
                log_w += ln_gamma_lane;
            }
            if !log_w.is_finite() {
                log_w = f32::NEG_INFINITY;
            }
            track.log_weights[k] = log_w;
            max_log = max_log.max(log_w);
        }
        if max_log.is_nan() || max_log <= LN_MIN_WEIGHT {
            // Every weight is zero in f32: nothing here explains the observation.
            self.reseeds = self.reseeds.saturating_add(1);
            let id = track.id;
            let obs_count = track.observations;
            self.seed_track(slot, id, rng);
            if let Some(t) = self.tracks.get_mut(slot) {
                t.observations = obs_count;
            }
            return;
        }
        track.log_weights.iter_mut().for_each(|l| *l -= max_log);

        // 4. Roughen every tenth particle from a random offset.
        let (lo, hi) = bounds();
        let mut var = [0.0f32; D];
        let mut terms = [0.0f32; D];
        let mut before: Option<&Particle> = None;
        for q in &track.particles {
            if !before.is_some_and(|b| same(b, q)) {
                let part = decode(q);
                terms = core::array::from_fn(|d| {
                    let x = part[d] - mean[d];
                    x * x / (M.max(2) - 1) as f32
                });
            }
            before = Some(q);
            for d in 0..D {
                var[d] += terms[d];
            }
        }
        let offset = rng.below(ROUGHEN_EVERY as u32) as usize;
        // The spread is the same for every roughened particle: one square root per parameter,
        // not one per particle and parameter (`libm::sqrtf` is software on the Cortex-M4F).
        let sd = var.map(|v| ROUGHEN_SCALE * libm::sqrtf(v));
        let mut k = offset;
        while k < M {
            let mut part = decode(&track.particles[k]);
            for d in 0..D {
                part[d] = (part[d] + sd[d] * rng.normal()).clamp(lo[d], hi[d]);
            }
            track.particles[k] = encode(part);
            k += ROUGHEN_EVERY;
        }
    }
}

/// `a == b`, without an early exit: on the Cortex-M4F the array comparison is a `memcmp` call,
/// which costs more than it saves here.
#[inline(always)]
fn same(a: &Particle, b: &Particle) -> bool {
    let word = |q: &Particle, i: usize| q[2 * i] as u32 | (q[2 * i + 1] as u32) << 16;
    (0..D / 2).fold(0, |diff, i| diff | (word(a, i) ^ word(b, i))) == 0
}

/// Per-parameter lower and upper ends of the timid–aggressive range.
fn bounds() -> ([f32; D], [f32; D]) {
    let (t, a) = (
        DriverParams::TIMID.to_array(),
        DriverParams::AGGRESSIVE.to_array(),
    );
    (
        core::array::from_fn(|d| t[d].min(a[d])),
        core::array::from_fn(|d| t[d].max(a[d])),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_compares_every_parameter() {
        let a = encode(DriverParams::NORMAL.to_array());
        assert!(same(&a, &a.clone()));
        for d in 0..D {
            let mut b = a;
            b[d] ^= 1 << (d % 16);
            assert!(!same(&a, &b), "parameter {d}");
        }
    }

    #[test]
    fn fixed_point_particles_round_trip_within_resolution() {
        let (lo, hi) = bounds();
        for x in [
            DriverParams::TIMID.to_array(),
            DriverParams::AGGRESSIVE.to_array(),
            DriverParams::NORMAL.to_array(),
        ] {
            let back = decode(&encode(x));
            for d in 0..D {
                let resolution = (hi[d] - lo[d]) / FULL_SCALE;
                assert!(
                    (back[d] - x[d]).abs() <= resolution,
                    "{d}: {} vs {}",
                    back[d],
                    x[d]
                );
            }
        }
        // Out of range and NaN land on the range's ends, never outside.
        let q = encode([f32::NAN, 1e9, -1e9, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let back = decode(&q);
        assert_eq!(back[0], lo[0]);
        assert_eq!(back[1], hi[1]);
        assert_eq!(back[2], lo[2]);
    }
}
