//! `zerodrive demo`: the deployed configuration at a glance — MCTS/NN on the weights baked into
//! the core (int8) with the particle filter, against IDM/MOBIL, on a handful of exit-case
//! evaluation episodes and the `exit-special` scenario, plus one episode drawn as SVG; on one
//! model preset (the CLI's default: `authors`, the model that produced the paper's tables),
//! with the network trained on it.
//!
//! Sized to finish in well under two minutes on a 2-core machine; the full 100-episode numbers are
//! `zerodrive eval` and RESULTS.md.

use crate::Result;
use std::path::Path;

use zerodrive_core::{Case, GenerativeModel, Preset};

use crate::agents::{AgentKind, AgentOptions, BeliefMode, NetKind};
use crate::episode::{initial_state, run_from};
use crate::eval::evaluate;
use crate::render::episode_svg;
use crate::scenario::ScenarioKind;
use crate::seeds::episode_seed;

/// What the demo runs.
#[derive(Clone, Debug)]
pub struct DemoOptions {
    /// Exit-case evaluation episodes (the first ones of seed 1).
    pub episodes: usize,
    /// Runs of `exit-special` (seeds 0, 1, …).
    pub scenario_runs: u64,
    /// Search iterations per decision.
    pub iterations: u32,
    /// Model preset of the simulation, the search and the baked network.
    pub preset: Preset,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            episodes: 10,
            scenario_runs: 4,
            iterations: 2000,
            preset: Preset::Authors,
        }
    }
}

/// One row of the demo table.
struct Row {
    agent: String,
    success: f64,
    exit_time: Option<f64>,
    speed: f64,
    collisions: usize,
    special: (u64, u64),
}

/// Runs the demo, prints its table, and writes the SVG of episode 0 driven by MCTS/NN to `svg`.
pub fn run(opts: &DemoOptions, svg: &Path) -> Result<String> {
    let preset = opts.preset;
    let model = GenerativeModel::preset(preset, Case::Exit);
    let nn = AgentOptions {
        iterations: opts.iterations,
        belief: BeliefMode::Pf,
        net: NetKind::I8,
        weights: None,
        nodes: Default::default(),
    };
    let agents = [
        (
            AgentKind::MctsNn,
            "mcts-nn (int8, particle filter)",
            nn.clone(),
        ),
        (AgentKind::IdmMobil, "idm-mobil", AgentOptions::default()),
    ];
    let scenario = ScenarioKind::ExitSpecial.build_with(preset)?;
    let mut rows = Vec::new();
    for (kind, name, o) in &agents {
        let make = || {
            kind.build_opts(o, preset, Case::Exit)
                .unwrap_or_else(|_| kind.build())
        };
        let s = evaluate(&model, name, make, opts.episodes, 1, true)?;
        let mut solved = 0;
        for seed in 0..opts.scenario_runs {
            let mut a = make();
            solved += scenario.run(a.as_mut(), seed)?.solved as u64;
        }
        rows.push(Row {
            agent: name.to_string(),
            success: s.success_rate.unwrap_or(0.0),
            exit_time: s.mean_exit_time_s.flatten(),
            speed: s.mean_speed,
            collisions: s.collisions,
            special: (solved, opts.scenario_runs),
        });
    }
    let es = episode_seed(1, 0);
    let (scene, drivers) = initial_state(Case::Exit, model.params(), es);
    let mut a = AgentKind::MctsNn.build_opts(&nn, preset, Case::Exit)?;
    let r = run_from(&model, a.as_mut(), scene.clone(), &drivers, es, true)?;
    let title = format!(
        "exit case, mcts-nn (int8, particle filter), evaluation episode 0: {}",
        if r.success {
            "exit reached"
        } else {
            "exit missed"
        }
    );
    std::fs::write(
        svg,
        episode_svg(Case::Exit, model.params(), &scene, &drivers, &r, &title),
    )
    .map_err(|e| format!("cannot write {}: {e}", svg.display()))?;

    let mut t = format!(
        "model {}: exit case, first {} evaluation episodes (seed 1), n = {}; exit-special, seeds 0–{}\n\n",
        preset.name(),
        opts.episodes,
        opts.iterations,
        opts.scenario_runs.saturating_sub(1)
    );
    t += &format!(
        "{:<34} {:>12} {:>14} {:>12} {:>10} {:>13}\n",
        "agent", "exit reached", "time to exit", "mean speed", "collisions", "exit-special"
    );
    for r in &rows {
        t += &format!(
            "{:<34} {:>11.0}% {:>14} {:>10.2} m/s {:>8} {:>10}/{}\n",
            r.agent,
            r.success * 100.0,
            r.exit_time.map_or("–".into(), |x| format!("{x:.1} s")),
            r.speed,
            r.collisions,
            r.special.0,
            r.special.1
        );
    }
    Ok(t)
}
