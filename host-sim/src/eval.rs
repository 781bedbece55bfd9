//! Evaluation over the fixed, seeded episodes (MODEL.md §3: 100 per case, identical for every agent).
//!
//! Episodes run in parallel with rayon; results are gathered in episode order and reduced
//! sequentially, so the summary is bit-identical for the same seed whatever the thread count.

use crate::Result;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use zerodrive_core::action::Action;
use zerodrive_core::{Case, GenerativeModel};

use crate::agents::Agent;
use crate::episode::{AgentError, EpisodeResult, run_episode};
use crate::seeds::episode_seed;

/// Fractions of steps per action, in the paper's table order.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionDistribution {
    /// a1 keep.
    pub idle: f64,
    /// a2 ACC down.
    pub acc_down: f64,
    /// a3 ACC up.
    pub acc_up: f64,
    /// a4 lane right.
    pub right: f64,
    /// a5 lane left.
    pub left: f64,
}

/// The summary of an evaluation; `--json` prints exactly this.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `continuous` or `exit`.
    pub case: String,
    /// Agent name.
    pub agent: String,
    /// Number of episodes.
    pub episodes: usize,
    /// Evaluation seed.
    pub seed: u64,
    /// Search agents: iterations per decision.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u32>,
    /// Search agents: what the search starts from (`true-state`, `omniscient`, `pf`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub belief: Option<String>,
    /// Search agents with compact tree nodes (`--nodes compact`): `"compact"`; absent for the
    /// exact nodes of the paper preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<String>,
    /// The model preset (`authors`); absent for `paper-text`, the model of every result from
    /// before presets existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// The traffic update when it is not the preset's own (`simultaneous`, the authors' order:
    /// `--traffic-update`); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic_update: Option<String>,
    /// MCTS/NN: the forward pass (`i8`, `f32`) and, for a weights file, its path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub net: Option<String>,
    /// Mean over episodes of the episode's mean ego speed (m/s).
    pub mean_speed: f64,
    /// Standard error of `mean_speed` over episodes.
    pub mean_speed_stderr: f64,
    /// Mean over episodes of the episode's reward per step.
    pub reward_per_step: f64,
    /// Standard error of `reward_per_step` over episodes.
    pub reward_per_step_stderr: f64,
    /// Fraction of all steps per action.
    pub action_distribution: ActionDistribution,
    /// Episodes in which the ego collided.
    pub collisions: usize,
    /// Episodes in which any two vehicles overlapped.
    pub any_collisions: usize,
    /// Steps driven in all episodes.
    pub total_steps: u64,
    /// Exit case: fraction of episodes that reached the exit in lane 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub success_rate: Option<f64>,
    /// Exit case: mean time to the exit over the successful episodes (s); `null` if none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_exit_time_s: Option<Option<f64>>,
    /// Exit case: the episodes (indices into the seed's set) that did not reach the exit in
    /// lane 0 — so a failure can be rendered (`zerodrive render --episode`) and compared across
    /// agents.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed_episodes: Option<Vec<u32>>,
    /// Each episode's mean ego speed (m/s), in episode order: two agents run on the same seed
    /// face the same episodes, so their difference can be taken episode by episode (a paired
    /// comparison resolves far smaller differences than the two means' standard errors).
    /// (Absent from summaries written before it was kept, e.g. in older manifests and checkpoints,
    /// and then not written back either.)
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub episode_mean_speeds: Vec<f64>,
}

fn mean_stderr(xs: &[f64]) -> (f64, f64) {
    let n = xs.len().max(1) as f64;
    let mean = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (mean, 0.0);
    }
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Reduces per-episode results (in episode order) to a summary.
pub fn summarise(
    model: &GenerativeModel,
    agent: &str,
    seed: u64,
    results: &[EpisodeResult],
) -> Summary {
    let speeds: Vec<f64> = results.iter().map(EpisodeResult::mean_speed).collect();
    let rewards: Vec<f64> = results.iter().map(EpisodeResult::reward_per_step).collect();
    let (mean_speed, mean_speed_stderr) = mean_stderr(&speeds);
    let (reward_per_step, reward_per_step_stderr) = mean_stderr(&rewards);
    let mut counts = [0u64; Action::COUNT];
    for r in results {
        for (c, n) in counts.iter_mut().zip(r.action_counts) {
            *c += n as u64;
        }
    }
    let total: u64 = counts.iter().sum();
    let frac = |a: Action| counts[a.index()] as f64 / total.max(1) as f64;
    let exit = model.case() == Case::Exit;
    let successes: Vec<f64> = results
        .iter()
        .filter(|r| r.success)
        .map(|r| r.duration_s(model.params()))
        .collect();
    Summary {
        case: model.case().name().to_string(),
        agent: agent.to_string(),
        episodes: results.len(),
        seed,
        iterations: None,
        belief: None,
        nodes: None,
        model: None,
        traffic_update: None,
        net: None,
        mean_speed,
        mean_speed_stderr,
        reward_per_step,
        reward_per_step_stderr,
        action_distribution: ActionDistribution {
            idle: frac(Action::Keep),
            acc_down: frac(Action::AccDown),
            acc_up: frac(Action::AccUp),
            right: frac(Action::Right),
            left: frac(Action::Left),
        },
        collisions: results.iter().filter(|r| r.ego_collision).count(),
        any_collisions: results.iter().filter(|r| r.any_collision).count(),
        total_steps: total,
        success_rate: exit.then(|| successes.len() as f64 / results.len().max(1) as f64),
        mean_exit_time_s: exit.then(|| {
            (!successes.is_empty()).then(|| successes.iter().sum::<f64>() / successes.len() as f64)
        }),
        episode_mean_speeds: speeds.clone(),
        failed_episodes: exit.then(|| {
            (0u32..)
                .zip(results)
                .filter(|(_, r)| !r.success)
                .map(|(i, _)| i)
                .collect()
        }),
    }
}

/// The progress bar of the commands that take a while: on stderr (never mixed into stdout),
/// counting finished `unit`s; hidden unless `show`.
pub fn progress_bar(len: u64, unit: &str, show: bool) -> ProgressBar {
    let bar = if show {
        ProgressBar::new(len)
    } else {
        ProgressBar::hidden()
    };
    let template =
        format!("{{msg}} [{{bar:30}}] {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}})");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Runs episodes `0..episodes` of seed `seed`, each with a fresh agent from `make_agent`, in
/// parallel; results come back in episode order. `progress` shows a bar on stderr.
pub fn run_episodes<F>(
    model: &GenerativeModel,
    make_agent: F,
    episodes: usize,
    seed: u64,
    progress: bool,
) -> Result<Vec<EpisodeResult>, AgentError>
where
    F: Fn() -> Box<dyn Agent> + Sync,
{
    let bar = progress_bar(episodes as u64, "episodes", progress);
    bar.set_message(format!("{} ", model.case().name()));
    // The bar counts finished episodes (counting them as rayon hands them out would show
    // "2/6" at once with two workers).
    let out = (0..episodes as u64)
        .into_par_iter()
        .map(|i| {
            let mut agent = make_agent();
            let r = run_episode(model, agent.as_mut(), episode_seed(seed, i), false);
            bar.inc(1);
            r
        })
        .collect::<Result<Vec<_>, _>>();
    bar.finish_and_clear();
    out
}

/// Evaluates an agent on `episodes` episodes of seed `seed`.
pub fn evaluate<F>(
    model: &GenerativeModel,
    agent_name: &str,
    make_agent: F,
    episodes: usize,
    seed: u64,
    progress: bool,
) -> Result<Summary, AgentError>
where
    F: Fn() -> Box<dyn Agent> + Sync,
{
    let results = run_episodes(model, make_agent, episodes, seed, progress)?;
    Ok(summarise(model, agent_name, seed, &results))
}

impl Summary {
    /// An evaluation written by `zerodrive eval --json`.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()).into())
    }

    /// A readable table of the summary.
    pub fn table(&self) -> String {
        let d = &self.action_distribution;
        let mut s = String::new();
        let mut row = |k: &str, v: String| s.push_str(&format!("  {k:<22} {v}\n"));
        row("case", self.case.clone());
        row("agent", self.agent.clone());
        row(
            "episodes / seed",
            format!("{} / {}", self.episodes, self.seed),
        );
        if let (Some(n), Some(b)) = (self.iterations, &self.belief) {
            let nodes = self.nodes.as_deref().unwrap_or("exact");
            row("search", format!("n = {n}, belief {b}, {nodes} nodes"));
        }
        if let Some(net) = &self.net {
            row("network", net.clone());
        }
        if let Some(u) = &self.traffic_update {
            row("traffic update", u.clone());
        }
        row(
            "mean speed (m/s)",
            format!("{:.3} ± {:.3}", self.mean_speed, self.mean_speed_stderr),
        );
        row(
            "reward per step",
            format!(
                "{:.4} ± {:.4}",
                self.reward_per_step, self.reward_per_step_stderr
            ),
        );
        row(
            "actions (%)",
            format!(
                "idle {:.1} | acc_down {:.1} | acc_up {:.1} | right {:.1} | left {:.1}",
                100.0 * d.idle,
                100.0 * d.acc_down,
                100.0 * d.acc_up,
                100.0 * d.right,
                100.0 * d.left
            ),
        );
        row("collisions (ego)", self.collisions.to_string());
        if let Some(rate) = self.success_rate {
            row("exit success (%)", format!("{:.1}", 100.0 * rate));
        }
        if let Some(t) = self.mean_exit_time_s {
            row(
                "mean exit time (s)",
                t.map_or("–".into(), |t| format!("{t:.2}")),
            );
        }
        if let Some(f) = self.failed_episodes.as_ref().filter(|f| !f.is_empty()) {
            let list: Vec<String> = f.iter().map(u32::to_string).collect();
            row("failed episodes", list.join(" "));
        }
        s
    }
}

/// Two evaluations of the same episodes compared episode by episode ([`paired`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Paired {
    /// Episodes compared.
    pub episodes: usize,
    /// Mean over episodes of (a's mean speed − b's) (m/s).
    pub mean_speed_difference: f64,
    /// Standard error of that mean: the paired one, from the per-episode differences.
    pub mean_speed_difference_stderr: f64,
    /// Episodes in which a was faster / slower than b.
    pub a_faster: usize,
    /// Episodes in which b was faster.
    pub b_faster: usize,
}

/// Compares `a` and `b` episode by episode. Refuses summaries of different cases, seeds or
/// episode counts, and ones without per-episode speeds (written before they were kept).
pub fn paired(a: &Summary, b: &Summary) -> Result<Paired> {
    if a.case != b.case || a.seed != b.seed || a.episodes != b.episodes {
        return Err(format!(
            "not the same episodes: {} seed {} × {} against {} seed {} × {}",
            a.case, a.seed, a.episodes, b.case, b.seed, b.episodes
        )
        .into());
    }
    if a.episodes == 0 {
        return Err("the evaluations hold no episode: nothing to compare".into());
    }
    for s in [a, b] {
        match s.episode_mean_speeds.len() {
            0 => {
                return Err(format!(
                    "the {} evaluation lacks episode_mean_speeds (rerun it to keep them)",
                    s.agent
                )
                .into());
            }
            n if n != s.episodes => {
                return Err(format!(
                    "the {} evaluation is damaged: {n} per-episode speeds for {} episodes",
                    s.agent, s.episodes
                )
                .into());
            }
            _ => {}
        }
    }
    let (sa, sb) = (&a.episode_mean_speeds, &b.episode_mean_speeds);
    let diffs: Vec<f64> = sa.iter().zip(sb).map(|(x, y)| x - y).collect();
    let (mean, stderr) = mean_stderr(&diffs);
    Ok(Paired {
        episodes: diffs.len(),
        mean_speed_difference: mean,
        mean_speed_difference_stderr: stderr,
        a_faster: diffs.iter().filter(|d| **d > 0.0).count(),
        b_faster: diffs.iter().filter(|d| **d < 0.0).count(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(speeds: &[f64], seed: u64) -> Summary {
        Summary {
            case: "continuous".into(),
            agent: "x".into(),
            episodes: speeds.len(),
            seed,
            iterations: None,
            belief: None,
            nodes: None,
            model: None,
            traffic_update: None,
            net: None,
            mean_speed: 0.0,
            mean_speed_stderr: 0.0,
            reward_per_step: 0.0,
            reward_per_step_stderr: 0.0,
            action_distribution: ActionDistribution {
                idle: 1.0,
                acc_down: 0.0,
                acc_up: 0.0,
                right: 0.0,
                left: 0.0,
            },
            collisions: 0,
            any_collisions: 0,
            total_steps: 0,
            success_rate: None,
            mean_exit_time_s: None,
            failed_episodes: None,
            episode_mean_speeds: speeds.to_vec(),
        }
    }

    #[test]
    fn paired_difference_by_hand() {
        // Differences 1, 2, 3: mean 2, sample sd 1, stderr 1/√3.
        let a = summary(&[21.0, 22.0, 23.0], 1);
        let b = summary(&[20.0, 20.0, 20.0], 1);
        let p = paired(&a, &b).unwrap();
        assert_eq!((p.episodes, p.a_faster, p.b_faster), (3, 3, 0));
        assert!((p.mean_speed_difference - 2.0).abs() < 1e-12);
        assert!((p.mean_speed_difference_stderr - 1.0 / 3f64.sqrt()).abs() < 1e-12);
        assert!(paired(&a, &summary(&[20.0, 20.0, 20.0], 2)).is_err());
        assert!(paired(&a, &summary(&[20.0, 20.0], 1)).is_err());
        let mut old = summary(&[20.0, 20.0, 20.0], 1);
        old.episode_mean_speeds.clear();
        assert!(
            paired(&a, &old)
                .unwrap_err()
                .to_string()
                .contains("episode_mean_speeds")
        );
    }
}
