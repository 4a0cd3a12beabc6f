//! With the `engine` feature, binaries and tests of this crate find libmujoco at run time
//! through an rpath to MUJOCO_DYNAMIC_LINK_DIR (set by .cargo/config.toml to the folder
//! scripts/setup-mujoco.sh fills); mujoco-rs's own build script links it.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_ENGINE").is_none() {
        return;
    }
    let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") else {
        panic!(
            "the `engine` feature needs MuJoCo: run scripts/setup-mujoco.sh (it fills \
             .mujoco/ and .cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR there)"
        );
    };
    let dir = std::path::PathBuf::from(dir);
    if !dir.join("libmujoco.so").is_file() {
        panic!(
            "MUJOCO_DYNAMIC_LINK_DIR={} holds no libmujoco.so: run scripts/setup-mujoco.sh",
            dir.display()
        );
    }
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
}
