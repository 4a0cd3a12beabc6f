//! With the `mujoco` feature the binary links libmujoco (through touchfit-mujoco and
//! mujoco-rs) and finds it at run time through an rpath to MUJOCO_DYNAMIC_LINK_DIR, which
//! .cargo/config.toml points at the folder scripts/setup-mujoco.sh fills. Without the
//! feature this does nothing.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    // touchfit-mujoco's build script has checked that the library is there.
    if let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") {
        let dir = std::path::PathBuf::from(dir);
        println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
    }
}
