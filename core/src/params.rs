//! Every constant of the paper's model, in one place.
//!
//! [`Params::default()`] is the paper's Table of model and episode parameters as resolved by
//! MODEL.md §2–3 — the [`Preset::PaperText`] model; [`Params::preset`] gives either preset, the
//! other being [`Preset::Authors`], the behaviour of the authors' own simulator (MODEL.md §8); [`DriverParams::NORMAL`], [`DriverParams::TIMID`] and [`DriverParams::AGGRESSIVE`] are
//! its IDM/MOBIL driver table. Nothing else in the crate hard-codes a model number.

use crate::error::{Error, Quantity, check_range};

/// The eight parameters of one IDM/MOBIL driver (paper Table "IDM and MOBIL model parameters").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverParams {
    /// Desired (set) speed `v_set` (m/s).
    pub v_set: f32,
    /// Desired time gap `T_set` (s).
    pub t_set: f32,
    /// Minimum gap distance `d0` (m).
    pub d0: f32,
    /// Maximal acceleration `a` (m/s²).
    pub a: f32,
    /// Desired deceleration `b` (m/s²).
    pub b: f32,
    /// MOBIL politeness factor `p`.
    pub politeness: f32,
    /// MOBIL changing threshold `a_th` (m/s²).
    pub a_threshold: f32,
    /// MOBIL maximum safe deceleration `b_safe` (m/s²).
    pub b_safe: f32,
}

impl DriverParams {
    /// Number of parameters, the dimension of the copula and of a belief particle.
    pub const COUNT: usize = 8;

    /// The "normal" driver; the ego's ACC uses it.
    pub const NORMAL: Self = Self::from_array([25.0, 1.5, 2.0, 1.4, 2.0, 0.05, 0.1, 2.0]);
    /// The "timid" end of the driver range.
    pub const TIMID: Self = Self::from_array([19.4, 2.0, 4.0, 0.8, 1.0, 0.1, 0.2, 1.0]);
    /// The "aggressive" end of the driver range.
    pub const AGGRESSIVE: Self = Self::from_array([30.6, 1.0, 0.0, 2.0, 3.0, 0.0, 0.0, 3.0]);

    /// The parameters in table order `[v_set, T_set, d0, a, b, p, a_th, b_safe]`.
    pub const fn to_array(&self) -> [f32; Self::COUNT] {
        [
            self.v_set,
            self.t_set,
            self.d0,
            self.a,
            self.b,
            self.politeness,
            self.a_threshold,
            self.b_safe,
        ]
    }

    /// Builds the parameters from table order `[v_set, T_set, d0, a, b, p, a_th, b_safe]`.
    pub const fn from_array(p: [f32; Self::COUNT]) -> Self {
        Self {
            v_set: p[0],
            t_set: p[1],
            d0: p[2],
            a: p[3],
            b: p[4],
            politeness: p[5],
            a_threshold: p[6],
            b_safe: p[7],
        }
    }

    /// Where this driver lies between timid (0) and aggressive (1), averaged over the eight
    /// parameters; what the renderer colours a vehicle by.
    pub fn aggressiveness(&self) -> f32 {
        let (p, t, g) = (
            self.to_array(),
            Self::TIMID.to_array(),
            Self::AGGRESSIVE.to_array(),
        );
        let mut sum = 0.0;
        for j in 0..Self::COUNT {
            sum += ((p[j] - t[j]) / (g[j] - t[j])).clamp(0.0, 1.0);
        }
        sum / Self::COUNT as f32
    }

    /// Checks that the parameters are finite and physically meaningful.
    ///
    /// The accepted ranges are wider than timid–aggressive on purpose, so scenarios can use
    /// drivers outside the paper's distribution: speeds in (0, 60] m/s, time gaps in (0, 10] s,
    /// `d0` in [0, 50] m, `a`, `b`, `b_safe` in (0, 20] m/s², `p` in [0, 1], `a_th` in [0, 5] m/s².
    pub fn validate(&self) -> Result<(), Error> {
        let q = Quantity::DriverParameter;
        check_range(self.v_set, 1e-3, 60.0, q)?;
        check_range(self.t_set, 1e-3, 10.0, q)?;
        check_range(self.d0, 0.0, 50.0, q)?;
        check_range(self.a, 1e-3, 20.0, q)?;
        check_range(self.b, 1e-3, 20.0, q)?;
        check_range(self.politeness, 0.0, 1.0, q)?;
        check_range(self.a_threshold, 0.0, 5.0, q)?;
        check_range(self.b_safe, 1e-3, 20.0, q)
    }
}

/// Which model the constants and the switched behaviours describe (MODEL.md §8).
///
/// The two differ in numbers (sensor range, warm-up, ACC start) held in [`Params`], and in
/// behaviours that branch on [`Params::preset`]: the surrounding vehicles' acceleration noise,
/// MOBIL's gap check, politeness and ties, the ego's lane-change pruning and time gap after a
/// change, the reward of a failed exit, and the initial-state generation (host).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Preset {
    /// The model as the paper's text and tables describe it (this project's model before M9);
    /// its committed results reproduce bit for bit.
    #[default]
    PaperText = 0,
    /// The model of the authors' code (`carljohanhoel/Multilane.jl` at f1f2b93), which produced
    /// the paper's tables.
    Authors = 1,
}

impl Preset {
    /// Both presets, in CLI order.
    pub const ALL: [Self; 2] = [Self::Authors, Self::PaperText];

    /// Lower-case name, as used by the CLI (`--model`).
    pub const fn name(self) -> &'static str {
        match self {
            Preset::PaperText => "paper-text",
            Preset::Authors => "authors",
        }
    }

    /// The preset named `name` ([`Self::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// How one step of the generative model updates the traffic (MODEL.md §2 and §7).
///
/// Both orders give every vehicle the same rules (MOBIL, IDM, noise); they differ in which
/// state a vehicle's lane change and acceleration are computed from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum TrafficUpdate {
    /// This project's order (both presets): the ego's action moves it first, then each
    /// surrounding car in index order asks MOBIL and moves at once, seeing every move before
    /// its own; the accelerations are computed on the lateral configuration after the moves.
    #[default]
    Sequential = 0,
    /// The authors' order (`no_crash_model.jl`, `generate_s`): every lane change and
    /// acceleration, the ego's included, is computed from the state before the step; then
    /// their conflict rule keeps the rear one of two nearby cars that start a change in the
    /// same step in its lane ([`crate::model`]); then every vehicle moves. `authors` only
    /// ([`Params::validate`] refuses it on `paper-text`, whose ego sets its time gap after its
    /// move). Not on in the `authors` preset yet: its networks and every committed `authors`
    /// result were produced with [`Self::Sequential`]; `zerodrive eval --traffic-update
    /// simultaneous` measures it and `zerodrive train --traffic-update simultaneous` trains in
    /// it (RESULTS.md, M9 item 3).
    Simultaneous = 1,
}

impl TrafficUpdate {
    /// Both orders.
    pub const ALL: [Self; 2] = [Self::Sequential, Self::Simultaneous];

    /// Lower-case name, as used by the CLI (`--traffic-update`) and stored in a training run's
    /// options and an evaluation's summary.
    pub const fn name(self) -> &'static str {
        match self {
            TrafficUpdate::Sequential => "sequential",
            TrafficUpdate::Simultaneous => "simultaneous",
        }
    }

    /// The order named `name` ([`Self::name`]).
    ///
    /// ```
    /// use zerodrive_core::TrafficUpdate;
    /// for u in TrafficUpdate::ALL {
    ///     assert_eq!(TrafficUpdate::from_name(u.name()), Some(u));
    /// }
    /// assert_eq!(TrafficUpdate::from_name("sideways"), None);
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|u| u.name() == name)
    }
}

/// The constants of the traffic model, the ego's ACC, the reward and the episodes (MODEL.md §2–3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// The model these constants belong to; switches the behaviours listed at [`Preset`].
    pub preset: Preset,
    /// Decision interval and integration step `Δt` (s).
    pub dt: f32,
    /// Speed-noise scale of surrounding vehicles `σ_vel` (m/s); the noise term is `(σ_vel/Δt)·w`.
    pub sigma_vel: f32,
    /// Maximum braking of any vehicle `b_max` (m/s², positive).
    pub b_max: f32,
    /// Speed desired by the strategic layer `v_des` (m/s); also the ACC's upper set speed.
    pub v_des: f32,
    /// Discount factor `γ`.
    pub gamma: f32,
    /// Sensor range `x_sensor` (m).
    pub x_sensor: f32,
    /// Longitudinal position of the exit, from the ego's start `x_exit` (m).
    pub x_exit: f32,
    /// Length of the ego truck (m).
    pub ego_length: f32,
    /// Length of a surrounding car (m).
    pub car_length: f32,
    /// Hardest IDM braking a lane change may demand of the ego or its new follower `a_min` (m/s²,
    /// negative).
    pub a_min: f32,
    /// Smallest bumper gap to the new leader and follower for an ego lane change (m).
    pub min_lane_change_gap: f32,
    /// Reward added when the ego initiates or reverses a lane change `c_lc`.
    pub c_lane_change: f32,
    /// Smallest ACC time gap `T_min` (s).
    pub t_set_min: f32,
    /// Largest ACC time gap `T_max` (s).
    pub t_set_max: f32,
    /// ACC time-gap step `ΔT_set` (s).
    pub t_set_step: f32,
    /// Smallest ACC set speed (m/s).
    pub v_set_min: f32,
    /// ACC set-speed step `Δv_set` (m/s).
    pub v_set_step: f32,
    /// Correlation `ρ` of the Gaussian copula that draws random drivers.
    pub copula_rho: f32,
    /// Ego speed when the initial-state generation starts `v_x,0` (m/s).
    pub ego_initial_speed: f32,
    /// Steps of the initial-state generation `n_init`.
    pub n_init: u32,
    /// Distance behind/ahead of the ego at which new vehicles are inserted (m).
    pub insert_distance: f32,
    /// Steps of a continuous-case episode, and the step cap of an exit-case episode.
    pub episode_steps: u32,
    /// Smallest bumper gap a noisy surrounding vehicle may leave to its leader after a step (m):
    /// the cap that keeps the speed noise from creating collisions (MODEL.md §2).
    pub noise_min_gap: f32,
    /// Minimum gap `d0` of the ego's ACC (m); the ACC's other fixed IDM parameters are the normal
    /// driver's.
    pub acc_d0: f32,
    /// Set time gap the ACC starts an episode with (s); its set speed starts at `v_des`.
    pub acc_initial_t_set: f32,
    /// Which state a step computes the lane changes and accelerations from.
    pub traffic_update: TrafficUpdate,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            preset: Preset::PaperText,
            dt: 0.75,
            sigma_vel: 0.5,
            b_max: 8.0,
            v_des: 25.0,
            gamma: 0.95,
            x_sensor: 100.0,
            x_exit: 1000.0,
            ego_length: 12.0,
            car_length: 4.8,
            a_min: -7.0,
            min_lane_change_gap: 4.8,
            c_lane_change: -0.03,
            t_set_min: 0.5,
            t_set_max: 2.5,
            t_set_step: 1.0,
            v_set_min: 15.0,
            v_set_step: 2.0,
            copula_rho: 0.75,
            ego_initial_speed: 20.0,
            n_init: 200,
            insert_distance: 300.0,
            episode_steps: 200,
            noise_min_gap: 0.5,
            acc_d0: DriverParams::NORMAL.d0,
            acc_initial_t_set: DriverParams::NORMAL.t_set,
            traffic_update: TrafficUpdate::Sequential,
        }
    }
}

impl Params {
    /// Every constant zero: not a valid model (`validate` refuses it), only the placeholder of a
    /// controller not yet configured, which must be all zero bytes to sit in `.bss`.
    pub(crate) const ZEROED: Self = Self {
        preset: Preset::PaperText,
        dt: 0.0,
        sigma_vel: 0.0,
        b_max: 0.0,
        v_des: 0.0,
        gamma: 0.0,
        x_sensor: 0.0,
        x_exit: 0.0,
        ego_length: 0.0,
        car_length: 0.0,
        a_min: 0.0,
        min_lane_change_gap: 0.0,
        c_lane_change: 0.0,
        t_set_min: 0.0,
        t_set_max: 0.0,
        t_set_step: 0.0,
        v_set_min: 0.0,
        v_set_step: 0.0,
        copula_rho: 0.0,
        ego_initial_speed: 0.0,
        n_init: 0,
        insert_distance: 0.0,
        episode_steps: 0,
        noise_min_gap: 0.0,
        acc_d0: 0.0,
        acc_initial_t_set: 0.0,
        traffic_update: TrafficUpdate::Sequential,
    };

    /// The constants of `preset` for `case`.
    ///
    /// [`Preset::Authors`] differs from the paper's text in: sensor range 200 m (`parameters.jl`;
    /// the text says 100 m), warm-up of 150 steps (continuous) or 250 (exit) from an ego at
    /// 25 m/s (`parameters.jl`, `relax.jl`), and an ACC with `d0 = 0` that starts at
    /// `T_set = 2.5 s` (`ACC.jl`'s `ACCParam` defaults).
    pub fn preset(preset: Preset, case: crate::model::Case) -> Self {
        let text = Self::default();
        match preset {
            Preset::PaperText => text,
            Preset::Authors => Self {
                preset,
                x_sensor: 200.0,
                ego_initial_speed: 25.0,
                n_init: match case {
                    crate::model::Case::Continuous => 150,
                    crate::model::Case::Exit => 250,
                },
                acc_d0: 0.0,
                acc_initial_t_set: text.t_set_max,
                ..text
            },
        }
    }

    /// Whether the authors' behaviours are switched on.
    pub const fn authors(&self) -> bool {
        matches!(self.preset, Preset::Authors)
    }

    /// The ACC's setpoint at the start of an episode.
    pub fn initial_acc(&self) -> crate::scene::AccState {
        crate::scene::AccState {
            v_set: self.v_des,
            t_set: self.acc_initial_t_set,
        }
    }

    /// The terminal reward for reaching the exit in the rightmost lane, `γ/(1−γ)` (paper Sect.
    /// "Reward model").
    pub fn exit_reward(&self) -> f32 {
        self.gamma / (1.0 - self.gamma)
    }

    /// The largest possible value, `Q_max = 1/(1−γ)`.
    pub fn q_max(&self) -> f32 {
        1.0 / (1.0 - self.gamma)
    }

    /// Checks every constant for finiteness and a meaningful range.
    pub fn validate(&self) -> Result<(), Error> {
        let q = Quantity::ModelParameter;
        check_range(self.dt, 1e-3, 10.0, q)?;
        check_range(self.sigma_vel, 0.0, 10.0, q)?;
        check_range(self.b_max, 1e-3, 50.0, q)?;
        check_range(self.v_des, 1e-3, 60.0, q)?;
        check_range(self.gamma, 0.0, 0.999, q)?;
        check_range(self.x_sensor, 0.0, 1e4, q)?;
        check_range(self.x_exit, 0.0, 1e5, q)?;
        check_range(self.ego_length, 0.1, 50.0, q)?;
        check_range(self.car_length, 0.1, 50.0, q)?;
        check_range(self.a_min, -50.0, 0.0, q)?;
        check_range(self.min_lane_change_gap, 0.0, 100.0, q)?;
        check_range(self.c_lane_change, -10.0, 10.0, q)?;
        check_range(self.t_set_min, 1e-3, 10.0, q)?;
        check_range(self.t_set_max, self.t_set_min, 10.0, q)?;
        check_range(self.t_set_step, 1e-3, 10.0, q)?;
        check_range(self.v_set_min, 0.0, self.v_des, q)?;
        check_range(self.v_set_step, 1e-3, 60.0, q)?;
        check_range(self.copula_rho, -1.0 / 7.0 + 1e-3, 0.999, q)?;
        check_range(self.ego_initial_speed, 0.0, 60.0, q)?;
        check_range(self.insert_distance, 0.0, 1e4, q)?;
        check_range(self.noise_min_gap, 0.0, 10.0, q)?;
        check_range(self.acc_d0, 0.0, 50.0, q)?;
        check_range(self.acc_initial_t_set, self.t_set_min, self.t_set_max, q)?;
        if self.traffic_update == TrafficUpdate::Simultaneous && !self.authors() {
            return Err(Error::OutOfRange(q));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_tables_and_valid() {
        let p = Params::default();
        assert!(p.validate().is_ok());
        assert!((p.exit_reward() - 19.0).abs() < 1e-4);
        assert!((p.q_max() - 20.0).abs() < 1e-4);
        for d in [
            DriverParams::NORMAL,
            DriverParams::TIMID,
            DriverParams::AGGRESSIVE,
        ] {
            assert!(d.validate().is_ok());
            assert_eq!(DriverParams::from_array(d.to_array()), d);
        }
        assert_eq!(DriverParams::TIMID.aggressiveness(), 0.0);
        assert_eq!(DriverParams::AGGRESSIVE.aggressiveness(), 1.0);
    }

    #[test]
    fn bad_parameters_are_typed_errors() {
        let mut d = DriverParams::NORMAL;
        d.a = f32::NAN;
        assert_eq!(
            d.validate(),
            Err(Error::NonFinite(Quantity::DriverParameter))
        );
        d.a = -1.0;
        assert_eq!(
            d.validate(),
            Err(Error::OutOfRange(Quantity::DriverParameter))
        );
        let p = Params {
            dt: f32::INFINITY,
            ..Params::default()
        };
        assert_eq!(
            p.validate(),
            Err(Error::NonFinite(Quantity::ModelParameter))
        );
        let p = Params {
            gamma: 1.0,
            ..Params::default()
        };
        assert_eq!(
            p.validate(),
            Err(Error::OutOfRange(Quantity::ModelParameter))
        );
    }
}
