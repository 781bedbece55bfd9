//! HIL replay: a recorded drive replays bit-exactly in process and through the `zerodrive ecu`
//! child process; damaged logs give errors that name the frame.

use std::io::Cursor;
use std::path::PathBuf;

use zerodrive_core::search::SearchConfig;
use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::agents::{BeliefMode, Net, SearchAgent};
use zerodrive_sim::episode::run_episode;
use zerodrive_sim::hil::ecu::{Request, Response, serve};
use zerodrive_sim::hil::log::{self, LogError, LogHeader, read_log, write_frame};
use zerodrive_sim::hil::{Via, record, replay};
use zerodrive_sim::seeds::episode_seed;

fn header(episodes: u64) -> LogHeader {
    LogHeader {
        case: "exit".into(),
        agent: "mcts-nn".into(),
        net: "i8".into(),
        iterations: 60,
        seed: 1,
        episodes,
        source_commit: "test".into(),
        frames: None,
        nodes: "exact".into(),
        model: "paper-text".into(),
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("zerodrive-hil-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_zerodrive"))
}

#[test]
fn recorded_drive_replays_bit_exactly_in_process_and_via_the_ecu() {
    let dir = scratch("replay");
    let path = dir.join("drive.zdlog");
    let frames = record(&header(2), &path).unwrap();
    assert!(frames > 40);
    for via in [Via::Inproc, Via::Ecu] {
        let r = replay(&path, via, &exe()).unwrap();
        assert_eq!(r.frames, frames);
        assert_eq!(r.mismatches, 0, "{via:?}: frames {:?}", r.first_mismatches);
        assert_eq!(r.latency_us.count, frames);
    }
    // The recorded drive is the drive the evaluation's pf search agent makes.
    let bytes = std::fs::read(&path).unwrap();
    let (_, logged) = read_log(&mut Cursor::new(&bytes)).unwrap();
    let model = GenerativeModel::paper(Case::Exit);
    let mut agent = SearchAgent::new(
        SearchConfig::MCTS_NN,
        60,
        BeliefMode::Pf,
        Net::I8(Box::new(
            zerodrive_core::network::baked::i8_network(
                zerodrive_core::Preset::PaperText,
                Case::Exit,
            )
            .clone(),
        )),
    );
    let ep = run_episode(&model, &mut agent, episode_seed(1, 0), true).unwrap();
    let first: Vec<u8> = logged
        .iter()
        .filter(|f| f.episode == 0)
        .map(|f| f.applied_action)
        .collect();
    let eval: Vec<u8> = ep.trace.iter().map(|s| s.action.index() as u8).collect();
    assert_eq!(first, eval);

    // A changed decision is caught: tamper with one recorded decision and re-frame the file.
    let (h, mut fs) = read_log(&mut Cursor::new(&bytes)).unwrap();
    if let Ok(d) = fs[5].decision.as_mut() {
        d.visits[0] += 1;
    }
    let mut w = Vec::new();
    log::write_header(&mut w, &h).unwrap();
    for f in &fs {
        write_frame(&mut w, f).unwrap();
    }
    let tampered = dir.join("tampered.zdlog");
    std::fs::write(&tampered, w).unwrap();
    let r = replay(&tampered, Via::Inproc, &exe()).unwrap();
    assert_eq!((r.mismatches, r.first_mismatches.clone()), (1, vec![6]));
    let _ = std::fs::remove_dir_all(dir);
}

/// A log of the compact-node controller (the 512 KiB one) names its node kind, replays bit
/// exactly with it, and differs from the exact controller's drive (the encoding is lossy).
#[test]
fn compact_node_logs_replay_with_compact_nodes() {
    let dir = scratch("compact");
    let path = dir.join("compact.zdlog");
    let h = LogHeader {
        nodes: "compact".into(),
        ..header(1)
    };
    let frames = record(&h, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let (read, logged) = read_log(&mut Cursor::new(&bytes)).unwrap();
    assert_eq!(read.nodes, "compact");
    for via in [Via::Inproc, Via::Ecu] {
        let r = replay(&path, via, &exe()).unwrap();
        assert_eq!((r.frames, r.mismatches), (frames, 0), "{via:?}");
    }
    let exact = dir.join("exact.zdlog");
    record(&header(1), &exact).unwrap();
    let (_, exact_frames) = read_log(&mut Cursor::new(&std::fs::read(&exact).unwrap())).unwrap();
    let values = |fs: &[zerodrive_sim::hil::log::LogFrame]| -> Vec<u32> {
        fs.iter()
            .filter_map(|f| f.decision.as_ref().ok().map(|d| d.root_value.to_bits()))
            .collect()
    };
    assert_ne!(values(&logged), values(&exact_frames));
    let bad = LogHeader {
        nodes: "tiny".into(),
        ..header(1)
    };
    let e = record(&bad, &dir.join("bad.zdlog"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("node kind"), "{e}");
}

/// A log of the `authors` preset records its model and replays on it; an unknown model is a
/// clear error, and the committed fixtures (version 1 to 3 headers) read as `paper-text`.
#[test]
fn the_model_preset_is_recorded_and_replayed() {
    let dir = scratch("model");
    let path = dir.join("authors.zdlog");
    let h = LogHeader {
        model: "authors".into(),
        ..header(1)
    };
    let frames = record(&h, &path).unwrap();
    let (read, _) = read_log(&mut Cursor::new(&std::fs::read(&path).unwrap())).unwrap();
    assert_eq!(read.model, "authors");
    for via in [Via::Inproc, Via::Ecu] {
        let r = replay(&path, via, &exe()).unwrap();
        assert_eq!((r.frames, r.mismatches), (frames, 0), "{via:?}");
    }
    let bad = LogHeader {
        model: "paper".into(),
        ..header(1)
    };
    let e = record(&bad, &dir.join("bad.zdlog"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown model"), "{e}");
    let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    for name in [
        "exit-mcts-nn-i8-n2000-seed1.zdlog",
        "exit-mcts-n300-seed3.zdlog",
    ] {
        let bytes = std::fs::read(fixtures.join(name)).unwrap();
        let (h, _) = read_log(&mut Cursor::new(&bytes)).unwrap();
        assert_eq!(h.model, "paper-text", "{name}");
    }
}

#[test]
fn damaged_logs_name_the_frame() {
    let dir = scratch("damaged");
    let path = dir.join("drive.zdlog");
    record(&header(1), &path).unwrap();
    let good = std::fs::read(&path).unwrap();
    let read = |b: &[u8]| read_log(&mut Cursor::new(b)).map(|_| ()).unwrap_err();
    // Offsets: 10 bytes of magic + version, then the header frame.
    let header_len = u32::from_le_bytes(good[10..14].try_into().unwrap()) as usize;
    let frame1 = 10 + 8 + header_len;
    let frame1_len = u32::from_le_bytes(good[frame1..frame1 + 4].try_into().unwrap()) as usize;
    let frame2 = frame1 + 8 + frame1_len;

    // Truncated inside frame 2.
    let e = read(&good[..frame2 + 20]);
    assert!(matches!(e, LogError::Truncated { frame: 2, .. }), "{e}");
    assert!(e.to_string().starts_with("frame 2:"), "{e}");
    // One flipped payload byte in frame 1.
    let mut b = good.clone();
    b[frame1 + 8 + 3] ^= 0x40;
    let e = read(&b);
    assert!(matches!(e, LogError::Crc { frame: 1, .. }), "{e}");
    // Absurd length in frame 2.
    let mut b = good.clone();
    b[frame2..frame2 + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
    let e = read(&b);
    assert!(matches!(e, LogError::TooLong { frame: 2, .. }), "{e}");
    // Wrong version, wrong magic, empty file.
    let mut b = good.clone();
    b[8] = 9;
    assert_eq!(read(&b), LogError::Version(9));
    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(read(&b), LogError::NotALog);
    assert_eq!(read(&[]), LogError::NotALog);
    // A frame whose CRC matches but whose payload is not a frame.
    let mut b = good[..frame1].to_vec();
    write_frame(&mut b, &"not a frame").unwrap();
    let e = read(&b);
    assert!(matches!(e, LogError::Decode { frame: 1, .. }), "{e}");
    // M10 row 2: cut exactly at a frame boundary (after frame 1): the header's count catches it.
    let e = read(&good[..frame2]);
    assert!(matches!(e, LogError::MissingFrames { found: 1, .. }), "{e}");
    assert!(e.to_string().starts_with("frame 2: missing"), "{e}");
    // M10 row 9: a valid CRC over a payload with bytes after its value, and a megabyte of zeros.
    let (h, fs) = read_log(&mut Cursor::new(&good)).unwrap();
    for payload in [
        {
            let mut p = postcard::to_stdvec(&fs[0]).unwrap();
            p.push(0);
            p
        },
        vec![0u8; 1 << 20],
    ] {
        let mut b = Vec::new();
        log::write_header(&mut b, &h).unwrap();
        b.extend((payload.len() as u32).to_le_bytes());
        b.extend(crc32fast::hash(&payload).to_le_bytes());
        b.extend(&payload);
        let e = read(&b);
        assert!(matches!(e, LogError::Decode { frame: 1, .. }), "{e}");
    }
    // replay reports the file and the frame.
    let cut = dir.join("cut.zdlog");
    std::fs::write(&cut, &good[..frame2 + 20]).unwrap();
    let e = replay(&cut, Via::Inproc, &exe()).unwrap_err().to_string();
    assert!(e.contains("cut.zdlog") && e.contains("frame 2"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

/// M10 rows 1 and 10: an ECU asked for 2^32 − 1 iterations answers with an error naming the
/// limit and keeps serving; a log whose every frame is a refusal checks nothing and is refused.
#[test]
fn absurd_configuration_and_empty_logs_are_refused() {
    let mut huge = header(1);
    huge.iterations = u32::MAX;
    let mut input = Vec::new();
    write_frame(&mut input, &Request::Configure(huge)).unwrap();
    write_frame(&mut input, &Request::Configure(header(1))).unwrap();
    write_frame(&mut input, &Request::Shutdown).unwrap();
    let mut output = Vec::new();
    serve(Cursor::new(input), &mut output).unwrap();
    let mut r = Cursor::new(output);
    match log::read_frame::<_, Response>(&mut r, 1).unwrap().unwrap() {
        Response::Error(e) => assert!(e.contains("65534"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        log::read_frame::<_, Response>(&mut r, 2).unwrap().unwrap(),
        Response::Ready
    );

    let dir = scratch("refused");
    let path = dir.join("drive.zdlog");
    record(&header(1), &path).unwrap();
    let (h, mut fs) = read_log(&mut std::io::BufReader::new(
        std::fs::File::open(&path).unwrap(),
    ))
    .unwrap();
    for f in fs.iter_mut() {
        f.decision = Err("refused".into());
    }
    let mut w = Vec::new();
    log::write_header(&mut w, &h).unwrap();
    for f in &fs {
        write_frame(&mut w, f).unwrap();
    }
    let refused = dir.join("refused.zdlog");
    std::fs::write(&refused, w).unwrap();
    let out = std::process::Command::new(exe())
        .args(["replay", refused.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nothing was checked"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn ecu_link_refuses_out_of_order_requests() {
    let mut input = Vec::new();
    let step = Request::Step {
        sequence: 0,
        ego: log::LoggedEgo {
            x: 0.0,
            v: 20.0,
            half_lane: 0,
            lane_change: 0,
            v_set: 25.0,
            t_set: 1.5,
        },
        vehicles: vec![],
    };
    write_frame(&mut input, &step).unwrap();
    let mut bad = header(1);
    bad.agent = "idm".into();
    write_frame(&mut input, &Request::Configure(bad)).unwrap();
    write_frame(&mut input, &Request::Configure(header(1))).unwrap();
    write_frame(&mut input, &Request::Reset(3)).unwrap();
    write_frame(&mut input, &step).unwrap();
    write_frame(&mut input, &Request::Shutdown).unwrap();
    let mut output = Vec::new();
    serve(Cursor::new(input), &mut output).unwrap();
    let mut r = Cursor::new(output);
    let mut next = |k| log::read_frame::<_, Response>(&mut r, k).unwrap().unwrap();
    assert!(matches!(next(1), Response::Error(_)));
    assert!(matches!(next(2), Response::Error(_)));
    assert_eq!(next(3), Response::Ready);
    assert_eq!(next(4), Response::Ready);
    assert!(matches!(next(5), Response::Decision(Ok(_))));
    assert_eq!(next(6), Response::Ready);
    // A corrupted request stream ends the session with an error naming the frame.
    let mut input = Vec::new();
    write_frame(&mut input, &Request::Reset(1)).unwrap();
    let n = input.len();
    input[n - 1] ^= 1;
    let e = serve(Cursor::new(input), Vec::new()).unwrap_err();
    assert!(matches!(e, LogError::Crc { frame: 0, .. }), "{e}");
}

/// Logs committed in `tests/fixtures`, recorded by the planner as it was before the core's
/// `Controller` existed (commit 372040e; the standard-MCTS one re-recorded after M9's correction
/// of standard MCTS, see the folder's README): replaying them through today's controller, in
/// process and through the ECU process, shows that wrapping and the speed work changed no
/// decision.
#[test]
fn committed_logs_from_before_the_controller_replay_bit_exactly() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "zdlog") {
            for via in [Via::Inproc, Via::Ecu] {
                let r = replay(&path, via, &exe()).unwrap();
                assert!(r.frames > 50, "{}", path.display());
                assert_eq!(
                    r.mismatches,
                    0,
                    "{} {via:?}: frames {:?}",
                    path.display(),
                    r.first_mismatches
                );
            }
            n += 1;
        }
    }
    assert_eq!(n, 3, "the three committed logs");
}
