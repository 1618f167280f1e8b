//! Sets `cfg(shared_meshes)` when `../shared/meshes` (the real test meshes beside the
//! repository) exists, so that the tests over it are marked `ignored` by the test
//! harness, visibly, on a clone without it, instead of passing without running.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(shared_meshes)");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes");
    // Re-run when the folder appears or goes away.
    println!("cargo::rerun-if-changed={}", dir.display());
    if dir.is_dir() {
        println!("cargo::rustc-cfg=shared_meshes");
    }
}
