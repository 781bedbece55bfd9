//! Runs the particle filter along one episode and measures how well it estimates the drivers.
//!
//! The ego is driven by an agent (IDM/MOBIL by default); after every step the sensor's
//! observation goes into a [`PaperFilter`], and for every tracked vehicle the most likely
//! particle is compared with the true parameters. Errors are normalised by the timid–aggressive
//! range of each parameter, so 0 is exact and a random guess from the prior is about 1/3 off.

use serde::Serialize;
use zerodrive_core::belief::PaperFilter;
use zerodrive_core::{DriverParams, Error, GenerativeModel};

use crate::agents::{Agent, AgentInput};
use crate::episode::initial_state;
use crate::seeds::{self, Stream};
use crate::sensor;

/// The parameter names in table order.
pub const PARAMETER_NAMES: [&str; DriverParams::COUNT] =
    ["v_set", "T_set", "d0", "a", "b", "p", "a_th", "b_safe"];

/// Estimation errors over one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BeliefTrace {
    /// Per step: RMSE over the tracked vehicles of the normalised error, per parameter.
    pub rmse_by_step: Vec<[f64; DriverParams::COUNT]>,
    /// Per step: number of tracked vehicles.
    pub tracks_by_step: Vec<usize>,
    /// By track age (index 0 = first observation of a vehicle): mean over vehicles of the
    /// absolute normalised error, per parameter.
    pub mean_abs_error_by_age: Vec<[f64; DriverParams::COUNT]>,
    /// By track age: how many vehicles reached that age.
    pub vehicles_by_age: Vec<usize>,
    /// By track age, per parameter: the 25 %, 50 % and 75 % quantiles over vehicles of the
    /// absolute normalised error (the spread the figure draws).
    pub abs_error_quartiles_by_age: Vec<[[f64; 3]; DriverParams::COUNT]>,
    /// Tracks reseeded because every weight vanished.
    pub reseeds: u32,
}

/// Normalised errors of `estimate` against `truth`.
pub fn normalised_error(
    estimate: &DriverParams,
    truth: &DriverParams,
) -> [f64; DriverParams::COUNT] {
    let (e, t) = (estimate.to_array(), truth.to_array());
    let (lo, hi) = (
        DriverParams::TIMID.to_array(),
        DriverParams::AGGRESSIVE.to_array(),
    );
    core::array::from_fn(|j| ((e[j] - t[j]) / (hi[j] - lo[j])).abs() as f64)
}

/// Runs one episode of `model`'s case from seed `episode_seed` with `agent` driving.
pub fn run_belief_episode(
    model: &GenerativeModel,
    agent: &mut dyn Agent,
    episode_seed: u64,
) -> Result<BeliefTrace, Error> {
    let (mut scene, drivers) = initial_state(model.case(), model.params(), episode_seed);
    let mut traffic = seeds::rng(episode_seed, Stream::Traffic);
    let mut filter = Box::new(PaperFilter::new());
    filter.reseed(episode_seed ^ Stream::Agent as u64);
    agent.reset(episode_seed);
    let mut trace = BeliefTrace {
        rmse_by_step: Vec::new(),
        tracks_by_step: Vec::new(),
        mean_abs_error_by_age: Vec::new(),
        vehicles_by_age: Vec::new(),
        abs_error_quartiles_by_age: Vec::new(),
        reseeds: 0,
    };
    // Every vehicle's error at every age, for the quantiles.
    let mut samples_by_age: Vec<Vec<[f64; DriverParams::COUNT]>> = Vec::new();
    for _ in 0..model.params().episode_steps {
        let obs = sensor::observe(&scene, model.params());
        filter.observe(&obs, model)?;
        let mut sq = [0.0f64; DriverParams::COUNT];
        let mut n = 0;
        for v in &obs.vehicles {
            let (Some(track), Some(truth)) = (filter.track(v.id), drivers.get(v.id as usize - 1))
            else {
                continue;
            };
            let err = normalised_error(&track.most_likely(), truth);
            let age = track.observations() as usize - 1;
            if trace.mean_abs_error_by_age.len() <= age {
                trace
                    .mean_abs_error_by_age
                    .resize(age + 1, [0.0; DriverParams::COUNT]);
                trace.vehicles_by_age.resize(age + 1, 0);
            }
            for j in 0..DriverParams::COUNT {
                sq[j] += err[j] * err[j];
                trace.mean_abs_error_by_age[age][j] += err[j];
            }
            trace.vehicles_by_age[age] += 1;
            if samples_by_age.len() <= age {
                samples_by_age.resize(age + 1, Vec::new());
            }
            samples_by_age[age].push(err);
            n += 1;
        }
        trace
            .rmse_by_step
            .push(sq.map(|s| if n > 0 { (s / n as f64).sqrt() } else { 0.0 }));
        trace.tracks_by_step.push(n);

        let legal = model.legal_actions(&scene, &drivers)?;
        let action = agent.act(&AgentInput {
            scene: &scene,
            drivers: &drivers,
            model,
            legal,
        });
        if model
            .step(&mut scene, &drivers, action, &mut traffic)?
            .terminal
        {
            break;
        }
    }
    for (sums, &count) in trace
        .mean_abs_error_by_age
        .iter_mut()
        .zip(&trace.vehicles_by_age)
    {
        sums.iter_mut().for_each(|s| *s /= count.max(1) as f64);
    }
    trace.abs_error_quartiles_by_age = samples_by_age
        .iter()
        .map(|errs| core::array::from_fn(|j| quartiles(errs.iter().map(|e| e[j]).collect())))
        .collect();
    trace.reseeds = filter.reseed_count();
    Ok(trace)
}

/// The 25 %, 50 % and 75 % quantiles (linear interpolation) of `xs`; zeros if empty.
fn quartiles(mut xs: Vec<f64>) -> [f64; 3] {
    if xs.is_empty() {
        return [0.0; 3];
    }
    xs.sort_by(f64::total_cmp);
    let at = |q: f64| {
        let pos = q * (xs.len() - 1) as f64;
        let (i, f) = (pos.floor() as usize, pos.fract());
        let next = xs.get(i + 1).copied().unwrap_or(xs[i]);
        xs[i] + f * (next - xs[i])
    };
    [at(0.25), at(0.5), at(0.75)]
}

/// The error of a guess drawn from the prior (uniform on the range) against a true driver
/// also drawn from it: `E|U − V| = 1/3` of the range.
pub const PRIOR_GUESS_ERROR: f64 = 1.0 / 3.0;

/// The figure of a belief run: for each of the eight parameters, the absolute normalised error
/// of the most likely particle against the time since the vehicle was first seen — the median
/// over vehicles, the 25–75 % band, and the prior guess's 1/3 for reference. Ages with fewer than
/// `MIN_VEHICLES` vehicles are left out (their spread says little).
pub fn error_svg(trace: &BeliefTrace, dt: f32, title: &str) -> String {
    use std::fmt::Write;
    const MIN_VEHICLES: usize = 5;
    let ages = trace
        .vehicles_by_age
        .iter()
        .take_while(|&&n| n >= MIN_VEHICLES)
        .count()
        .max(2);
    let (cols, rows) = (4usize, 2usize);
    let (pw, ph, gap_x, gap_y, left, top) = (190.0, 130.0, 40.0, 62.0, 56.0, 66.0);
    let w = left + cols as f64 * (pw + gap_x);
    let h = top + rows as f64 * (ph + gap_y) + 20.0;
    let y_max = 0.6;
    let t_end = (ages - 1) as f64 * dt as f64;
    let t_step = [5.0, 10.0, 20.0, 30.0, 60.0, 120.0]
        .into_iter()
        .find(|s| t_end / s <= 5.0)
        .unwrap_or(300.0);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" font-family="sans-serif" font-size="11">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{left}" y="18" font-size="14">{title}</text>"#
    );
    let _ = writeln!(
        svg,
        r#"<text x="{left}" y="34" font-size="11">absolute error of the most likely particle as a fraction of the timid–aggressive range, against the time since the vehicle was first seen</text>"#
    );
    let _ = writeln!(
        svg,
        r#"<text x="{left}" y="48" font-size="11">line: median over the vehicles of the episode; band: 25–75 %; dashed: a guess drawn from the prior (1/3)</text>"#
    );
    for (j, name) in PARAMETER_NAMES.iter().enumerate() {
        let (c, r) = (j % cols, j / cols);
        let x0 = left + c as f64 * (pw + gap_x);
        let y0 = top + r as f64 * (ph + gap_y) + 14.0;
        let sx = |k: usize| x0 + k as f64 / (ages - 1) as f64 * pw;
        let st = |t: f64| x0 + t / t_end.max(1e-9) * pw;
        let sy = |e: f64| y0 + ph - (e.min(y_max) / y_max) * ph;
        let _ = writeln!(
            svg,
            r#"<text x="{x0}" y="{:.1}" font-size="12">{name}</text>"#,
            y0 - 4.0
        );
        let q = &trace.abs_error_quartiles_by_age;
        let upper: Vec<String> = (0..ages)
            .map(|k| format!("{:.1},{:.1}", sx(k), sy(q.get(k).map_or(0.0, |a| a[j][2]))))
            .collect();
        let lower: Vec<String> = (0..ages)
            .rev()
            .map(|k| format!("{:.1},{:.1}", sx(k), sy(q.get(k).map_or(0.0, |a| a[j][0]))))
            .collect();
        let _ = writeln!(
            svg,
            r#"<polygon points="{} {}" fill="rgb(120,160,220)" fill-opacity="0.45" stroke="none"/>"#,
            upper.join(" "),
            lower.join(" ")
        );
        let median: Vec<String> = (0..ages)
            .map(|k| format!("{:.1},{:.1}", sx(k), sy(q.get(k).map_or(0.0, |a| a[j][1]))))
            .collect();
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="rgb(20,60,150)" stroke-width="1.8"/>"#,
            median.join(" ")
        );
        let _ = writeln!(
            svg,
            r#"<line x1="{x0}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="rgb(200,80,40)" stroke-dasharray="5,4"/>"#,
            sy(PRIOR_GUESS_ERROR),
            x0 + pw,
            sy(PRIOR_GUESS_ERROR)
        );
        let _ = writeln!(
            svg,
            r#"<rect x="{x0}" y="{y0:.1}" width="{pw}" height="{ph}" fill="none" stroke="black" stroke-width="0.8"/>"#
        );
        for k in 0..=3 {
            let e = 0.2 * k as f64;
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{e:.1}</text>"#,
                x0 - 4.0,
                sy(e) + 4.0
            );
        }
        let mut t = 0.0;
        while t <= t_end + 1e-9 {
            let _ = writeln!(
                svg,
                r#"<line x1="{x:.1}" y1="{yb:.1}" x2="{x:.1}" y2="{:.1}" stroke="black" stroke-width="0.8"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{t:.0}</text>"#,
                y0 + ph + 4.0,
                y0 + ph + 16.0,
                x = st(t),
                yb = y0 + ph
            );
            t += t_step;
        }
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">seconds since first seen</text>"#,
            x0 + pw / 2.0,
            y0 + ph + 30.0
        );
    }
    let _ = writeln!(svg, "</svg>");
    svg
}
