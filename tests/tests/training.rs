//! A smoke run of the whole training loop (Algorithm 2) at toy sizes: target shapes, `z_i` of a
//! real self-play episode against Eq. (6) summed directly, resume equals uninterrupted, and an
//! exported network that the core's evaluators read back.
#![cfg(feature = "train")]

use std::path::PathBuf;

use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::seeds::episode_seed;
use zerodrive_sim::training::{self, TrainOptions, select, selfplay, training_seed};
use zerodrive_sim::weights_io;

fn tiny(samples: u64) -> TrainOptions {
    TrainOptions {
        samples,
        iterations: 40,
        episodes_per_round: 2,
        replay_capacity: 150,
        start_training: 60,
        batch_size: 8,
        eval_every: 150,
        eval_episodes: 2,
        eval_iterations: 20,
        eval_beliefs: vec!["omniscient".into(), "pf".into()],
        checkpoint_every: 50,
        ..TrainOptions::paper(Case::Exit)
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("zerodrive-training-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn self_play_targets_follow_eq_6() {
    let model = GenerativeModel::paper(Case::Exit);
    let w = zerodrive_core::network::NetworkWeights::initialised(3);
    let seed = episode_seed(training_seed(1), 0);
    let ep = selfplay::play(&model, &w, 30, seed).unwrap();
    let n = ep.result.steps as usize;
    assert_eq!(ep.samples.len(), n);
    assert_eq!(ep.result.trace.len(), n);
    let gamma = model.params().gamma as f64;
    // v_end: 0 if the exit was reached, else the network's value of the final state.
    let v_end = if ep.result.terminal {
        0.0
    } else {
        let f = zerodrive_core::network::Features::of(
            &ep.result.final_scene,
            model.params(),
            Case::Exit,
        );
        w.forward(&f).evaluation(model.params().q_max()).value as f64
    };
    for (i, s) in ep.samples.iter().enumerate() {
        let mut z = gamma.powi((n - i) as i32) * v_end;
        for k in i..n {
            z += gamma.powi((k - i) as i32) * ep.result.trace[k].reward as f64;
        }
        assert!(
            (s.value as f64 - z).abs() < 1e-3,
            "step {i}: {} vs {z}",
            s.value
        );
        let total: f32 = s.policy.iter().sum();
        assert!((total - 1.0).abs() < 1e-5 && s.policy.iter().all(|p| *p >= 0.0));
        assert!(s.features.filled <= 20 && s.features.ego.iter().all(|x| x.is_finite()));
    }
    // The exit case ends at the exit (terminal reward in the last step) or at the 200-step cap.
    assert!(ep.result.terminal || n == 200);
}

#[test]
fn resume_equals_uninterrupted_and_export_round_trips() {
    let (a, b) = (scratch("a"), scratch("b"));
    let full = training::run(&tiny(300), &a, 2, false, false).unwrap();
    let st = &full.state;
    assert!(st.samples >= 300 && st.minibatches > 0 && st.minibatches <= st.samples);
    // Evaluations at 0, ≥150, ≥300 samples, each for omniscient and pf.
    let evals = st.evaluations_csv.lines().count() - 1;
    assert_eq!(evals, 6, "{}", st.evaluations_csv);
    assert_eq!(st.last_evaluation.len(), 2);
    assert!(st.progress_csv.lines().count() > 1);

    // Interrupted after ~120 samples, on another worker count, then resumed.
    training::run(&tiny(120), &b, 1, false, false).unwrap();
    assert!(
        training::run(&tiny(300), &b, 1, false, false).is_err(),
        "must refuse to overwrite"
    );
    let resumed = training::run(&tiny(300), &b, 2, true, false).unwrap();
    assert_eq!(
        resumed.weights, full.weights,
        "resumed run differs from the uninterrupted one"
    );
    assert_eq!(resumed.state.samples, st.samples);
    assert_eq!(resumed.state.minibatches, st.minibatches);
    let strip = |csv: &str| -> Vec<String> {
        // Column 3 (wall time) differs between runs; everything else must not.
        csv.lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split(',').collect();
                c.remove(2);
                c.join(",")
            })
            .collect()
    };
    assert_eq!(
        strip(&resumed.state.evaluations_csv),
        strip(&st.evaluations_csv)
    );

    // A resume with other options is refused.
    let other = TrainOptions {
        seed: 2,
        ..tiny(400)
    };
    assert!(training::run(&other, &b, 1, true, false).is_err());

    // The exported file is what the core evaluates: same f32 outputs, and int8 from its ranges.
    let (w, calib) = weights_io::read(&a.join("network.safetensors")).unwrap();
    assert_eq!(w, full.weights);
    let q = QuantizedNetwork::from_f32(&w, &calib);
    let model = GenerativeModel::paper(Case::Exit);
    let features =
        weights_io::recorded_features(&zerodrive_core::GenerativeModel::paper(Case::Exit), 2, 7000);
    let agreement = weights_io::int8_agreement(&w, &q, &features, model.params().q_max());
    assert!(agreement.argmax > 0.9, "{agreement:?}");

    // Export into a weights folder: file and manifest entry.
    let weights_dir = scratch("weights");
    std::fs::create_dir_all(&weights_dir).unwrap();
    training::export_to_weights(&a, &weights_dir, None).unwrap();
    let (w2, _) = weights_io::read(&weights_dir.join("exit.safetensors")).unwrap();
    assert_eq!(w2, w);
    let manifest = std::fs::read_to_string(weights_dir.join("manifest.json")).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(manifest[0]["status"], "trained");
    assert_eq!(manifest[0]["training_samples"], st.samples);
    assert!(manifest[0].get("selection").is_none());

    // Snapshots at every evaluation; selection on validation episodes, then export of the choice.
    let snaps = select::snapshots(&a).unwrap();
    assert_eq!(snaps.len(), 3, "{snaps:?}");
    assert_eq!(snaps[0], 0);
    assert_eq!(*snaps.last().unwrap(), st.samples);
    let (w_last, _) = weights_io::read(&select::snapshot_path(&a, st.samples)).unwrap();
    assert_eq!(
        w_last, full.weights,
        "the last snapshot is the final network"
    );
    let sel = select::select(&a, 1, 2, select::VALIDATION_SEED).unwrap();
    assert_eq!(sel.candidates.len(), 2, "snapshot 0 is below --from");
    let best = sel
        .candidates
        .iter()
        .map(|c| c.score)
        .fold(None, |b: Option<select::Score>, s| match b {
            Some(b) if b > s => Some(b),
            _ => Some(s),
        })
        .unwrap();
    let chosen = sel
        .candidates
        .iter()
        .find(|c| c.samples == sel.chosen)
        .unwrap();
    assert_eq!(chosen.score, best);
    assert!(
        sel.candidates
            .iter()
            .all(|c| c.validation.seed == select::VALIDATION_SEED)
    );
    training::export_to_weights(&a, &weights_dir, Some(sel.chosen)).unwrap();
    let (w3, c3) = weights_io::read(&weights_dir.join("exit.safetensors")).unwrap();
    let (w_snap, c_snap) = weights_io::read(&select::snapshot_path(&a, sel.chosen)).unwrap();
    assert_eq!(w3, w_snap);
    for (wide, narrow) in c3.ranges.iter().zip(c_snap.ranges.iter()) {
        assert!(wide[0] <= narrow[0] && wide[1] >= narrow[1]);
    }
    let manifest = std::fs::read_to_string(weights_dir.join("manifest.json")).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(manifest[0]["training_samples"], sel.chosen);
    assert_eq!(manifest[0]["selection"]["chosen"], sel.chosen);
    assert!(
        manifest[0]["command"]
            .as_str()
            .unwrap()
            .contains(&format!("--snapshot {}", sel.chosen))
    );
    // Bad input: no such snapshot, nothing in range, zero episodes.
    let e = training::export_to_weights(&a, &weights_dir, Some(7))
        .unwrap_err()
        .to_string();
    assert!(e.contains("network-7"), "{e}");
    let e = select::select(&a, st.samples + 1, 2, 8000)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no network-"), "{e}");
    assert!(select::select(&a, 0, 0, 8000).is_err());
    for d in [a, b, weights_dir] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// `--init`: the run starts from the given network (its first snapshot is that network, and it
/// learns from there); a missing file is refused, naming it.
#[test]
fn warm_start_begins_at_the_given_network() {
    let dir = scratch("warm");
    std::fs::create_dir_all(&dir).unwrap();
    let start = zerodrive_core::network::NetworkWeights::initialised(9);
    let file = dir.join("start.safetensors");
    let features = weights_io::recorded_features(&GenerativeModel::paper(Case::Exit), 1, 7000);
    let calib = weights_io::calibrate(&start, &features);
    std::fs::write(&file, weights_io::to_safetensors(&start, &calib).unwrap()).unwrap();
    let run = dir.join("run");
    let warm = TrainOptions {
        init: Some(file.display().to_string()),
        ..tiny(120)
    };
    let out = training::run(&warm, &run, 1, false, false).unwrap();
    let (first, _) = weights_io::read(&select::snapshot_path(&run, 0)).unwrap();
    assert_eq!(first, start, "the first snapshot is the initial network");
    assert!(out.state.minibatches > 0);
    assert_ne!(out.weights, start, "it trained from there");
    // The same options without --init start elsewhere.
    let cold = training::run(&tiny(0), &dir.join("cold"), 1, false, false).unwrap();
    assert_ne!(cold.weights, start);
    let missing = TrainOptions {
        init: Some(dir.join("nope.safetensors").display().to_string()),
        ..tiny(10)
    };
    let e = training::run(&missing, &dir.join("bad"), 1, false, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.safetensors"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_options_and_checkpoints_are_refused() {
    let dir = scratch("bad");
    let zero = TrainOptions {
        batch_size: 0,
        ..tiny(10)
    };
    let e = training::run(&zero, &dir, 1, false, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("batch_size"), "{e}");
    let e = training::run(&tiny(10), &dir, 1, true, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("checkpoint"), "{e}");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("checkpoint.safetensors"), b"not a checkpoint").unwrap();
    let e = training::run(&tiny(10), &dir, 1, true, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("checkpoint"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// `traffic_update`: a run's model takes the order the run names, and the run plays in it (the
/// authors' order gives another network than the preset's own from the same seed); an unknown
/// name, and the authors' order on `paper-text`, are refused; options stored before the field
/// existed read as the preset's own order and are written back without it.
#[test]
fn a_run_trains_in_the_traffic_update_it_names() {
    use zerodrive_core::TrafficUpdate;
    let with = |update: Option<&str>, model: &str| TrainOptions {
        traffic_update: update.map(String::from),
        model: model.into(),
        ..tiny(120)
    };
    let own = with(None, "authors").generative_model().unwrap();
    assert_eq!(own.params().traffic_update, TrafficUpdate::Sequential);
    let named = with(Some("sequential"), "authors");
    assert_eq!(named.generative_model().unwrap().params(), own.params());
    let e = with(Some("sideways"), "authors")
        .generative_model()
        .unwrap_err()
        .to_string();
    assert!(e.contains("sideways"), "{e}");
    assert!(
        with(Some("simultaneous"), "paper-text")
            .generative_model()
            .is_err()
    );
    let json = serde_json::to_value(with(None, "authors")).unwrap();
    assert!(json.get("traffic_update").is_none(), "{json}");
    let back: TrainOptions = serde_json::from_value(json).unwrap();
    assert_eq!(back.traffic_update, None);

    let simultaneous = with(Some("simultaneous"), "authors");
    let m = simultaneous.generative_model().unwrap();
    assert_eq!(m.params().traffic_update, TrafficUpdate::Simultaneous);
    let dir = scratch("update");
    let a = training::run(&named, &dir.join("sequential"), 1, false, false).unwrap();
    let b = training::run(&simultaneous, &dir.join("simultaneous"), 1, false, false).unwrap();
    assert_ne!(a.weights, b.weights, "the run played in the order it names");
    let summary = std::fs::read_to_string(dir.join("simultaneous/summary.json")).unwrap();
    assert!(
        summary.contains("\"traffic_update\": \"simultaneous\""),
        "{summary}"
    );
    let _ = std::fs::remove_dir_all(dir);
}
