//! Committed evaluations reproduce: the first episodes of evaluation JSONs under `results/`,
//! rerun with today's code, give the same per-episode mean speeds bit for bit (the JSONs keep
//! `episode_mean_speeds`). A change of behaviour anywhere in simulator, belief, search or
//! network shows up here.

use std::path::PathBuf;

use zerodrive_core::{Case, GenerativeModel, Preset};
use zerodrive_sim::agents::{AgentKind, AgentOptions, BeliefMode, NetKind};
use zerodrive_sim::eval::{Summary, evaluate};

fn committed(name: &str) -> Summary {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../results")
        .join(name);
    Summary::read(&p).unwrap()
}

fn rerun(file: &str, case: Case, agent: AgentKind, opts: AgentOptions, episodes: usize) {
    rerun_on(Preset::PaperText, file, case, agent, opts, episodes);
}

fn rerun_on(
    preset: Preset,
    file: &str,
    case: Case,
    agent: AgentKind,
    opts: AgentOptions,
    episodes: usize,
) {
    let want = committed(file);
    let model = GenerativeModel::preset(preset, case);
    let make = || agent.build_opts(&opts, preset, case).unwrap();
    let got = evaluate(&model, agent.name(), make, episodes, want.seed, false).unwrap();
    assert_eq!(
        got.episode_mean_speeds.len(),
        episodes,
        "{file}: episodes run"
    );
    for (k, (a, b)) in got
        .episode_mean_speeds
        .iter()
        .zip(&want.episode_mean_speeds)
        .enumerate()
    {
        assert_eq!(a.to_bits(), b.to_bits(), "{file}: episode {k}: {a} vs {b}");
    }
}

fn search(belief: BeliefMode) -> AgentOptions {
    AgentOptions {
        iterations: 2000,
        belief,
        net: NetKind::I8,
        weights: None,
        nodes: Default::default(),
    }
}

#[test]
fn mcts_nn_continuous_omniscient_reproduces() {
    rerun(
        "mcts-nn-continuous-omniscient-i8-n2000.json",
        Case::Continuous,
        AgentKind::MctsNn,
        search(BeliefMode::Omniscient),
        4,
    );
}

#[test]
fn standard_mcts_continuous_omniscient_reproduces() {
    rerun(
        "mcts-continuous-omniscient-n2000.json",
        Case::Continuous,
        AgentKind::Mcts,
        search(BeliefMode::Omniscient),
        2,
    );
}

/// Standard MCTS's exit case, rerun with the M9 baseline in session 8.
#[test]
fn standard_mcts_exit_omniscient_reproduces() {
    rerun(
        "mcts-exit-omniscient-n2000.json",
        Case::Exit,
        AgentKind::Mcts,
        search(BeliefMode::Omniscient),
        1,
    );
}

#[test]
fn baselines_reproduce() {
    for (file, case, agent) in [
        (
            "baselines/exit-exit-idm.json",
            Case::Exit,
            AgentKind::ExitIdm,
        ),
        (
            "baselines/continuous-idm-mobil.json",
            Case::Continuous,
            AgentKind::IdmMobil,
        ),
    ] {
        rerun(file, case, agent, AgentOptions::default(), 20);
    }
}

/// The `authors` preset's results (M9): its exit baseline, and MCTS/NN with the `authors`
/// network read from `weights/authors/` at run time and baked into the core.
#[test]
fn authors_results_reproduce() {
    rerun_on(
        Preset::Authors,
        "authors/baselines/exit-exit-idm.json",
        Case::Exit,
        AgentKind::ExitIdm,
        AgentOptions::default(),
        20,
    );
    // The first `authors` exit network (shipped until session 10) from its committed snapshot.
    let weights = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../results/training/authors-exit/network-140100.safetensors");
    rerun_on(
        Preset::Authors,
        "authors/first-exit-network/mcts-nn-exit-omniscient-i8-n2000.json",
        Case::Exit,
        AgentKind::MctsNn,
        AgentOptions {
            weights: Some(weights),
            ..search(BeliefMode::Omniscient)
        },
        2,
    );
    // Standard MCTS with the authors' rollout ego (`LaneChangeRule::RolloutMobil`).
    rerun_on(
        Preset::Authors,
        "authors/mcts-continuous-omniscient-n2000.json",
        Case::Continuous,
        AgentKind::Mcts,
        search(BeliefMode::Omniscient),
        1,
    );
    // The baked `authors` network is that file: the default MCTS/NN on `--model authors`.
    rerun_on(
        Preset::Authors,
        "authors/mcts-nn-exit-omniscient-i8-n2000.json",
        Case::Exit,
        AgentKind::MctsNn,
        search(BeliefMode::Omniscient),
        1,
    );
    // And with the particle filter, the deployed belief.
    rerun_on(
        Preset::Authors,
        "authors/mcts-nn-exit-pf-i8-n2000.json",
        Case::Exit,
        AgentKind::MctsNn,
        search(BeliefMode::Pf),
        2,
    );
}
