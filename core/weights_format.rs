// The exported weights file format, shared by core/build.rs and the tests (`#[path]`), so the
// build and the tests refuse exactly the same files. std only: it never enters the core proper.
//
// A file `weights/<case>.safetensors` holds little-endian f32 tensors, for each layer and
// calibration point of the layer table (src/network/layers.rs, included below):
//   <layer>.weight  [out, in]
//   <layer>.bias    [out]
//   calib.<point>   [2]         (min, max) — the int8 calibration ranges
// Extra tensors are refused, so a typo in a name cannot silently drop a layer.

#[path = "src/network/layers.rs"]
#[allow(dead_code)]
pub mod layers;

pub use layers::{CALIBRATION_POINTS as CALIBRATION, LAYERS};

/// A validated weights file: per layer `(weight row-major, bias)`, and the calibration ranges.
pub struct WeightsFile {
    pub layers: Vec<(Vec<f32>, Vec<f32>)>,
    pub calibration: Vec<[f32; 2]>,
}

fn read_tensor(
    st: &safetensors::SafeTensors<'_>,
    name: &str,
    shape: &[usize],
) -> Result<Vec<f32>, String> {
    let t = st
        .tensor(name)
        .map_err(|_| format!("tensor `{name}` is missing"))?;
    if t.dtype() != safetensors::Dtype::F32 {
        return Err(format!(
            "tensor `{name}` has dtype {:?}, expected F32",
            t.dtype()
        ));
    }
    if t.shape() != shape {
        return Err(format!(
            "tensor `{name}` has shape {:?}, expected {shape:?}",
            t.shape()
        ));
    }
    let data: Vec<f32> = t
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Err(format!(
            "tensor `{name}` has a non-finite value at flat index {i}"
        ));
    }
    Ok(data)
}

/// Parses and validates a weights file; the error names the offending tensor.
pub fn parse(bytes: &[u8]) -> Result<WeightsFile, String> {
    let st = safetensors::SafeTensors::deserialize(bytes)
        .map_err(|e| format!("not a valid safetensors file: {e}"))?;
    let mut expected = Vec::new();
    let mut layers = Vec::new();
    for layer in LAYERS {
        let (name, out, inp) = (layer.name, layer.out, layer.inputs);
        let w = read_tensor(&st, &format!("{name}.weight"), &[out, inp])?;
        let b = read_tensor(&st, &format!("{name}.bias"), &[out])?;
        layers.push((w, b));
        expected.push(format!("{name}.weight"));
        expected.push(format!("{name}.bias"));
    }
    let mut calibration = Vec::new();
    for point in CALIBRATION {
        let name = format!("calib.{point}");
        let r = read_tensor(&st, &name, &[2])?;
        if r[0] > r[1] {
            return Err(format!(
                "tensor `{name}` has min {} above max {}",
                r[0], r[1]
            ));
        }
        calibration.push([r[0], r[1]]);
        expected.push(name);
    }
    for name in st.names() {
        if !expected.iter().any(|e| e == name) {
            return Err(format!("tensor `{name}` is not part of the network"));
        }
    }
    Ok(WeightsFile {
        layers,
        calibration,
    })
}
