//! End-to-end test of the hidden `touchfit plots-selftest`: the three report figures render
//! with the machine's fonts, and an unwritable folder gives a one-line error.

use std::process::Command;

#[test]
fn plots_selftest_writes_three_pngs() {
    let dir = std::env::temp_dir().join(format!("touchfit-plots-selftest-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(["plots-selftest", "--out"])
        .arg(&dir)
        .output()
        .expect("the touchfit binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["forces.png", "topview.png", "success.png"] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
        // A blank 1000x600 white PNG compresses to a few kB; a real figure is larger.
        assert!(bytes.len() > 20_000, "{name}: only {} bytes", bytes.len());
    }
    std::fs::remove_dir_all(&dir).unwrap();

    // A file where the folder should be: one line on stderr, non-zero exit, no panic.
    let file = std::env::temp_dir().join(format!("touchfit-plots-notadir-{}", std::process::id()));
    std::fs::write(&file, "x").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(["plots-selftest", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("creating"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    std::fs::remove_file(&file).unwrap();
}
