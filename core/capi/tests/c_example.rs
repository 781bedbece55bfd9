//! The C example control loop (`examples/control_loop.c`) compiled by gcc with
//! `-Wall -Wextra -Werror` against the static library, run on a log replayed from a simulated
//! drive, compared decision by decision with the same calls made from Rust, and run under
//! valgrind memcheck. gcc and valgrind must be installed (`.ci/run` installs them; on Debian
//! `apt-get install gcc valgrind`). Without them these tests print what is missing and pass as
//! SKIPPED — unless `ZERODRIVE_REQUIRE_C_TOOLS` is set (as `.ci/run` does), then they fail.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use zerodrive_capi::*;
use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::agents::{AgentInput, AgentKind};
use zerodrive_sim::episode::initial_state;
use zerodrive_sim::seeds::{self, Stream, episode_seed};
use zerodrive_sim::sensor;

/// Observations of the first `steps` steps of exit-case evaluation episode 0 (IDM/MOBIL drives).
fn drive(steps: usize) -> Vec<ZdObservation> {
    let model = GenerativeModel::paper(Case::Exit);
    let p = *model.params();
    let es = episode_seed(1, 0);
    let (mut scene, drivers) = initial_state(Case::Exit, &p, es);
    let mut traffic = seeds::rng(es, Stream::Traffic);
    let mut agent = AgentKind::IdmMobil.build();
    let mut out = Vec::new();
    for step in 0..steps {
        let obs = sensor::observe(&scene, &p);
        let mut o = ZdObservation {
            ego_x: obs.ego.x,
            ego_v: obs.ego.v,
            ego_half_lane: obs.ego.half_lane,
            ego_lane_change: obs.ego.lane_change,
            v_set: obs.acc.v_set,
            t_set: obs.acc.t_set,
            count: obs.vehicles.len() as u32,
            vehicles: [ZdVehicle::default(); 20],
            sequence: step as u32,
        };
        for (dst, v) in o.vehicles.iter_mut().zip(&obs.vehicles) {
            *dst = ZdVehicle {
                id: v.id,
                x: v.x,
                y: v.y,
                vx: v.vx,
                vy: v.vy,
            };
        }
        out.push(o);
        let legal = model.legal_actions(&scene, &drivers).unwrap();
        let a = agent.act(&AgentInput {
            scene: &scene,
            drivers: &drivers,
            model: &model,
            legal,
        });
        if model
            .step(&mut scene, &drivers, a, &mut traffic)
            .unwrap()
            .terminal
        {
            break;
        }
    }
    out
}

fn write_log(obs: &[ZdObservation], path: &Path) {
    let mut t = String::new();
    for o in obs {
        // `{:?}` prints the shortest text that parses back to the same f32, so C reads the
        // exact values.
        write!(
            t,
            "{:?} {:?} {} {} {:?} {:?} {}",
            o.ego_x, o.ego_v, o.ego_half_lane, o.ego_lane_change, o.v_set, o.t_set, o.count
        )
        .unwrap();
        for v in &o.vehicles[..o.count as usize] {
            write!(t, " {} {:?} {:?} {:?} {:?}", v.id, v.x, v.y, v.vx, v.vy).unwrap();
        }
        t.push('\n');
    }
    std::fs::write(path, t).unwrap();
}

/// `<step> <action> <iterations> ok` lines, as the C program prints them, from Rust calls.
fn rust_reference(obs: &[ZdObservation], iterations: u32) -> String {
    let mut memory = vec![0u64; zd_planner_size().div_ceil(8)];
    assert!(zd_planner_align() <= 8);
    let mut p: *mut ZdPlanner = std::ptr::null_mut();
    let bytes = memory.len() * 8;
    // SAFETY: `memory` is a live, 8-aligned buffer of `bytes` bytes, `p` a valid out-pointer.
    let s = unsafe { zd_planner_init(memory.as_mut_ptr().cast(), bytes, 1, 1, &mut p) };
    assert_eq!(s, ZdStatus::Ok);
    let mut out = String::new();
    for (k, o) in obs.iter().enumerate() {
        let mut d = ZdDecision::default();
        // SAFETY: `p` is the live handle from above; `o` and `d` are valid references.
        let s = unsafe { zd_observe(p, o) };
        assert_eq!(s, ZdStatus::Ok);
        let s = unsafe { zd_decide(p, iterations, 0, None, std::ptr::null_mut(), &mut d) };
        assert_eq!(s, ZdStatus::Ok);
        writeln!(out, "{k} {} {} ok", d.action, d.iterations).unwrap();
    }
    out
}

/// Builds the static library with the cargo running this test (a `cargo test` builds only the
/// rlib), in its own target folder so it never waits on the outer build's lock.
fn staticlib() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = root.join("../../target/capi-staticlib");
    let out = Command::new(env!("CARGO"))
        .args(["build", "--release", "-p", "zerodrive-capi", "--target-dir"])
        .arg(&target)
        .current_dir(root)
        .output()
        .expect("cannot run cargo");
    assert!(
        out.status.success(),
        "building the static library failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target.join("release/libzerodrive_capi.a");
    assert!(lib.exists(), "{} not built", lib.display());
    lib
}

fn compile(dir: &Path) -> PathBuf {
    compile_example(dir, "control_loop", &[])
}

/// Compiles `examples/<name>.c` against the static library, with extra gcc flags.
fn compile_example(dir: &Path, name: &str, flags: &[&str]) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bin = dir.join(name);
    let out = Command::new("gcc")
        .args([
            "-std=c11",
            "-D_POSIX_C_SOURCE=200809L",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-O2",
            "-g",
        ])
        .arg("-I")
        .arg(root.join("include"))
        .args(flags)
        .arg(root.join(format!("examples/{name}.c")))
        .arg(staticlib())
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&bin)
        .output()
        .expect("gcc not found (install it: .ci/run does)");
    assert!(
        out.status.success(),
        "gcc failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    bin
}

/// Whether `gcc` and `valgrind` run; if not, says which is missing and how to get it, and fails
/// when `ZERODRIVE_REQUIRE_C_TOOLS` is set.
fn c_tools_present(test: &str) -> bool {
    let runs = |tool: &str| {
        Command::new(tool)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let missing: Vec<&str> = ["gcc", "valgrind"]
        .into_iter()
        .filter(|t| !runs(t))
        .collect();
    if missing.is_empty() {
        return true;
    }
    let msg = format!(
        "{test}: {} not found — install with `apt-get install gcc valgrind` (.ci/run does)",
        missing.join(" and ")
    );
    if std::env::var_os("ZERODRIVE_REQUIRE_C_TOOLS").is_some() {
        panic!("{msg}");
    }
    // Straight to stderr, past the test harness's capture, so that the skip is seen.
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "SKIPPED: {msg}");
    false
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("zerodrive-capi-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn c_control_loop_matches_rust_and_is_clean_under_valgrind() {
    if !c_tools_present("c_control_loop_matches_rust_and_is_clean_under_valgrind") {
        return;
    }
    let dir = scratch("c");
    let bin = compile(&dir);
    let obs = drive(40);
    let log = dir.join("drive.log");
    write_log(&obs, &log);
    let expected = rust_reference(&obs, 200);
    for mode in [None, Some("--static")] {
        let out = Command::new(&bin)
            .arg(&log)
            .args(["1", "200"])
            .args(mode)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            expected,
            "mode {mode:?}"
        );
    }

    // Memcheck on a short log: no invalid access, no definite leak.
    let short = dir.join("short.log");
    write_log(&obs[..8], &short);
    let out = Command::new("valgrind")
        .args([
            "--error-exitcode=99",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite",
        ])
        .arg(&bin)
        .arg(&short)
        .args(["1", "30"])
        .output()
        .expect("valgrind not found (install it: .ci/run does)");
    assert!(
        out.status.success(),
        "valgrind reported errors:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_calls_get_status_codes() {
    if !c_tools_present("bad_calls_get_status_codes") {
        return;
    }
    let mut p: *mut ZdPlanner = std::ptr::null_mut();
    let mut small = [0u64; 4];
    // SAFETY: every pointer passed is null, or a live local of the stated size.
    unsafe {
        assert_eq!(
            zd_planner_init(std::ptr::null_mut(), 0, 1, 0, &mut p),
            ZdStatus::NullPointer
        );
        assert_eq!(
            zd_planner_init(small.as_mut_ptr().cast(), 32, 1, 0, &mut p),
            ZdStatus::BufferTooSmall
        );
        let mut big = vec![0u64; zd_planner_size() / 8 + 2];
        let len = big.len() * 8 - 1;
        let misaligned = big.as_mut_ptr().cast::<u8>().add(1).cast();
        assert_eq!(
            zd_planner_init(misaligned, len, 1, 0, &mut p),
            ZdStatus::Misaligned
        );
        assert_eq!(
            zd_planner_init(big.as_mut_ptr().cast(), len, 7, 0, &mut p),
            ZdStatus::InvalidInput
        );
        assert_eq!(
            zd_planner_init(big.as_mut_ptr().cast(), len, 0, 0, &mut p),
            ZdStatus::Ok
        );
        let mut d = ZdDecision::default();
        assert_eq!(
            zd_decide(p, 10, 0, None, std::ptr::null_mut(), &mut d),
            ZdStatus::NoObservation
        );
        let mut o = drive(1)[0];
        o.count = 21;
        assert_eq!(zd_observe(p, &o), ZdStatus::InvalidObservation);
        o.count = 1;
        o.ego_v = f32::NAN;
        assert_eq!(zd_observe(p, &o), ZdStatus::InvalidInput);
        let mut o = drive(1)[0];
        if o.count >= 2 {
            o.vehicles[1].id = o.vehicles[0].id;
            assert_eq!(zd_observe(p, &o), ZdStatus::InvalidObservation);
        }
        let o = drive(1)[0];
        assert_eq!(zd_observe(p, &o), ZdStatus::Ok);
        assert_eq!(
            zd_decide(p, 0, 0, None, std::ptr::null_mut(), &mut d),
            ZdStatus::EmptyBudget
        );
        assert_eq!(
            zd_decide(p, 2001, 0, None, std::ptr::null_mut(), &mut d),
            ZdStatus::InvalidInput
        );
        assert_eq!(
            zd_decide(p, 5, 0, None, std::ptr::null_mut(), std::ptr::null_mut()),
            ZdStatus::NullPointer
        );
        assert_eq!(
            zd_decide(p, 5, 0, None, std::ptr::null_mut(), &mut d),
            ZdStatus::Ok
        );
        assert!(d.action < 5 && d.iterations == 5);
        assert_eq!(
            zd_decide(
                std::ptr::null_mut(),
                5,
                0,
                None,
                std::ptr::null_mut(),
                &mut d
            ),
            ZdStatus::NullPointer
        );
        // Every status has its own message; any other integer a safe "unknown" one.
        let message = |c: i32| {
            std::ffi::CStr::from_ptr(zd_status_message(c))
                .to_str()
                .unwrap()
        };
        let known: Vec<&str> = (0..=12).map(message).collect();
        assert!(
            known
                .iter()
                .all(|m| !m.is_empty() && *m != "unknown status code")
        );
        let mut unique = known.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), known.len());
        for c in [13, 100, -1, i32::MIN, i32::MAX] {
            assert_eq!(message(c), "unknown status code");
        }
    }
}

/// M10 rows 3–8 from C: unknown status codes, re-entry from the clock callback, fully written
/// decisions, handles to garbage, released static handles — clean under valgrind memcheck and
/// under AddressSanitizer + UndefinedBehaviorSanitizer.
#[test]
fn c_abi_abuse_is_refused_cleanly() {
    if !c_tools_present("c_abi_abuse_is_refused_cleanly") {
        return;
    }
    let dir = scratch("abuse");
    let plain = compile_example(&dir, "bad_calls", &[]);
    let out = Command::new(&plain).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for row in 3..=8 {
        assert!(
            stdout.contains(&format!("ok {row} ")),
            "row {row} not checked:\n{stdout}"
        );
    }
    let out = Command::new("valgrind")
        .args([
            "--error-exitcode=99",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite",
        ])
        .arg(&plain)
        .output()
        .expect("valgrind not found (install it: .ci/run does)");
    assert!(
        out.status.success(),
        "valgrind:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let sanitized = compile_example(
        &dir,
        "bad_calls",
        &[
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            "-fno-omit-frame-pointer",
        ],
    );
    let out = Command::new(&sanitized)
        .env("ASAN_OPTIONS", "detect_leaks=1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sanitizers:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(dir);
}
