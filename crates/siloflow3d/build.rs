//! Builds the one source as the 3-D engine: `cfg(dim3)` switches the math aliases.
fn main() {
    println!("cargo::rustc-cfg=dim3");
}
