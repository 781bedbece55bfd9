//! `zerodrive scenario`: one of the paper's hand-built situations, run with an agent over several
//! noise seeds.

use crate::*;

/// Options of `zerodrive scenario`.
#[derive(clap::Args)]
pub struct Args {
    /// Which scenario.
    #[arg(value_enum)]
    pub name: ScenarioKind,
    /// Agent.
    #[arg(long, value_enum)]
    pub agent: AgentKind,
    /// Seed of the first run's traffic noise (and agent stream); run k uses seed + k.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Runs, each with its own noise: one run of a noisy scenario proves little.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..))]
    pub runs: u64,
    /// Search iterations per decision (mcts, mcts-nn).
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub iterations: u32,
    /// What the search starts from (mcts, mcts-nn) [default: pf, the deployed configuration].
    #[arg(long, value_enum)]
    pub belief: Option<BeliefMode>,
    /// Forward pass of mcts-nn [default: i8, the deployed path].
    #[arg(long, value_enum)]
    pub net: Option<NetKind>,
    /// Weights file for mcts-nn instead of the weights baked into the core (e.g. an `authors`
    /// network from weights/authors/ with `--model authors`).
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Model preset.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Also draw the first run as SVG.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `zerodrive scenario`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        name,
        agent,
        seed,
        runs,
        iterations,
        belief,
        net,
        weights,
        model,
        out,
        json,
    } = a;

    let end = seed.checked_add(runs).ok_or("--seed + --runs overflows")?;
    refuse_inapplicable(
        agent,
        &[("--weights", weights.is_some(), |a| a == AgentKind::MctsNn)],
    )?;
    let opts = AgentOptions {
        weights,
        ..search_options(agent, iterations, belief, net)?
    };
    // Fail on a bad weights file before the first run.
    agent.build_opts(
        &opts,
        model.into(),
        name.build_with(model.into())?.model.case(),
    )?;
    run_scenario(name, model.into(), agent, seed..end, &opts, out, json)
}

fn run_scenario(
    name: ScenarioKind,
    preset: Preset,
    agent: AgentKind,
    seeds: std::ops::Range<u64>,
    opts: &AgentOptions,
    out: Option<PathBuf>,
    json: bool,
) -> Result<()> {
    let sc = name.build_with(preset)?;
    let p = sc.model.params();
    let (mut runs, mut solved) = (Vec::new(), 0usize);
    if !json && agent.is_search() {
        outln!("{}", describe_search(agent, opts));
    }
    let bar = zerodrive_sim::eval::progress_bar(seeds.end - seeds.start, "runs", true);
    bar.set_message(format!("{} ", name.name()));
    for seed in seeds.clone() {
        let mut a = agent.build_opts(opts, preset, sc.model.case())?;
        let o = sc.run(a.as_mut(), seed)?;
        let r = &o.result;
        solved += o.solved as usize;
        bar.inc(1);
        if !json {
            bar.suspend(|| {
                outln!(
                    "  seed {seed}: {} after {:.2} s; ego ends in lane {} at x = {:.1} m, mean speed {:.2} m/s",
                    if o.solved { "solved" } else { "not solved" },
                    r.duration_s(p),
                    r.final_scene.ego.y(),
                    r.final_scene.ego.x,
                    r.mean_speed()
                )
            });
        }
        runs.push(serde_json::json!({
            "seed": seed, "solved": o.solved, "time_s": r.duration_s(p),
            "final_lane": r.final_scene.ego.y(), "final_x": r.final_scene.ego.x,
            "mean_speed": r.mean_speed(), "collision": r.ego_collision,
        }));
        if let (Some(path), true) = (&out, seed == seeds.start) {
            let who = if agent.is_search() {
                describe_search(agent, opts)
            } else {
                format!("agent {}", agent.name())
            };
            let title = format!(
                "scenario {}, {who}, seed {seed}: {}",
                name.name(),
                if o.solved { "solved" } else { "not solved" }
            );
            let svg = episode_svg(sc.model.case(), p, &sc.scene, &sc.drivers, r, &title);
            std::fs::write(path, svg)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            bar.suspend(|| eprintln!("wrote {}", path.display()));
        }
    }
    bar.finish_and_clear();
    if json {
        // Search settings only where they apply (a rule-based agent has no iterations).
        let search = agent.is_search().then(|| {
            serde_json::json!({
                "iterations": opts.iterations, "belief": opts.belief.name(),
                "net": (agent == AgentKind::MctsNn).then_some(match opts.net {
                    NetKind::I8 => "i8",
                    NetKind::F32 => "f32",
                }),
                "weights": opts.weights.as_ref().map(|w| w.display().to_string()),
            })
        });
        let v = serde_json::json!({
            "scenario": name.name(), "agent": agent.name(), "search": search,
            "model": preset.name(),
            "solved": solved, "runs": runs,
        });
        outln!("{v}");
    } else {
        outln!(
            "{} with {}: solved {solved}/{}",
            name.name(),
            agent.name(),
            runs.len()
        );
    }
    Ok(())
}
