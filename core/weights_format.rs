// The exported weights file format, shared by core/build.rs and the tests (`#[path]`), so the
// build and the tests refuse exactly the same files. std only: it never enters the core proper.
//
// A file `weights/<case>.safetensors` holds little-endian f32 tensors:
//   <layer>.weight  [out, in]   for layer in slot1 slot2 dense1 dense2 policy1 policy2 value1 value2
//   <layer>.bias    [out]
//   calib.<point>   [2]         (min, max) for point in slot_input slot1 dense1_input dense1
//                               dense2 policy1 value1 — the int8 calibration ranges
// Extra tensors are refused, so a typo in a name cannot silently drop a layer.

/// Layer names and `(out, in)` shapes, in forward order.
pub const LAYERS: [(&str, usize, usize); 8] = [
    ("slot1", 32, 4),
    ("slot2", 32, 32),
    ("dense1", 64, 39),
    ("dense2", 64, 64),
    ("policy1", 32, 64),
    ("policy2", 5, 32),
    ("value1", 32, 64),
    ("value2", 1, 32),
];

/// Calibration points, in order.
pub const CALIBRATION: [&str; 7] = [
    "slot_input",
    "slot1",
    "dense1_input",
    "dense1",
    "dense2",
    "policy1",
    "value1",
];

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
    for (name, out, inp) in LAYERS {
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
