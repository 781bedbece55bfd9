//! Links the C runtime for the binary's `main`: without `std`, nothing else brings in libc,
//! whose start files call the `main` defined in src/main.rs.
fn main() {
    println!("cargo:rustc-link-arg-bins=-lc");
}
