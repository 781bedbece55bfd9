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
        reseeds: 0,
    };
    for _ in 0..model.params().episode_steps {
        let obs = sensor::observe(&scene, model.params());
        filter.observe(&obs, model)?;
        let mut sq = [0.0f64; DriverParams::COUNT];
        let mut n = 0;
        for v in &obs.vehicles {
            let (Some(track), Some(truth)) =
                (filter.track(v.id), drivers.others.get(v.id as usize - 1))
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
    trace.reseeds = filter.reseed_count();
    Ok(trace)
}

/// An SVG line chart of the per-step RMSE of every parameter.
pub fn error_svg(trace: &BeliefTrace, dt: f32, title: &str) -> String {
    use std::fmt::Write;
    let (w, h, left, top) = (760.0, 380.0, 60.0, 40.0);
    let (pw, ph) = (w - left - 150.0, h - top - 50.0);
    let steps = trace.rmse_by_step.len().max(2);
    let y_max = 0.6;
    let sx = |k: usize| left + k as f64 / (steps - 1) as f64 * pw;
    let sy = |e: f64| top + ph - (e.min(y_max) / y_max) * ph;
    let colours = [
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    ];
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{left}" y="20" font-size="14">{title}</text>"#
    );
    let _ = writeln!(
        svg,
        r#"<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    for k in 0..=6 {
        let e = k as f64 * 0.1;
        let _ = writeln!(
            svg,
            r#"<text x="{}" y="{}" text-anchor="end">{e:.1}</text>"#,
            left - 6.0,
            sy(e) + 4.0
        );
    }
    let t_end = (steps - 1) as f64 * dt as f64;
    for k in 0..=5 {
        let t = t_end * k as f64 / 5.0;
        let x = left + pw * k as f64 / 5.0;
        let _ = writeln!(
            svg,
            r#"<text x="{x}" y="{}" text-anchor="middle">{t:.0}</text>"#,
            top + ph + 16.0
        );
    }
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="{}" text-anchor="middle">time (s)</text>"#,
        left + pw / 2.0,
        top + ph + 34.0
    );
    let _ = writeln!(
        svg,
        r#"<text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">normalised RMSE of the most likely particle</text>"#,
        top + ph / 2.0,
        top + ph / 2.0
    );
    for (j, name) in PARAMETER_NAMES.iter().enumerate() {
        let pts: Vec<String> = trace
            .rmse_by_step
            .iter()
            .enumerate()
            .map(|(k, e)| format!("{:.1},{:.1}", sx(k), sy(e[j])))
            .collect();
        let _ = writeln!(
            svg,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="1.5"/>"#,
            pts.join(" "),
            colours[j]
        );
        let ly = top + 10.0 + 18.0 * j as f64;
        let _ = writeln!(
            svg,
            r#"<line x1="{}" y1="{ly}" x2="{}" y2="{ly}" stroke="{}" stroke-width="2"/><text x="{}" y="{}">{name}</text>"#,
            left + pw + 15.0,
            left + pw + 35.0,
            colours[j],
            left + pw + 40.0,
            ly + 4.0
        );
    }
    let _ = writeln!(svg, "</svg>");
    svg
}
