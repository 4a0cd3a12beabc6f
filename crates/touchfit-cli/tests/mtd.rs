//! End-to-end tests of `touchfit mtd` on the sample meshes in tasks/meshes/.

use std::path::PathBuf;
use std::process::Command;

fn meshes() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tasks/meshes")
}

fn run(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn mtd_json(a: &str, b: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["mtd", a, b, "--json"];
    args.extend_from_slice(extra);
    let (ok, out, err) = run(&args);
    assert!(ok, "stderr: {err}");
    serde_json::from_str(&out).expect("JSON output")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("touchfit-mtd-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn cube_and_octahedron_at_known_poses() {
    let cube = meshes().join("cube.obj");
    let octa = meshes().join("octahedron.stl");
    let (cube, octa) = (cube.to_str().unwrap(), octa.to_str().unwrap());
    // 10 cm cube at the origin, octahedron (circumradius 5 cm) 20 cm along x: its vertex is
    // at x = 0.15, the cube face at x = 0.05.
    for method in ["fast", "exact"] {
        let v = mtd_json(
            cube,
            octa,
            &["--pose-b", "0.2,0,0,0,0,0", "--method", method],
        );
        assert!((v["mtd"].as_f64().unwrap() - 0.1).abs() < 1e-12, "{v}");
        assert_eq!(v["method"], method);
        assert_eq!(v["fallback"], false);
    }
    // Rotated by 0.3 rad about z and pushed in: the vertex at -x reaches
    // 0.08 - 0.05 cos(0.3) < 0.05: overlap.
    let depth = 0.05 - (0.08 - 0.05 * 0.3f64.cos());
    for method in ["fast", "exact"] {
        let v = mtd_json(
            cube,
            octa,
            &["--pose-b", "0.08,0.01,0,0,0,0.3", "--method", method],
        );
        assert!((v["mtd"].as_f64().unwrap() + depth).abs() < 1e-12, "{v}");
    }
    // Moving A instead of B by the opposite offset gives the same MTD.
    let v = mtd_json(cube, octa, &["--pose-a", "-0.2,0,0,0,0,0"]);
    assert!((v["mtd"].as_f64().unwrap() - 0.1).abs() < 1e-12, "{v}");
    // Text output names the state.
    let (ok, out, _) = run(&["mtd", cube, octa, "--pose-b", "0.2,0,0,0,0,0"]);
    assert!(ok && out.contains("apart"), "{out}");
}

#[test]
fn binary_stl_written_by_the_library_is_read_back() {
    let m =
        touchfit::geometry::ConvexMesh::cuboid("box", &nalgebra::Vector3::new(0.5, 0.25, 0.125))
            .unwrap();
    let p = tmp("box.stl");
    std::fs::write(&p, touchfit::geometry::mesh_to_stl_binary(&m)).unwrap();
    let cube = meshes().join("cube.obj");
    let v = mtd_json(
        p.to_str().unwrap(),
        cube.to_str().unwrap(),
        &["--pose-b", "0,0,1,0,0,0"],
    );
    // Box top at z = 0.125, cube bottom at 1 - 0.05.
    assert!((v["mtd"].as_f64().unwrap() - 0.825).abs() < 1e-12, "{v}");
}

#[test]
fn bad_inputs_fail_with_one_line_naming_the_problem() {
    let cube = meshes().join("cube.obj");
    let cube = cube.to_str().unwrap();
    // A dented cube: one corner pushed inside.
    let dented = std::fs::read_to_string(meshes().join("cube.obj"))
        .unwrap()
        .replace("v  0.05  0.05  0.05", "v  0.03  0.03  0.03");
    let p = tmp("dented.obj");
    std::fs::write(&p, dented).unwrap();
    let (ok, _, err) = run(&["mtd", p.to_str().unwrap(), cube]);
    assert!(!ok);
    assert!(
        err.contains("dented.obj") && err.contains("not convex"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // Empty file.
    let e = tmp("empty.stl");
    std::fs::write(&e, b"").unwrap();
    let (ok, _, err) = run(&["mtd", cube, e.to_str().unwrap()]);
    assert!(
        !ok && err.contains("empty.stl") && err.contains("empty"),
        "{err}"
    );
    // Unknown format, missing file, bad pose.
    let (ok, _, err) = run(&["mtd", cube, "mesh.ply"]);
    assert!(!ok && err.contains("mesh.ply"), "{err}");
    let (ok, _, err) = run(&["mtd", cube, cube, "--pose-a", "1,2,3"]);
    assert!(
        !ok && err.contains("--pose-a") && err.contains("expected 6"),
        "{err}"
    );
    let (ok, _, err) = run(&["mtd", cube, cube, "--pose-b", "1,2,3,nan,0,0"]);
    assert!(!ok && err.contains("--pose-b"), "{err}");
}
