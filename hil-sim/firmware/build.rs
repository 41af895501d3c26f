//! Puts the memory layout where the linker finds it, as `memory.x`:
//! `memory-emulator.x` (the emulator's memory), or `memory-budget.x` with
//! the feature `budget` (the reference processor's: an over-budget build
//! fails to link). Neither file is called `memory.x` in the crate: the
//! linker would find that one first, in its working directory.

fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    let source = if std::env::var_os("CARGO_FEATURE_BUDGET").is_some() {
        "memory-budget.x"
    } else {
        "memory-emulator.x"
    };
    let memory = std::fs::read(source).unwrap_or_default();
    let _ = std::fs::write(out.join("memory.x"), memory);
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory-emulator.x");
    println!("cargo:rerun-if-changed=memory-budget.x");
    println!("cargo:rerun-if-changed=build.rs");
}
