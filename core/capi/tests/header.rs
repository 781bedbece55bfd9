//! The committed header `include/zerodrive.h` is what cbindgen generates from `src/lib.rs`.
//! After changing the ABI, regenerate it with `ZERODRIVE_BLESS=1 cargo test -p zerodrive-capi
//! --test header`.

use std::path::Path;

#[test]
fn header_matches_the_source() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen failed")
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = dir.join("include/zerodrive.h");
    if std::env::var_os("ZERODRIVE_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/zerodrive.h drifted from src/lib.rs; regenerate with ZERODRIVE_BLESS=1"
    );
}
