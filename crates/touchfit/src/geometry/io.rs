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
        let mut parts = tok.split('/');
        let idx = parts.next().unwrap_or("");
        // Texture and normal indices are not used, but they must be indices (or empty, as
        // in `1//3`): `1/x` is a typo, not a face.
        if parts.any(|p| !p.is_empty() && p.parse::<i64>().is_err()) || tok.split('/').count() > 3 {
            return Err(perr(format!(
                "face index {tok:?} is not v, v/vt, v//vn or v/vt/vn"
            )));
        }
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
                // The stored normal is ignored, but it must be numbers: text there means the
                // file is not what it claims to be.
                if let Some(bad) = nums[1..].iter().find(|t| t.parse::<f64>().is_err()) {
                    return Err(perr(line, format!("facet normal: {bad:?} is not a number")));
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
mod tests;

/// Property tests of the readers (issue 18 item 6): no input makes them panic, and a valid
/// convex mesh survives a write and a read in every format.
#[cfg(test)]
mod proptests;
