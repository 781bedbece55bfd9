//! The CLI: JSON fields, reproducibility, and clear refusals of bad arguments.

use std::process::Command;

fn zerodrive(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_zerodrive"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn eval_json_has_the_documented_fields_and_repeats_bit_for_bit() {
    let args = [
        "eval",
        "--case",
        "exit",
        "--agent",
        "exit-idm",
        "--episodes",
        "8",
        "--seed",
        "3",
        "--json",
    ];
    let a = zerodrive(&args);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let b = zerodrive(&args);
    assert_eq!(a.stdout, b.stdout);
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    for key in [
        "case",
        "agent",
        "episodes",
        "seed",
        "mean_speed",
        "reward_per_step",
        "action_distribution",
        "collisions",
        "success_rate",
        "mean_exit_time_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in ["idle", "acc_down", "acc_up", "right", "left"] {
        assert!(
            v["action_distribution"][key].is_number(),
            "missing action {key}"
        );
    }
    assert_eq!(v["episodes"], 8);
    assert_eq!(v["case"], "exit");
    // The failed episodes are exactly the ones the success rate leaves out.
    let failed = v["failed_episodes"].as_array().unwrap();
    let rate = v["success_rate"].as_f64().unwrap();
    assert_eq!(failed.len(), ((1.0 - rate) * 8.0).round() as usize);
    assert!(failed.iter().all(|i| i.as_u64().unwrap() < 8));
    // Per-episode speeds, for paired comparisons: one per episode, averaging to mean_speed.
    let speeds: Vec<f64> = v["episode_mean_speeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(speeds.len(), 8);
    let mean = speeds.iter().sum::<f64>() / 8.0;
    assert!((mean - v["mean_speed"].as_f64().unwrap()).abs() < 1e-9);
}

#[cfg(feature = "train")]
#[test]
fn select_and_export_refuse_missing_runs_and_snapshots() {
    let dir = std::env::temp_dir().join(format!("zerodrive-cli-select-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = dir.to_str().unwrap();
    for args in [
        vec!["select", "--run", run],
        vec!["select", "--run", run, "--episodes", "0"],
        vec!["export", "--run", run, "--snapshot", "20000"],
        vec!["export", "--run", run, "--snapshot", "many"],
    ] {
        let out = zerodrive(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{args:?}: {err}");
    }
}

#[test]
fn continuous_json_has_no_exit_fields_and_table_is_readable() {
    let out = zerodrive(&[
        "eval",
        "--case",
        "continuous",
        "--agent",
        "idm",
        "--episodes",
        "2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("success_rate").is_none());
    let out = zerodrive(&[
        "eval",
        "--case",
        "continuous",
        "--agent",
        "idm",
        "--episodes",
        "2",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("mean speed") && text.contains("idm"),
        "{text}"
    );
}

#[test]
fn bad_arguments_fail_with_a_message() {
    for args in [
        vec!["eval", "--case", "city", "--agent", "idm"],
        vec!["eval", "--case", "exit", "--agent", "robot"],
        vec!["eval", "--case", "exit", "--agent", "idm", "--frobnicate"],
        vec![
            "eval",
            "--case",
            "exit",
            "--agent",
            "idm",
            "--episodes",
            "0",
        ],
        vec!["eval", "--case", "exit", "--agent", "idm", "--seed", "-4"],
        vec![
            "eval",
            "--case",
            "exit",
            "--agent",
            "mcts",
            "--iterations",
            "0",
        ],
        vec!["fly"],
    ] {
        let out = zerodrive(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("error"), "{args:?}: {err}");
    }
}

#[test]
fn render_writes_an_svg() {
    let dir = std::env::temp_dir().join(format!("zerodrive-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("e.svg");
    let out = zerodrive(&[
        "render",
        "--case",
        "exit",
        "--agent",
        "exit-idm",
        "--seed",
        "1",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("rgb(30,170,60)") && svg.contains("polyline"));
    let bad = zerodrive(&[
        "render",
        "--case",
        "exit",
        "--agent",
        "idm",
        "--out",
        "/nonexistent/dir/x.svg",
    ]);
    assert!(!bad.status.success());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn search_agents_run_with_an_iteration_budget() {
    for agent in ["mcts", "mcts-nn"] {
        let out = zerodrive(&[
            "eval",
            "--case",
            "exit",
            "--agent",
            agent,
            "--episodes",
            "2",
            "--iterations",
            "20",
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["agent"], agent);
        assert_eq!(v["collisions"], 0);
    }
}

#[test]
fn scenario_reports_every_run() {
    let out = zerodrive(&[
        "scenario",
        "exit-special",
        "--agent",
        "exit-idm",
        "--runs",
        "3",
        "--seed",
        "10",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scenario"], "exit-special");
    assert_eq!(v["runs"].as_array().unwrap().len(), 3);
    assert_eq!(v["runs"][2]["seed"], 12);
    assert_eq!(v["model"], "authors", "the default model");
    // --weights is mcts-nn's only, and a missing file fails before the first run.
    let bad = zerodrive(&[
        "scenario",
        "exit-special",
        "--agent",
        "idm",
        "--weights",
        "weights/exit.safetensors",
    ]);
    assert!(!bad.status.success());
    let bad = zerodrive(&[
        "scenario",
        "exit-special",
        "--agent",
        "mcts-nn",
        "--weights",
        "/nonexistent/exit.safetensors",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("/nonexistent/exit.safetensors"));
    let bad = zerodrive(&["scenario", "cloverleaf", "--agent", "idm"]);
    assert!(!bad.status.success());
    let bad = zerodrive(&["scenario", "exit-special", "--agent", "idm", "--runs", "0"]);
    assert!(!bad.status.success());
}

#[test]
fn belief_modes_and_the_belief_command() {
    for belief in ["true-state", "omniscient", "pf"] {
        let out = zerodrive(&[
            "eval",
            "--case",
            "exit",
            "--agent",
            "mcts",
            "--episodes",
            "2",
            "--iterations",
            "10",
            "--belief",
            belief,
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["belief"], belief);
        assert_eq!(v["iterations"], 10);
    }
    let bad = zerodrive(&[
        "eval", "--case", "exit", "--agent", "mcts", "--belief", "psychic",
    ]);
    assert!(!bad.status.success());

    let dir = std::env::temp_dir().join(format!("zerodrive-belief-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("b.svg");
    let out = zerodrive(&[
        "belief",
        "--case",
        "exit",
        "--seed",
        "3",
        "--json",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["rmse_by_step"].as_array().unwrap().len() > 10);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("polyline"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mcts_nn_runs_both_forward_passes_and_runtime_weights() {
    // The default model is `authors`, whose baked networks are `weights/authors/`.
    let weights = format!(
        "{}/../weights/authors/exit.safetensors",
        env!("CARGO_MANIFEST_DIR")
    );
    let run = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--case",
            "exit",
            "--agent",
            "mcts-nn",
            "--episodes",
            "2",
            "--iterations",
            "20",
            "--belief",
            "omniscient",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = zerodrive(&args);
        assert!(
            out.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Everything but the line naming the network (which says where the weights came from).
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let net = v["net"].take();
        assert!(net.as_str().is_some_and(|n| n.contains("weights")), "{net}");
        v.to_string()
    };
    // The baked f32 weights and the same file read at run time give the same episodes.
    assert_eq!(
        run(&["--net", "f32"]),
        run(&["--net", "f32", "--weights", &weights])
    );
    assert_eq!(
        run(&["--net", "i8"]),
        run(&["--net", "i8", "--weights", &weights])
    );
    let bad = zerodrive(&[
        "eval",
        "--case",
        "exit",
        "--agent",
        "mcts-nn",
        "--weights",
        "/nonexistent/w.safetensors",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("cannot read"));
}

#[test]
fn compare_pairs_episodes_and_refuses_different_ones() {
    let dir = std::env::temp_dir().join(format!("zerodrive-cli-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let eval = |agent: &str, seed: &str| {
        let out = zerodrive(&[
            "eval",
            "--case",
            "continuous",
            "--agent",
            agent,
            "--episodes",
            "3",
            "--seed",
            seed,
            "--json",
        ]);
        assert!(out.status.success());
        let p = dir.join(format!("{agent}-{seed}.json"));
        std::fs::write(&p, out.stdout).unwrap();
        p.to_str().unwrap().to_string()
    };
    let (mobil, idm, other) = (eval("idm-mobil", "5"), eval("idm", "5"), eval("idm", "6"));
    let out = zerodrive(&["compare", &mobil, &idm, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let p: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(p["episodes"], 3);
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
    };
    let diff =
        read(&mobil)["mean_speed"].as_f64().unwrap() - read(&idm)["mean_speed"].as_f64().unwrap();
    assert!((p["mean_speed_difference"].as_f64().unwrap() - diff).abs() < 1e-9);
    for args in [
        vec!["compare", mobil.as_str(), other.as_str()],
        vec!["compare", mobil.as_str(), "/nonexistent.json"],
    ] {
        let out = zerodrive(&args);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(String::from_utf8_lossy(&out.stderr).contains("error"));
    }
    let _ = std::fs::remove_dir_all(dir);
}

fn refused(args: &[&str], needle: &str) {
    let out = zerodrive(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(err.contains(needle), "{args:?}: {err}");
}

/// M10 row 1: an iteration count the tree cannot use is refused with the limit named, on every
/// command that searches (it used to abort allocating 1.5 TB).
#[test]
fn absurd_iteration_counts_are_refused_naming_the_limit() {
    let huge = "4294967295";
    for args in [
        vec![
            "eval",
            "--case",
            "exit",
            "--agent",
            "mcts-nn",
            "--iterations",
            huge,
        ],
        vec!["demo", "--iterations", huge],
        vec![
            "render",
            "--case",
            "exit",
            "--agent",
            "mcts",
            "--iterations",
            huge,
            "--out",
            "/tmp/x.svg",
        ],
        vec![
            "scenario",
            "exit-special",
            "--agent",
            "mcts-nn",
            "--iterations",
            huge,
        ],
        vec!["budget", "--iterations", huge],
        vec![
            "record",
            "--case",
            "exit",
            "--iterations",
            huge,
            "--out",
            "/tmp/x.zdlog",
        ],
        vec![
            "eval",
            "--case",
            "exit",
            "--agent",
            "mcts",
            "--iterations",
            "65535",
        ],
    ] {
        refused(&args, "65534");
    }
}

/// M10 row 11: flags that do not apply to the agent are refused, not ignored.
#[test]
fn flags_that_do_not_apply_to_the_agent_are_refused() {
    let base = ["eval", "--case", "exit", "--episodes", "1"];
    for (agent, flag, value) in [
        ("idm", "--weights", "/nonexistent"),
        ("idm", "--belief", "pf"),
        ("exit-idm", "--net", "f32"),
        ("idm-mobil", "--iterations", "10"),
        ("mcts", "--weights", "/nonexistent"),
        ("mcts", "--net", "f32"),
    ] {
        let mut args = base.to_vec();
        args.extend(["--agent", agent, flag, value]);
        refused(&args, &format!("{flag} does not apply to agent {agent}"));
    }
}

/// M10 rows 10 and 15: nothing-to-check inputs are refused.
#[test]
fn empty_work_is_refused() {
    refused(
        &[
            "record",
            "--case",
            "exit",
            "--episodes",
            "0",
            "--iterations",
            "5",
            "--out",
            "/tmp/never.zdlog",
        ],
        "at least 1",
    );
    let dir = std::env::temp_dir().join(format!("zerodrive-cli-empty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = zerodrive(&[
        "eval",
        "--case",
        "continuous",
        "--agent",
        "idm",
        "--episodes",
        "3",
        "--json",
    ]);
    assert!(out.status.success());
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let good = dir.join("good.json");
    std::fs::write(&good, v.to_string()).unwrap();
    // A per-episode list shorter than the episode count.
    v["episode_mean_speeds"].as_array_mut().unwrap().pop();
    let short = dir.join("short.json");
    std::fs::write(&short, v.to_string()).unwrap();
    refused(
        &["compare", good.to_str().unwrap(), short.to_str().unwrap()],
        "2 per-episode speeds for 3 episodes",
    );
    // No episodes at all.
    v["episodes"] = 0.into();
    v["episode_mean_speeds"] = serde_json::json!([]);
    let none = dir.join("none.json");
    std::fs::write(&none, v.to_string()).unwrap();
    refused(
        &["compare", none.to_str().unwrap(), none.to_str().unwrap()],
        "no episode",
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// M11: `eval`, `render` and `scenario` default to the deployed configuration (particle filter,
/// int8) and say what they used; a rule-based scenario reports no search settings.
#[test]
fn search_commands_default_to_the_deployed_configuration_and_say_so() {
    let out = zerodrive(&[
        "eval",
        "--case",
        "exit",
        "--agent",
        "mcts-nn",
        "--episodes",
        "1",
        "--iterations",
        "10",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["belief"], "pf");
    assert!(v["net"].as_str().unwrap().starts_with("int8"), "{v}");
    let table = zerodrive(&[
        "eval",
        "--case",
        "exit",
        "--agent",
        "mcts-nn",
        "--episodes",
        "1",
        "--iterations",
        "10",
    ]);
    let t = String::from_utf8_lossy(&table.stdout);
    assert!(t.contains("belief pf") && t.contains("int8"), "{t}");

    let sc = |agent: &str, extra: &[&str]| {
        let mut args = vec![
            "scenario",
            "exit-special",
            "--agent",
            agent,
            "--runs",
            "1",
            "--iterations",
            "10",
        ];
        args.extend(extra);
        args.push("--json");
        let out = zerodrive(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let v = sc("mcts-nn", &[]);
    assert_eq!(v["search"]["belief"], "pf");
    assert_eq!(v["search"]["net"], "i8");
    assert_eq!(v["search"]["iterations"], 10);
    assert_eq!(
        sc("mcts", &["--belief", "true-state"])["search"]["belief"],
        "true-state"
    );
    assert!(sc("idm", &[])["search"].is_null(), "idm has no iterations");
    refused(
        &[
            "scenario",
            "exit-special",
            "--agent",
            "idm",
            "--belief",
            "pf",
        ],
        "--belief does not apply to agent idm",
    );

    let dir = std::env::temp_dir().join(format!("zerodrive-render-pf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("r.svg");
    let out = zerodrive(&[
        "render",
        "--case",
        "exit",
        "--agent",
        "mcts-nn",
        "--iterations",
        "10",
        "--belief",
        "omniscient",
        "--net",
        "f32",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(
        s.contains("belief omniscient") && s.contains("f32"),
        "title names the settings"
    );
    refused(
        &[
            "render", "--case", "exit", "--agent", "exit-idm", "--net", "f32", "--out", "x.svg",
        ],
        "--net does not apply to agent exit-idm",
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// M11: `record --agent` offers and accepts only the search agents; `compare` counts ties.
#[test]
fn record_accepts_only_search_agents_and_compare_counts_ties() {
    let out = zerodrive(&[
        "record", "--case", "exit", "--agent", "idm", "--out", "x.zdlog",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mcts-nn") && err.contains("mcts") && !err.contains("exit-idm"),
        "{err}"
    );
    let help = zerodrive(&["record", "--help"]);
    let h = String::from_utf8_lossy(&help.stdout);
    assert!(!h.contains("idm-mobil"), "{h}");

    let dir = std::env::temp_dir().join(format!("zerodrive-ties-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = dir.join("a.json");
    let out = zerodrive(&[
        "eval",
        "--case",
        "exit",
        "--agent",
        "idm",
        "--episodes",
        "5",
        "--json",
    ]);
    std::fs::write(&a, &out.stdout).unwrap();
    let out = zerodrive(&["compare", a.to_str().unwrap(), a.to_str().unwrap()]);
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        s.contains("faster in 0, slower in 0, equal in 5 episodes"),
        "{s}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// M11: a subcommand behind a feature exists in every build and says how to get it.
#[cfg(not(feature = "train"))]
#[test]
fn feature_gated_subcommands_say_how_to_build_them() {
    for (cmd, feature) in [
        ("train", "train"),
        ("select", "train"),
        ("export", "train"),
        ("figures", "train,figures"),
    ] {
        refused(&[cmd, "--case", "exit"], &format!("--features {feature}"));
    }
}

/// M11: every subcommand's help ends with an example, and `demo` is listed first.
#[test]
fn help_has_examples_and_lists_demo_first() {
    let top = zerodrive(&["--help"]);
    let t = String::from_utf8_lossy(&top.stdout);
    let first = t
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .nth(1)
        .unwrap_or_default();
    assert!(first.trim_start().starts_with("demo"), "{t}");
    for cmd in [
        "demo",
        "eval",
        "compare",
        "render",
        "scenario",
        "belief",
        "record",
        "replay",
        "ecu",
        "budget",
        "footprint",
        "init-weights",
    ] {
        let h = zerodrive(&["help", cmd]);
        let h = String::from_utf8_lossy(&h.stdout);
        assert!(h.contains("Example: zerodrive"), "{cmd}: {h}");
    }
}

#[test]
fn traffic_update_runs_where_it_can_and_is_refused_with_the_reason_elsewhere() {
    let refusal = |model: &str, needle: &str| {
        let args = [
            "eval",
            "--case",
            "exit",
            "--agent",
            "idm",
            "--model",
            model,
            "--traffic-update",
            "simultaneous",
        ];
        refused(&args, needle);
    };
    refusal("paper-text", "needs --model authors");
    let run = |update: &str| {
        let out = zerodrive(&[
            "eval",
            "--case",
            "continuous",
            "--agent",
            "idm-mobil",
            "--episodes",
            "4",
            "--traffic-update",
            update,
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let (sequential, simultaneous) = (run("sequential"), run("simultaneous"));
    // The preset's own order leaves the summary as it always was; the authors' order says so.
    assert!(sequential.get("traffic_update").is_none());
    assert_eq!(simultaneous["traffic_update"], "simultaneous");
    assert_ne!(
        sequential["episode_mean_speeds"],
        simultaneous["episode_mean_speeds"]
    );
}

#[test]
fn a_reader_that_stops_early_ends_the_output_quietly() {
    use std::process::Stdio;
    // The pipe's read end is closed before the first write (or, should the process be faster,
    // after it): either way the command succeeds and does not panic.
    let mut child = Command::new(env!("CARGO_BIN_EXE_zerodrive"))
        .args(["footprint"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// `budget` reports the slot memo's counts, which are deterministic (unlike its times): the same
/// on a second run, and the memo finds most slots on the default model's exit drive. The f32
/// network has no memo and reports none.
#[test]
fn budget_counts_the_slot_memo_the_same_every_run() {
    let memo_line = |net: &str| {
        let out = zerodrive(&[
            "budget",
            "--case",
            "exit",
            "--scenes",
            "2",
            "--iterations",
            "200",
            "--net",
            net,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .find(|l| l.contains("slot memo:"))
            .map(str::to_string)
    };
    let first = memo_line("i8").expect("the int8 network reports its slot memo");
    assert_eq!(memo_line("i8").as_deref(), Some(first.as_str()));
    let found: f64 = first
        .split('(')
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|p| p.parse().ok())
        .unwrap_or(-1.0);
    assert!((50.0..100.0).contains(&found), "{first}");
    assert_eq!(memo_line("f32"), None);
}
