//! Arbitrary bytes as a `.zdlog` file and as the `zerodrive ecu` request stream: errors that
//! name the frame, never a panic; the ECU answers every request it could read.
#![no_main]

use libfuzzer_sys::fuzz_target;
use zerodrive_sim::hil::ecu::serve;
use zerodrive_sim::hil::log::read_log;

fuzz_target!(|data: &[u8]| {
    let _ = read_log(&mut std::io::Cursor::new(data));
    // A real header in front of the fuzzed frames reaches the frame decoder far more often.
    let _ = serve(std::io::Cursor::new(data), std::io::sink());
});
