//! The build needs only cargo: no crate of the system font stack (fontconfig, freetype,
//! font-kit) nor pkg-config in the locked dependency graph, so a plain Rust image without
//! fontconfig's development files builds the workspace. .ci/run also builds with
//! pkg-config's database hidden and checks `cargo tree`.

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
        "pkg-config",
    ];
    let found: Vec<&&str> = names.iter().filter(|n| banned.contains(n)).collect();
    assert!(found.is_empty(), "{} locks {found:?}", lock.display());
}
