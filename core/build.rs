//! Bakes the network weights into the core: reads `<case>.safetensors` for both cases of the
//! `paper-text` preset and `authors/<case>.safetensors` for the `authors` preset from the
//! folder named by the environment variable `ZERODRIVE_WEIGHTS_DIR`, else from the crate's own
//! `weights/` if it has one (a packaged or vendored crate), else from the workspace's `../weights`
//! (see the crate's README.md); validates names,
//! shapes and finiteness (a build error naming the tensor otherwise), quantises them with the
//! core's own `src/network/quantize.rs`, and writes f32 and int8 `static`s into
//! `$OUT_DIR/weights.rs`, which `src/network/baked.rs` includes. A changed weights file, or a
//! changed `ZERODRIVE_WEIGHTS_DIR`, rebuilds the core.

#[path = "src/network/quantize.rs"]
#[allow(dead_code)]
mod quantize;
#[path = "weights_format.rs"]
mod weights_format;

use std::fmt::Write;
use std::path::PathBuf;

fn floats(xs: &[f32]) -> String {
    let mut s = String::from("[");
    for x in xs {
        let _ = write!(s, "f32::from_bits({:#010x}),", x.to_bits());
    }
    s.push(']');
    s
}

fn ints<T: std::fmt::Display>(xs: &[T]) -> String {
    let mut s = String::from("[");
    for x in xs {
        let _ = write!(s, "{x},");
    }
    s.push(']');
    s
}

fn float_rows(xs: &[f32], cols: usize) -> String {
    let mut s = String::from("[");
    for row in xs.chunks(cols) {
        s.push_str(&floats(row));
        s.push(',');
    }
    s.push(']');
    s
}

/// Writes the statics `<PREFIX><CASE>_F32`, `_CALIBRATION` and `_I8` of one weights file
/// (`source`, relative to the weights folder).
fn emit_case(
    out: &mut String,
    prefix: &str,
    case: &str,
    source: &str,
    file: &weights_format::WeightsFile,
) {
    let upper = format!("{prefix}{}", case.to_uppercase());
    let _ = writeln!(
        out,
        "/// f32 weights of the {case} case, from `weights/{source}`."
    );
    let _ = writeln!(
        out,
        "pub static {upper}_F32: NetworkWeights = NetworkWeights {{"
    );
    for (layer, (w, b)) in weights_format::LAYERS.iter().zip(&file.layers) {
        let _ = writeln!(
            out,
            "    {}: Dense {{ weight: {}, bias: {} }},",
            layer.name,
            float_rows(w, layer.inputs),
            floats(b)
        );
    }
    let _ = writeln!(out, "}};");
    let ranges: Vec<String> = file.calibration.iter().map(|r| floats(r)).collect();
    let _ = writeln!(out, "/// int8 calibration ranges of the {case} case.");
    let _ = writeln!(
        out,
        "pub static {upper}_CALIBRATION: ActivationRanges = ActivationRanges {{ ranges: [{}] }};",
        ranges.join(",")
    );

    // Quantise exactly as QuantizedNetwork::from_f32 does, with the same arithmetic, in the
    // blocks of the target's LANES (this script's own cfg is the host's).
    let arm = std::env::var("CARGO_CFG_TARGET_ARCH").is_ok_and(|a| a == "arm");
    let lanes = quantize::lanes(arm);
    let acts: Vec<quantize::ActivationQuant> = file
        .calibration
        .iter()
        .map(|r| quantize::activation_params(r[0], r[1]))
        .collect();
    let _ = writeln!(out, "/// int8 network of the {case} case.");
    let _ = writeln!(
        out,
        "pub static {upper}_I8: QuantizedNetwork = QuantizedNetwork {{"
    );
    for (layer, (w, b)) in weights_format::LAYERS.iter().zip(&file.layers) {
        // Each layer reads and writes the points the table wires it to, as in from_f32.
        let (name, o, inp) = (layer.name, &layer.out, &layer.inputs);
        let (a_in, a_out) = (layer.input_point, layer.output_point);
        let (mut wq, mut bq, mut m, mut r, mut sc) = (
            vec![0i8; o * inp],
            vec![0i32; *o],
            vec![0i32; *o],
            vec![0i32; *o],
            vec![0f32; *o],
        );
        quantize::quantize_layer(
            w,
            b,
            acts[a_in].scale,
            a_out.map(|k| acts[k]),
            &mut wq,
            &mut bq,
            &mut m,
            &mut r,
            &mut sc,
        )
        .unwrap_or_else(|e| panic!("zerodrive-core: layer {name}: {e}"));
        // As QDense::from_dense: the weights in blocks of LANES output channels, column-major,
        // two channels of one input per `int8::pair` (a const fn, so the static stays a
        // constant); the shifts precomputed.
        let z_in = acts[a_in].zero_point;
        let at = |c: usize, i: usize| {
            if c < *o && i < *inp {
                wq[c * inp + i]
            } else {
                0
            }
        };
        let blocks: Vec<String> = (0..o.div_ceil(lanes))
            .map(|b| {
                // Padded to a power of two, as QDense's COLS.
                let columns: Vec<String> = (0..inp.next_power_of_two())
                    .map(|i| {
                        let ps: Vec<String> = (0..lanes / 2)
                            .map(|j| {
                                let c = lanes * b + 2 * j;
                                format!("pair({},{})", at(c, i), at(c + 1, i))
                            })
                            .collect();
                        format!("[{}]", ps.join(","))
                    })
                    .collect();
                format!("[{}]", columns.join(","))
            })
            .collect();
        let (shift, half): (Vec<u32>, Vec<i64>) =
            r.iter().map(|&r| quantize::requant_shift(r)).unzip();
        let floor: Vec<i32> = (0..*o)
            .map(|c| quantize::relu_floor(m[c], shift[c], half[c]))
            .collect();
        let _ = writeln!(
            out,
            "    {name}: QDense {{ weight: [{}], bias: {}, input_zero: {z_in}, multiplier: {}, shift: {}, half: {}, relu_floor: {}, weight_scale: {} }},",
            blocks.join(","),
            ints(&bq),
            ints(&m),
            ints(&shift),
            ints(&half),
            ints(&floor),
            floats(&sc)
        );
    }
    let act_src: Vec<String> = acts
        .iter()
        .map(|a| {
            format!(
                "ActivationQuant {{ scale: f32::from_bits({:#010x}), zero_point: {} }}",
                a.scale.to_bits(),
                a.zero_point
            )
        })
        .collect();
    let _ = writeln!(out, "    activations: [{}],", act_src.join(", "));
    let _ = writeln!(out, "}};");
}

fn main() {
    println!("cargo:rerun-if-env-changed=ZERODRIVE_WEIGHTS_DIR");
    println!("cargo:rerun-if-changed=weights_format.rs");
    println!("cargo:rerun-if-changed=src/network/quantize.rs");
    println!("cargo:rerun-if-changed=src/network/layers.rs");
    let manifest =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let dir = std::env::var_os("ZERODRIVE_WEIGHTS_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            // The crate's own `weights/` (a packaged or vendored copy), else the workspace's.
            let own = manifest.join("weights");
            if own.join("exit.safetensors").exists() {
                own
            } else {
                manifest.join("../weights")
            }
        });
    println!("cargo:rerun-if-changed={}", dir.display());
    println!(
        "cargo:rerun-if-changed={}",
        manifest.join("weights").display()
    );
    println!("cargo:rerun-if-env-changed=ZERODRIVE_BOOTSTRAP_WEIGHTS");
    // The layer widths' build-time knob (`layers::width`): the baked tables follow it.
    for var in [
        "ZERODRIVE_SLOT_WIDTH",
        "ZERODRIVE_DENSE_WIDTH",
        "ZERODRIVE_HEAD_WIDTH",
    ] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    let bootstrap = std::env::var_os("ZERODRIVE_BOOTSTRAP_WEIGHTS").is_some();
    let mut out =
        String::from("// Generated by core/build.rs from the weights files. Do not edit.\n");
    // (static name prefix, file name prefix) of each preset's networks.
    let presets = [("", ""), ("AUTHORS_", "authors/")];
    for ((prefix, sub), case) in presets
        .iter()
        .flat_map(|p| ["continuous", "exit"].map(|c| (p, c)))
    {
        let source = format!("{sub}{case}.safetensors");
        let path = dir.join(&source);
        println!("cargo:rerun-if-changed={}", path.display());
        if bootstrap && !path.exists() {
            // Only to build the host once so that `zerodrive init-weights` can write the first
            // files; never used for a shipped build.
            println!(
                "cargo:warning=ZERODRIVE_BOOTSTRAP_WEIGHTS: {} missing, baking zero weights",
                path.display()
            );
            let zero = weights_format::WeightsFile {
                layers: weights_format::LAYERS
                    .iter()
                    .map(|l| (vec![0.0; l.out * l.inputs], vec![0.0; l.out]))
                    .collect(),
                calibration: vec![[0.0, 1.0]; weights_format::CALIBRATION.len()],
            };
            emit_case(&mut out, prefix, case, &source, &zero);
            continue;
        }
        let bytes = std::fs::read(&path).unwrap_or_else(|e| {
            panic!("zerodrive-core: cannot read weights file {}: {e} (set ZERODRIVE_WEIGHTS_DIR or run `zerodrive init-weights`)", path.display())
        });
        let file = weights_format::parse(&bytes).unwrap_or_else(|e| {
            panic!(
                "zerodrive-core: invalid weights file {}: {e}",
                path.display()
            )
        });
        emit_case(&mut out, prefix, case, &source, &file);
    }
    let target =
        PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("weights.rs");
    std::fs::write(&target, out)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", target.display()));
}
