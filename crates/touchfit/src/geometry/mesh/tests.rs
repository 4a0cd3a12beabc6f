//! Tests of the mesh module.

use super::*;
use approx::assert_relative_eq;

fn cube_pts() -> Vec<Point3<f64>> {
    ConvexMesh::cuboid("c", &Vector3::repeat(0.5))
        .unwrap()
        .vertices()
        .to_vec()
}

#[test]
fn cube_hull_has_8_vertices_12_triangles_and_outward_planes() {
    let m = ConvexMesh::cuboid("cube", &Vector3::new(0.1, 0.2, 0.3)).unwrap();
    assert_eq!(m.vertices().len(), 8);
    assert_eq!(m.triangles().len(), 12);
    for (n, off) in m.planes() {
        // Each face plane of the box is at its half extent along an axis.
        let k = n.iamax();
        assert_relative_eq!(n[k].abs(), 1.0, epsilon = 1e-15);
        assert_relative_eq!(*off, [0.1, 0.2, 0.3][k], epsilon = 1e-15);
    }
    assert!(m.plane_distance(&Point3::origin()) < 0.0);
    assert_relative_eq!(
        m.plane_distance(&Point3::new(0.0, 0.0, 0.25)),
        -0.05,
        epsilon = 1e-15
    );
    assert_eq!(
        m.support_point(&Vector3::new(1.0, 1.0, 1.0)),
        Point3::new(0.1, 0.2, 0.3)
    );
}

#[test]
fn interior_points_are_dropped_from_a_point_set() {
    let mut p = cube_pts();
    p.push(Point3::new(0.1, 0.0, 0.2));
    p.push(Point3::new(0.5, 0.0, 0.1)); // on a face
    let m = ConvexMesh::from_points("p", &p).unwrap();
    assert_eq!(m.vertices().len(), 8);
}

#[test]
fn bad_point_sets_are_named_errors() {
    let e = ConvexMesh::from_points("tiny", &cube_pts()[..3]).unwrap_err();
    assert!(matches!(e, GeometryError::TooFewPoints { count: 3, .. }));
    assert!(e.to_string().contains("tiny"), "{e}");
    let mut p = cube_pts();
    p[5].y = f64::NAN;
    assert!(matches!(
        ConvexMesh::from_points("n", &p).unwrap_err(),
        GeometryError::NotFinite { index: 5, .. }
    ));
    let mut p = cube_pts();
    p.push(p[2]);
    assert!(matches!(
        ConvexMesh::from_points("d", &p).unwrap_err(),
        GeometryError::DuplicatePoints {
            first: 2,
            second: 8,
            ..
        }
    ));
    let flat: Vec<_> = (0..9)
        .map(|i| Point3::new((i % 3) as f64, (i / 3) as f64, 1.0))
        .collect();
    assert!(matches!(
        ConvexMesh::from_points("f", &flat).unwrap_err(),
        GeometryError::Degenerate {
            shape: "coplanar",
            ..
        }
    ));
    let line: Vec<_> = (0..5).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    assert!(matches!(
        ConvexMesh::from_points("l", &line).unwrap_err(),
        GeometryError::Degenerate {
            shape: "collinear",
            ..
        }
    ));
}

fn cube_faces() -> (Vec<Point3<f64>>, Vec<Vec<usize>>) {
    // Corner i has bits (x, y, z).
    let v: Vec<Point3<f64>> = (0..8)
        .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let f = vec![
        vec![0, 2, 3, 1],
        vec![4, 5, 7, 6],
        vec![0, 1, 5, 4],
        vec![2, 6, 7, 3],
        vec![0, 4, 6, 2],
        vec![1, 3, 7, 5],
    ];
    (v, f)
}

#[test]
fn polyhedron_convexity_checks() {
    let (v, f) = cube_faces();
    let m = ConvexMesh::from_polyhedron("cube.obj", &v, &f).unwrap();
    assert_eq!(m.vertices().len(), 8);
    // A dent: push the top face's corner 7 inwards.
    let mut dented = v.clone();
    dented[7] = Point3::new(0.9, 0.9, 0.9);
    let e = ConvexMesh::from_polyhedron("dent.obj", &dented, &f).unwrap_err();
    assert!(matches!(e, GeometryError::NotConvex { .. }), "{e}");
    assert!(e.to_string().contains("dent.obj"), "{e}");
    // A face whose plane cuts the solid (a vertex above a face of an otherwise convex
    // set): the hull of a cube plus an apex over the top face, with the cube's top
    // face still listed.
    let mut roof = v.clone();
    roof.push(Point3::new(0.5, 0.5, 1.5));
    let e = ConvexMesh::from_polyhedron("roof.obj", &roof, &f).unwrap_err();
    assert!(matches!(e, GeometryError::NotClosed { .. }), "{e}");
    // A closed surface with an inward dent: the top face replaced by four triangles
    // meeting at an apex below it. Every face is planar, but the triangles' planes
    // have the far top corners beyond them.
    let mut dent = v.clone();
    dent.push(Point3::new(0.5, 0.5, 0.7));
    let mut df = f.clone();
    df.remove(1);
    df.extend([vec![4, 5, 8], vec![5, 7, 8], vec![7, 6, 8], vec![6, 4, 8]]);
    let e = ConvexMesh::from_polyhedron("dent.obj", &dent, &df).unwrap_err();
    assert!(matches!(e, GeometryError::NotConvex { .. }), "{e}");
    // The same faces with the apex above: a closed convex mesh.
    dent[8] = Point3::new(0.5, 0.5, 1.3);
    assert_eq!(
        ConvexMesh::from_polyhedron("tent.obj", &dent, &df)
            .unwrap()
            .vertices()
            .len(),
        9
    );
    // A face missing: an open surface.
    let e = ConvexMesh::from_polyhedron("open.obj", &v, &f[1..]).unwrap_err();
    assert!(matches!(e, GeometryError::NotClosed { .. }), "{e}");
    // Index out of range and too-short face.
    let mut bad = f.clone();
    bad[0] = vec![0, 1, 99];
    assert!(matches!(
        ConvexMesh::from_polyhedron("b", &v, &bad).unwrap_err(),
        GeometryError::BadFace { face: 0, .. }
    ));
    bad[0] = vec![0, 1];
    assert!(ConvexMesh::from_polyhedron("b", &v, &bad).is_err());
    assert!(matches!(
        ConvexMesh::from_polyhedron("e", &v, &[]).unwrap_err(),
        GeometryError::Empty { .. }
    ));
}

#[test]
fn placed_mesh_planes_follow_the_pose() {
    let m = ConvexMesh::cuboid("c", &Vector3::new(0.1, 0.2, 0.3)).unwrap();
    let x = crate::math::pose_from_translation_axis_angle(
        &Vector3::new(1.0, -2.0, 0.5),
        &Vector3::new(0.3, 0.2, -0.7),
    );
    let w = m.placed(&x);
    let p_m = Point3::new(0.05, -0.1, 0.2);
    assert_relative_eq!(
        w.plane_distance(&(x * p_m)),
        m.plane_distance(&p_m),
        epsilon = 1e-14
    );
}
