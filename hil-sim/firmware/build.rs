//! Puts `memory.x` where the linker finds it.

fn main() {
    let out = std::path::PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    let memory = std::fs::read("memory.x").unwrap_or_default();
    let _ = std::fs::write(out.join("memory.x"), memory);
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
