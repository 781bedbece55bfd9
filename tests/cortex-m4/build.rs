//! Turns the HIL log to replay (`ZERODRIVE_M4_LOG`, default `target/m4-drive.zdlog` relative to
//! this crate) and the host's constructed worst-case scenes into Rust constants in
//! `$OUT_DIR/frames.rs`, using the host crate's own log reader and scene builder. Floats are
//! written as their bits, so the firmware sees exactly what the host recorded.
use std::fmt::Write as _;
use std::path::PathBuf;

use zerodrive_core::observation::Observation;
use zerodrive_core::search::SearchConfig;
use zerodrive_sim::hil::ecu::EcuPlanner;
use zerodrive_sim::hil::log::{LogFrame, read_log};
use zerodrive_sim::worst_case::constructed;

fn f(x: f32) -> String {
    format!("f32::from_bits({:#010x})", x.to_bits())
}

fn observation(out: &mut String, o: &Observation) {
    let e = &o.ego;
    let _ = write!(
        out,
        "Obs {{ ego: VehicleState {{ x: {}, v: {}, half_lane: {}, lane_change: {} }}, \
         acc: AccState {{ v_set: {}, t_set: {} }}, vehicles: &[",
        f(e.x),
        f(e.v),
        e.half_lane,
        e.lane_change,
        f(o.acc.v_set),
        f(o.acc.t_set)
    );
    for v in o.vehicles.iter() {
        let _ = write!(
            out,
            "ObservedVehicle {{ id: {}, x: {}, y: {}, vx: {}, vy: {} }},",
            v.id,
            f(v.x),
            f(v.y),
            f(v.vx),
            f(v.vy)
        );
    }
    out.push_str("] }");
}

fn frame(out: &mut String, fr: &LogFrame) {
    let obs = match fr.observation() {
        Ok(o) => o,
        Err(e) => panic!(
            "frame {} of the log holds an invalid observation: {e}",
            fr.step
        ),
    };
    let _ = write!(
        out,
        "Frame {{ episode: {}, step: {}, planner_seed: {:#x}, obs: ",
        fr.episode, fr.step, fr.planner_seed
    );
    observation(out, &obs);
    out.push_str(", expected: ");
    match &fr.decision {
        Ok(d) => {
            let _ = write!(
                out,
                "Expected::Decision {{ action: {}, policy: {:?}, visits: {:?}, root_value: {:#010x}, \
                 iterations: {}, nodes_used: {} }}",
                d.action,
                d.policy.map(f32::to_bits),
                d.visits,
                d.root_value.to_bits(),
                d.iterations,
                d.nodes_used
            );
        }
        Err(msg) => {
            let _ = write!(out, "Expected::Refused({msg:?})");
        }
    }
    out.push_str(" },\n");
}

fn main() {
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    println!("cargo:rustc-link-search={}", dir.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=ZERODRIVE_M4_LOG");
    let log = std::env::var("ZERODRIVE_M4_LOG")
        .map(PathBuf::from)
        .unwrap_or_else(|_| dir.join("target/m4-drive.zdlog"));
    println!("cargo:rerun-if-changed={}", log.display());
    let file = std::fs::File::open(&log).unwrap_or_else(|e| {
        panic!(
            "cannot open the HIL log {} ({e}); record one with scripts/target-m4.sh or set \
             ZERODRIVE_M4_LOG",
            log.display()
        )
    });
    let (header, frames) = read_log(&mut std::io::BufReader::new(file))
        .unwrap_or_else(|e| panic!("{}: {e}", log.display()));

    let mut out = String::new();
    // The same header → set-up mapping the host's ECU uses (one place for it).
    let setup = EcuPlanner::setup(&header).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
    let case_value = setup.model.case();
    let case = format!("Case::{case_value:?}");
    let network = format!("EvaluatorKind::{:?}", setup.network);
    let search = if setup.search == SearchConfig::MCTS_NN {
        "SearchConfig::MCTS_NN"
    } else if setup.search == SearchConfig::STANDARD_MCTS {
        "SearchConfig::STANDARD_MCTS"
    } else {
        panic!(
            "no firmware constant for the search configuration {:?}",
            setup.search
        )
    };
    let _ = writeln!(out, "pub const CASE: Case = {case};");
    let _ = writeln!(out, "pub const SEARCH: SearchConfig = {search};");
    let _ = writeln!(out, "pub const NETWORK: EvaluatorKind = {network};");
    let _ = writeln!(out, "pub const ITERATIONS: u32 = {};", header.iterations);
    let _ = writeln!(
        out,
        "pub const LOG_DESCRIPTION: &str = {:?};",
        format!(
            "{} case, {} ({}), n = {}, seed {}, {} episode(s), recorded at {}",
            header.case,
            header.agent,
            header.net,
            header.iterations,
            header.seed,
            header.episodes,
            header.source_commit
        )
    );
    let _ = writeln!(out, "pub static FRAMES: [Frame; {}] = [", frames.len());
    for fr in &frames {
        frame(&mut out, fr);
    }
    out.push_str("];\n");

    // The constructed worst cases of the log's case: each a short drive of observations.
    let worst = constructed(case_value);
    let _ = writeln!(out, "pub static WORST: [WorstCase; {}] = [", worst.len());
    for w in &worst {
        let _ = write!(out, "WorstCase {{ class: {:?}, steps: &[", w.class);
        for s in &w.steps {
            observation(&mut out, &s.observation);
            out.push(',');
        }
        out.push_str("] },\n");
    }
    out.push_str("];\n");

    let path = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("frames.rs");
    std::fs::write(&path, out).unwrap();
}
