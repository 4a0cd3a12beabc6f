//! Tests of the mesh readers and writers.

use super::*;
use nalgebra::Vector3;

const CUBE_OBJ: &str = "# unit cube\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\n\
    v 0 1 1\nv 1 1 1\nf 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2/1/1 4/1/1 8 6\n";

#[test]
fn obj_round_trip_and_quads() {
    let m = parse_obj("cube.obj", CUBE_OBJ).unwrap();
    assert_eq!(m.vertices().len(), 8);
    let again = parse_obj("again.obj", &mesh_to_obj(&m)).unwrap();
    let sorted = |m: &ConvexMesh| {
        let mut v: Vec<[f64; 3]> = m.vertices().iter().map(|p| [p.x, p.y, p.z]).collect();
        v.sort_by(|p, q| p.partial_cmp(q).unwrap());
        v
    };
    assert_eq!(sorted(&again), sorted(&m));
    // Negative (relative) indices.
    let rel =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf -4 -2 -3\nf -4 -3 -1\nf -4 -1 -2\nf -3 -2 -1\n";
    assert_eq!(parse_obj("tet.obj", rel).unwrap().vertices().len(), 4);
}

#[test]
fn stl_binary_and_ascii_round_trip() {
    let m = ConvexMesh::cuboid("box", &Vector3::new(0.5, 0.25, 0.125)).unwrap();
    let b = parse_stl("box.stl", &mesh_to_stl_binary(&m)).unwrap();
    let a = parse_stl("box.stl", mesh_to_stl_ascii(&m).as_bytes()).unwrap();
    // Binary-representable coordinates survive the f32 trip exactly.
    let mut vm: Vec<_> = m.vertices().iter().map(|p| [p.x, p.y, p.z]).collect();
    let mut vb: Vec<_> = b.vertices().iter().map(|p| [p.x, p.y, p.z]).collect();
    let mut va: Vec<_> = a.vertices().iter().map(|p| [p.x, p.y, p.z]).collect();
    for v in [&mut vm, &mut vb, &mut va] {
        v.sort_by(|p, q| p.partial_cmp(q).unwrap());
    }
    assert_eq!(vm, vb);
    assert_eq!(vm, va);
}

/// Seeded fuzz: random OBJ-like and STL-like inputs never panic.
#[test]
fn random_garbage_never_panics() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(404);
    let tokens = [
        "v",
        "f",
        "vn",
        "0",
        "1",
        "-1",
        "0.5",
        "1e308",
        "nan",
        "inf",
        "2/3/4",
        "-9",
        "#",
        "facet",
        "vertex",
        "endfacet",
        "solid",
        "\n",
        "x",
        "99999999999999999999",
    ];
    for _ in 0..2000 {
        let mut text = String::new();
        for _ in 0..rng.random_range(0..60) {
            let t = tokens[rng.random_range(0..tokens.len())];
            text += if t == "\\n" { "\n" } else { t };
            text.push(if rng.random_bool(0.2) { '\n' } else { ' ' });
        }
        let _ = parse_obj("fuzz.obj", &text);
        let _ = parse_stl("fuzz.stl", text.as_bytes());
        let n = rng.random_range(0..300);
        let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        let _ = parse_stl("fuzz.stl", &bytes);
    }
    // A binary STL whose triangles are all degenerate or NaN.
    let mut b = vec![0u8; 84];
    b[80] = 2;
    b.extend(std::iter::repeat_n(0xffu8, 100));
    assert!(parse_stl("nan.stl", &b).is_err());
}

#[test]
fn malformed_files_are_named_errors() {
    let e = parse_obj("x.obj", "").unwrap_err();
    assert!(matches!(e, GeometryError::Empty { .. }) && e.to_string().contains("x.obj"));
    let e = parse_obj("x.obj", "v 0 0 zz\n").unwrap_err();
    assert!(matches!(e, GeometryError::Parse { line: 1, .. }), "{e}");
    let e = parse_obj("x.obj", "v 0 0 0\nf 1 2 3\n").unwrap_err();
    assert!(matches!(e, GeometryError::Parse { line: 2, .. }), "{e}");
    let e = parse_obj("x.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n").unwrap_err();
    assert!(
        matches!(e, GeometryError::NoFaces { vertices: 4, .. }),
        "{e}"
    );
    let nan = CUBE_OBJ.replace("v 1 1 1", "v 1 nan 1");
    let e = parse_obj("nan.obj", &nan).unwrap_err();
    assert!(
        matches!(e, GeometryError::NotFinite { index: 7, .. }),
        "{e}"
    );
    let dup = CUBE_OBJ.replace("v 1 1 1", "v 1 1 0");
    assert!(matches!(
        parse_obj("dup.obj", &dup).unwrap_err(),
        GeometryError::DuplicatePoints { .. }
    ));
    assert!(matches!(
        parse_stl("e.stl", b"").unwrap_err(),
        GeometryError::Empty { .. }
    ));
    assert!(parse_stl("short.stl", &[0u8; 50]).is_err());
    let mut truncated = vec![0u8; 84];
    truncated[80] = 5;
    assert!(matches!(
        parse_stl("t.stl", &truncated).unwrap_err(),
        GeometryError::Parse { .. }
    ));
    let e = parse_stl(
        "a.stl",
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n",
    )
    .unwrap_err();
    assert!(matches!(e, GeometryError::Parse { line: 2, .. }), "{e}");
    let e = read_mesh("/dev/zero.stl").unwrap_err();
    assert!(matches!(e, GeometryError::Io { .. }), "{e}");
}

fn octahedron() -> ConvexMesh {
    let p: Vec<Point3<f64>> = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ]
    .iter()
    .map(|c| Point3::from(*c))
    .collect();
    ConvexMesh::from_points("oct", &p).unwrap()
}

/// Issue 18: a binary STL whose header count disagrees with its length, an ASCII STL
/// cut short, an OBJ with a face missing: each is an error, not a smaller mesh.
#[test]
fn counts_truncation_and_holes_are_errors() {
    let m = octahedron();
    let mut b = mesh_to_stl_binary(&m);
    assert_eq!(parse_stl("ok.stl", &b).unwrap().vertices().len(), 6);
    b[80] = 2; // header says 2, the file holds 8
    let e = parse_stl("count.stl", &b).unwrap_err().to_string();
    assert!(
        e.contains("announces 2 triangles") && e.contains("8 whole"),
        "{e}"
    );
    let ascii = mesh_to_stl_ascii(&m);
    let no_end = ascii.rfind("endsolid").unwrap();
    let mid_number = ascii.rfind("vertex").unwrap() + 12;
    for cut in [no_end, mid_number, ascii.len() / 2, ascii.len() / 3 + 7] {
        let e = parse_stl("cut.stl", &ascii.as_bytes()[..cut]).unwrap_err();
        assert!(
            matches!(e, GeometryError::Parse { .. }),
            "cut at {cut}: {e}"
        );
    }
    let obj = mesh_to_obj(&m);
    // The case: one vertex and the faces around it removed (an open surface
    // whose hull would close the hole with other faces).
    let uses_1 = |l: &str| l.starts_with("f ") && l.split_whitespace().any(|t| t == "1");
    let open: String = obj
        .lines()
        .filter(|l| !uses_1(l))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = parse_obj("open.obj", &open).unwrap_err();
    assert!(matches!(e, GeometryError::NotClosed { .. }), "{e}");
    let dropped_face: String = {
        let mut lines: Vec<&str> = obj.lines().collect();
        let last_f = lines.iter().rposition(|l| l.starts_with("f ")).unwrap();
        lines.remove(last_f);
        lines.iter().map(|l| format!("{l}\n")).collect()
    };
    let e = parse_obj("hole.obj", &dropped_face).unwrap_err();
    assert!(matches!(e, GeometryError::NotClosed { .. }), "{e}");
    let e = read_mesh("/nonexistent/dir/m.obj").unwrap_err();
    assert!(matches!(e, GeometryError::Io { .. }), "{e}");
}
