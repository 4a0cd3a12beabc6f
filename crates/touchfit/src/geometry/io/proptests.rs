//! Property tests of the mesh readers: no panic on any input, valid meshes round-trip.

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
