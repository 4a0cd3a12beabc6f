//! The build needs only cargo: no crate of the system font stack (fontconfig, freetype,
//! font-kit) in the locked dependency graph, and pkg-config only as a build dependency of the
//! optional crates that are given their C code or library (zstd-sys, bundled, under the
//! `rerun` feature; mujoco-rs, the library scripts/setup-mujoco.sh fetches), so a plain Rust
//! image without fontconfig's development files builds the workspace. .ci/run also builds
//! with pkg-config's database hidden and checks `cargo tree`.

use std::path::Path;

#[test]
fn the_lock_file_holds_no_system_font_crate() {
    let lock = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../Cargo.lock");
    let text = std::fs::read_to_string(&lock).unwrap();
    let names: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("name = \""))
        .filter_map(|l| l.strip_suffix('"'))
        .collect();
    assert!(
        names.contains(&"plotters") && names.contains(&"ab_glyph"),
        "{names:?}"
    );
    let banned = [
        "yeslogic-fontconfig-sys",
        "servo-fontconfig-sys",
        "font-kit",
        "freetype-sys",
    ];
    let found: Vec<&&str> = names.iter().filter(|n| banned.contains(n)).collect();
    assert!(found.is_empty(), "{} locks {found:?}", lock.display());
    // Which packages depend on pkg-config.
    let users: Vec<&str> = text
        .split("[[package]]")
        .filter(|p| {
            p.lines()
                .any(|l| l.trim() == "\"pkg-config\"," || l.trim().starts_with("\"pkg-config "))
        })
        .filter_map(|p| {
            p.lines()
                .find_map(|l| l.strip_prefix("name = \""))
                .and_then(|l| l.strip_suffix('"'))
        })
        .collect();
    let allowed = ["zstd-sys", "mujoco-rs"];
    assert!(
        users.iter().all(|u| allowed.contains(u)),
        "pkg-config is locked as a dependency of {users:?}; only {allowed:?} may use it"
    );
}
