//! Reading and writing convex meshes as Wavefront OBJ and STL (ASCII and binary).
//!
//! Only geometry is read: OBJ `v` and `f` records (texture and normal indices after `/`
//! are ignored, negative indices count from the end as the format says), STL facets (the
//! stored normals are ignored; the vertices, repeated per facet in STL, are welded when
//! bit-identical). The result is validated by [`ConvexMesh::from_polyhedron`].

use super::error::GeometryError;
use super::mesh::ConvexMesh;
use crate::model::read_regular_file;
use nalgebra::Point3;
use std::collections::HashMap;
use std::path::Path;

/// Largest mesh file [`read_mesh`] reads (bytes): 256 MiB, some 5 million vertices of OBJ
/// text, far more than a contact model needs.
pub const MAX_MESH_FILE_BYTES: u64 = 256 << 20;

/// Reads a convex mesh from an `.obj` or `.stl` file (by extension, case-insensitive);
/// the mesh is named after the file. Only regular files up to [`MAX_MESH_FILE_BYTES`].
pub fn read_mesh(path: impl AsRef<Path>) -> Result<ConvexMesh, GeometryError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("obj" | "stl")) {
        return Err(GeometryError::UnknownFormat { mesh: name });
    }
    let bytes = read_regular_file(path, MAX_MESH_FILE_BYTES).map_err(|e| GeometryError::Io {
        mesh: name.clone(),
        message: e.to_string(),
    })?;
    match ext.as_deref() {
        Some("obj") => {
            let text = std::str::from_utf8(&bytes).map_err(|e| GeometryError::Parse {
                mesh: name.clone(),
                line: 1 + bytes[..e.valid_up_to()]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count(),
                message: "not UTF-8 text (an OBJ file is text)".into(),
            })?;
            parse_obj(&name, text)
        }
        _ => parse_stl(&name, &bytes),
    }
}

/// Parses OBJ text into a convex mesh named `name`.
pub fn parse_obj(name: &str, text: &str) -> Result<ConvexMesh, GeometryError> {
    let perr = |line: usize, message: String| GeometryError::Parse {
        mesh: name.to_string(),
        line,
        message,
    };
    let mut vertices: Vec<Point3<f64>> = Vec::new();
    let mut faces: Vec<Vec<usize>> = Vec::new();
    for (ln, raw) in text.lines().enumerate() {
        let line = ln + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut it = content.split_whitespace();
        match it.next() {
            Some("v") => vertices.push(obj_vertex(it.collect(), |m| perr(line, m))?),
            Some("f") => faces.push(obj_face(it, vertices.len(), |m| perr(line, m))?),
            _ => {}
        }
    }
    if vertices.is_empty() {
        return Err(GeometryError::Empty {
            mesh: name.to_string(),
            missing: "vertices",
        });
    }
    if faces.is_empty() {
        return Err(GeometryError::NoFaces {
            mesh: name.to_string(),
            vertices: vertices.len(),
        });
    }
    ConvexMesh::from_polyhedron(name, &vertices, &faces)
}

/// The numbers of one OBJ `v` line: x y z and an optional homogeneous weight w.
fn obj_vertex(
    nums: Vec<&str>,
    perr: impl Fn(String) -> GeometryError,
) -> Result<Point3<f64>, GeometryError> {
    if nums.len() < 3 || nums.len() > 4 {
        return Err(perr(format!(
            "a vertex needs 3 coordinates, found {}",
            nums.len()
        )));
    }
    let mut c = [0.0; 3];
    for k in 0..3 {
        c[k] = nums[k]
            .parse::<f64>()
            .map_err(|_| perr(format!("vertex coordinate {:?} is not a number", nums[k])))?;
    }
    // NaN/infinite coordinates are reported by the mesh check with the vertex
    // index; a homogeneous w other than 1 would scale the point.
    if let Some(w) = nums.get(3) {
        let w: f64 = w
            .parse()
            .map_err(|_| perr(format!("vertex weight {w:?} is not a number")))?;
        if w != 1.0 {
            if w == 0.0 || !w.is_finite() {
                return Err(perr(format!("vertex weight {w} is not usable")));
            }
            c = [c[0] / w, c[1] / w, c[2] / w];
        }
    }
    Ok(Point3::new(c[0], c[1], c[2]))
}

/// The corners of one OBJ `f` line (`i`, `i/t`, `i/t/n`; negative indices count back from
/// the `n_vertices` read so far), as 0-based vertex indices.
fn obj_face<'a>(
    tokens: impl Iterator<Item = &'a str>,
    n_vertices: usize,
    perr: impl Fn(String) -> GeometryError,
) -> Result<Vec<usize>, GeometryError> {
    let mut f = Vec::new();
    for tok in tokens {
        let idx = tok.split('/').next().unwrap_or("");
        let i: i64 = idx
            .parse()
            .map_err(|_| perr(format!("face index {tok:?} is not an integer")))?;
        let n = n_vertices as i64;
        let resolved = if i > 0 {
            i - 1
        } else if i < 0 {
            n + i
        } else {
            -1
        };
        if resolved < 0 || resolved >= n {
            return Err(perr(format!(
                "face index {i} refers to no vertex (there are {n} so far)"
            )));
        }
        f.push(resolved as usize);
    }
    if f.len() < 3 {
        return Err(perr(format!("a face needs 3 corners, found {}", f.len())));
    }
    Ok(f)
}

/// Parses STL into a convex mesh named `name`: binary when the triangle count in the
/// header matches the length exactly (84 + 50 n bytes), ASCII when the data starts with
/// `solid` and is text (binary STL headers may start with `solid` too, but their count
/// field holds NUL bytes). A binary file longer or shorter than its count says is an error:
/// reading only the announced triangles would drop the rest silently.
pub fn parse_stl(name: &str, bytes: &[u8]) -> Result<ConvexMesh, GeometryError> {
    let is_binary_len = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        bytes.len() as u64 == 84 + 50 * n
    };
    let looks_ascii = bytes.trim_ascii_start().starts_with(b"solid") && !bytes.contains(&0);
    let tris = if looks_ascii && !is_binary_len {
        let text = std::str::from_utf8(bytes).map_err(|e| GeometryError::Parse {
            mesh: name.to_string(),
            line: 1 + bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count(),
            message: "ASCII STL that is not UTF-8 text".into(),
        })?;
        stl_ascii(name, text)?
    } else {
        stl_binary(name, bytes)?
    };
    if tris.is_empty() {
        return Err(GeometryError::Empty {
            mesh: name.to_string(),
            missing: "faces",
        });
    }
    // Weld bit-identical corners (STL repeats every vertex in each facet).
    let mut index: HashMap<[u64; 3], usize> = HashMap::new();
    let mut vertices = Vec::new();
    let mut faces = Vec::with_capacity(tris.len());
    for t in &tris {
        let mut f = Vec::with_capacity(3);
        for p in t {
            let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            let i = *index.entry(key).or_insert_with(|| {
                vertices.push(*p);
                vertices.len() - 1
            });
            f.push(i);
        }
        faces.push(f);
    }
    ConvexMesh::from_polyhedron(name, &vertices, &faces)
}

fn stl_binary(name: &str, bytes: &[u8]) -> Result<Vec<[Point3<f64>; 3]>, GeometryError> {
    let perr = |message: String| GeometryError::Parse {
        mesh: name.to_string(),
        line: 0,
        message,
    };
    if bytes.is_empty() {
        return Err(GeometryError::Empty {
            mesh: name.to_string(),
            missing: "vertices",
        });
    }
    if bytes.len() < 84 {
        return Err(perr(format!(
            "binary STL shorter than its 84-byte header ({} bytes)",
            bytes.len()
        )));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    let expected = 84 + 50 * n;
    if bytes.len() as u64 != expected {
        let held = (bytes.len() - 84) / 50;
        let rest = (bytes.len() - 84) % 50;
        return Err(perr(format!(
            "binary STL header announces {n} triangles ({expected} bytes) but the file has {} \
             bytes ({held} whole triangles{})",
            bytes.len(),
            if rest > 0 {
                format!(" and {rest} bytes more")
            } else {
                String::new()
            }
        )));
    }
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    Ok((0..n as usize)
        .map(|t| {
            let base = 84 + 50 * t + 12; // skip the stored normal
            let p = |k: usize| {
                let o = base + 12 * k;
                Point3::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64)
            };
            [p(0), p(1), p(2)]
        })
        .collect())
}

/// Where an ASCII STL reader is in the grammar
/// `solid [name] { facet normal x y z / outer loop / vertex x y z (x3) / endloop / endfacet }
/// endsolid [name]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StlState {
    /// Before `solid`, or after `endsolid` (another solid may follow).
    Outside,
    /// Inside a solid, between facets.
    Solid,
    /// After `facet normal`, expecting `outer loop`.
    Facet,
    /// Inside `outer loop`, reading vertices.
    Loop,
    /// After `endloop`, expecting `endfacet`.
    EndLoop,
}

fn stl_ascii(name: &str, text: &str) -> Result<Vec<[Point3<f64>; 3]>, GeometryError> {
    let perr = |line: usize, message: String| GeometryError::Parse {
        mesh: name.to_string(),
        line,
        message,
    };
    let mut tris = Vec::new();
    let mut current: Vec<Point3<f64>> = Vec::new();
    let mut state = StlState::Outside;
    let mut facet_line = 0usize;
    let mut last_line = 0usize;
    for (ln, raw) in text.lines().enumerate() {
        let line = ln + 1;
        let mut it = raw.split_whitespace();
        let Some(word) = it.next() else {
            continue;
        };
        last_line = line;
        let unexpected = |what: &str| {
            perr(
                line,
                format!("unexpected `{word}` {what} (state: {state:?})"),
            )
        };
        state = match (state, word) {
            (StlState::Outside, "solid") => StlState::Solid,
            (StlState::Solid, "endsolid") => StlState::Outside,
            (StlState::Solid, "facet") => {
                let nums: Vec<&str> = it.collect();
                if nums.first() != Some(&"normal") || nums.len() != 4 {
                    return Err(perr(line, "expected `facet normal nx ny nz`".into()));
                }
                current.clear();
                facet_line = line;
                StlState::Facet
            }
            (StlState::Facet, "outer") => {
                if it.next() != Some("loop") {
                    return Err(perr(line, "expected `outer loop`".into()));
                }
                StlState::Loop
            }
            (StlState::Loop, "vertex") => {
                let nums: Vec<&str> = it.collect();
                if nums.len() != 3 {
                    return Err(perr(
                        line,
                        format!("a vertex needs 3 coordinates, found {}", nums.len()),
                    ));
                }
                let mut c = [0.0; 3];
                for k in 0..3 {
                    c[k] = nums[k].parse::<f64>().map_err(|_| {
                        perr(
                            line,
                            format!("vertex coordinate {:?} is not a number", nums[k]),
                        )
                    })?;
                }
                if current.len() == 3 {
                    return Err(perr(line, "a facet has more than 3 vertices".into()));
                }
                current.push(Point3::new(c[0], c[1], c[2]));
                StlState::Loop
            }
            (StlState::Loop, "endloop") => StlState::EndLoop,
            (StlState::EndLoop, "endfacet") => {
                if current.len() != 3 {
                    return Err(perr(
                        facet_line,
                        format!("a facet needs 3 vertices, found {}", current.len()),
                    ));
                }
                tris.push([current[0], current[1], current[2]]);
                current.clear();
                StlState::Solid
            }
            (StlState::Outside, _) => return Err(unexpected("outside a solid")),
            _ => return Err(unexpected("here")),
        };
    }
    if state != StlState::Outside {
        return Err(perr(
            last_line,
            format!(
                "the file ends inside a {} (truncated? an ASCII STL ends with `endsolid`)",
                if state == StlState::Solid {
                    "solid"
                } else {
                    "facet"
                }
            ),
        ));
    }
    Ok(tris)
}

/// The mesh as OBJ text (vertices and outward triangles).
#[must_use]
pub fn mesh_to_obj(mesh: &ConvexMesh) -> String {
    let mut s = format!("# {}\n", mesh.name());
    for v in mesh.vertices() {
        s += &format!("v {:?} {:?} {:?}\n", v.x, v.y, v.z);
    }
    for t in mesh.triangles() {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// The mesh as binary STL bytes (single precision, as the format stores).
#[must_use]
pub fn mesh_to_stl_binary(mesh: &ConvexMesh) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(mesh.triangles().len() as u32).to_le_bytes());
    for (t, (n, _)) in mesh.triangles().iter().zip(mesh.planes()) {
        for c in [n.x, n.y, n.z] {
            out.extend_from_slice(&(c as f32).to_le_bytes());
        }
        for &i in t {
            let v = mesh.vertices()[i];
            for c in [v.x, v.y, v.z] {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// The mesh as ASCII STL text.
#[must_use]
pub fn mesh_to_stl_ascii(mesh: &ConvexMesh) -> String {
    let mut s = String::from("solid touchfit\n");
    for (t, (n, _)) in mesh.triangles().iter().zip(mesh.planes()) {
        s += &format!(
            "  facet normal {:e} {:e} {:e}\n    outer loop\n",
            n.x, n.y, n.z
        );
        for &i in t {
            let v = mesh.vertices()[i];
            s += &format!("      vertex {:?} {:?} {:?}\n", v.x, v.y, v.z);
        }
        s += "    endloop\n  endfacet\n";
    }
    s += "endsolid touchfit\n";
    s
}

#[cfg(test)]
mod tests {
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
        let e = parse_stl("a.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\n")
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
}

/// Property tests of the readers (issue 18 item 6): no input makes them panic, and a valid
/// convex mesh survives a write and a read in every format.
#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    /// Token soup in the shape of OBJ and ASCII STL lines.
    fn obj_like() -> impl Strategy<Value = String> {
        let token = prop_oneof![
            Just("v".to_string()),
            Just("f".to_string()),
            Just("solid".to_string()),
            Just("facet normal 0 0 1".to_string()),
            Just("outer loop".to_string()),
            Just("vertex".to_string()),
            Just("endloop".to_string()),
            Just("endfacet".to_string()),
            Just("endsolid".to_string()),
            Just("\n".to_string()),
            (-3i64..9).prop_map(|i| i.to_string()),
            (-1e3..1e3f64).prop_map(|x| format!("{x}")),
            Just("1e308".to_string()),
            Just("nan".to_string()),
            Just("-0".to_string()),
            Just("2/1/1".to_string()),
            "[ -~]{0,6}",
        ];
        proptest::collection::vec(token, 0..80).prop_map(|t| t.join(" "))
    }

    /// Random points in a box: their hull is a valid convex mesh (or the set is rejected).
    fn cloud() -> impl Strategy<Value = Vec<Point3<f64>>> {
        proptest::collection::vec((-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), 4..40).prop_map(|v| {
            v.into_iter()
                .map(|(x, y, z)| Point3::new(x, y, z))
                .collect()
        })
    }

    fn sorted(m: &ConvexMesh) -> Vec<[f64; 3]> {
        let mut v: Vec<[f64; 3]> = m.vertices().iter().map(|p| [p.x, p.y, p.z]).collect();
        v.sort_by(|p, q| p.partial_cmp(q).unwrap());
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 300,
            rng_seed: proptest::test_runner::RngSeed::Fixed(18),
            ..ProptestConfig::default()
        })]

        #[test]
        fn obj_and_stl_text_never_panic(text in obj_like()) {
            let _ = parse_obj("p.obj", &text);
            let _ = parse_stl("p.stl", text.as_bytes());
        }

        #[test]
        fn stl_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = parse_stl("p.stl", &bytes);
        }

        /// A valid binary STL with a few bytes changed: read or rejected, never a panic.
        #[test]
        fn mutated_binary_stl_never_panics(
            pts in cloud(),
            edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6),
        ) {
            if let Ok(m) = ConvexMesh::from_points("c", &pts) {
                let mut b = mesh_to_stl_binary(&m);
                for (at, byte) in edits {
                    let k = at % b.len();
                    b[k] = byte;
                }
                let _ = parse_stl("m.stl", &b);
            }
        }

        /// A convex hull written as OBJ, binary STL and ASCII STL reads back as the same
        /// vertex set (exactly for OBJ and ASCII, which print every digit; to f32 for
        /// binary STL).
        #[test]
        fn valid_meshes_round_trip(pts in cloud()) {
            let Ok(m) = ConvexMesh::from_points("c", &pts) else {
                return Ok(());
            };
            let obj = parse_obj("c.obj", &mesh_to_obj(&m));
            prop_assert!(obj.is_ok(), "{:?}", obj.err());
            prop_assert_eq!(sorted(&obj.unwrap()), sorted(&m));
            let ascii = parse_stl("c.stl", mesh_to_stl_ascii(&m).as_bytes());
            prop_assert!(ascii.is_ok(), "{:?}", ascii.err());
            prop_assert_eq!(sorted(&ascii.unwrap()), sorted(&m));
            // Rounding to f32 can merge or dent nearly coplanar points: then the reader
            // must say so rather than return a different mesh.
            match parse_stl("c.stl", &mesh_to_stl_binary(&m)) {
                Ok(b) => {
                    prop_assert_eq!(b.vertices().len(), m.vertices().len());
                    for (p, q) in sorted(&b).iter().zip(sorted(&m)) {
                        for k in 0..3 {
                            prop_assert!((p[k] - q[k]).abs() <= 1e-6 * q[k].abs().max(1.0));
                        }
                    }
                }
                Err(e) => prop_assert!(
                    matches!(
                        e,
                        GeometryError::NotConvex { .. }
                            | GeometryError::DuplicatePoints { .. }
                            | GeometryError::BadFace { .. }
                    ),
                    "{e}"
                ),
            }
        }
    }
}
