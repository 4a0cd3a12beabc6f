//! The replay's shapes against independent truths (FK, the shapes' definitions) and its file
//! reader against hand-written files.

use super::files::RunFiles;
use super::shapes::{link_primitive, part_mesh, LinkPrimitive};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use touchfit::kinematics::fk_all;
use touchfit::math::{Joints, Pose, DOF};
use touchfit::model::ArmModel;
use touchfit_sim::{LinkShapes, PartShape};

/// Each link primitive, posed by FK of frame n, reaches from frame n-1's origin (FK of the
/// previous frame, the shoulder for link 1) to frame n's, over seeded configurations.
#[test]
fn link_primitives_span_the_fk_frames_they_join() {
    let wam = ArmModel::wam();
    let links = LinkShapes {
        radius: [0.05; DOF],
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    for _ in 0..200 {
        let q = Joints::from_fn(|i, _| rng.random_range(wam.joint_min[i]..wam.joint_max[i]));
        let frames = fk_all(&wam, &q);
        for i in 0..DOF {
            let prev = if i == 0 {
                Vector3::zeros()
            } else {
                frames[i - 1].translation.vector
            };
            let x = &frames[i];
            let (start, end) = match link_primitive(&wam, &links, i).unwrap() {
                LinkPrimitive::Capsule {
                    length, rotation, ..
                } => (Vector3::zeros(), rotation * Vector3::z() * length),
                LinkPrimitive::Cylinder {
                    length,
                    centre,
                    rotation,
                    ..
                } => {
                    let half = rotation * Vector3::z() * (length / 2.0);
                    (centre - half, centre + half)
                }
            };
            // From frame n's origin to frame n-1's.
            let (a, b) = (
                x.transform_point(&start.into()).coords,
                x.transform_point(&end.into()).coords,
            );
            let gap = (prev - x.translation.vector).norm();
            if gap < 1e-6 {
                assert!((a - b).norm() < 1e-9, "link {}: a ball", i + 1);
            } else {
                assert!((a - x.translation.vector).norm() < 1e-9, "link {}", i + 1);
                assert!((b - prev).norm() < 1e-9, "link {}: {b} vs {prev}", i + 1);
            }
        }
    }
    assert!(link_primitive(&wam, &LinkShapes::default(), 0).is_none());
}

#[test]
fn part_meshes_are_the_shapes() {
    let m = part_mesh(
        &PartShape::Cylinder {
            radius: 0.02,
            half_height: 0.05,
        },
        "peg",
    )
    .unwrap();
    assert_eq!(m.vertices.len(), 64);
    for v in &m.vertices {
        let r = (v[0] * v[0] + v[1] * v[1]).sqrt();
        assert!((r - 0.02).abs() < 1e-6 && (v[2].abs() - 0.05).abs() < 1e-6);
    }
    // A compound places each piece by its pose.
    let shape = PartShape::Compound {
        pieces: vec![
            (
                Pose::identity(),
                PartShape::Cuboid {
                    half_extents: [0.1, 0.2, 0.3],
                },
            ),
            (
                Pose::translation(1.0, 0.0, 0.0),
                PartShape::Ball { radius: 0.1 },
            ),
        ],
    };
    let m = part_mesh(&shape, "b").unwrap();
    let n_box = 8;
    for v in &m.vertices[..n_box] {
        assert!((v[0].abs() - 0.1).abs() < 1e-6 && (v[2].abs() - 0.3).abs() < 1e-6);
    }
    for v in &m.vertices[n_box..] {
        let p = Point3::new(f64::from(v[0]) - 1.0, f64::from(v[1]), f64::from(v[2]));
        assert!((p.coords.norm() - 0.1).abs() < 1e-6, "{p}");
    }
    for t in &m.triangles {
        assert!(t.iter().all(|&k| (k as usize) < m.vertices.len()));
    }
    assert!(m.triangles.len() > 12);
}

fn write(dir: &std::path::Path, log: &str, truth_rows: &str) {
    std::fs::create_dir_all(dir).unwrap();
    let id = "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]";
    let moved = "[1,0,0,0.5, 0,1,0,0, 0,0,1,0, 0,0,0,1]";
    std::fs::write(
        dir.join("report.json"),
        format!(
            r#"{{"task": "t", "x_wb_nominal": {id}, "x_wb_true": {moved}, "seed": 3,
                "estimates": [{{"step": "touch", "x_wb": {moved}, "contact_points_w": [[1,2,3]]}}]}}"#
        ),
    )
    .unwrap();
    let mut head = vec!["time".to_string(), "step".into()];
    head.extend((1..=7).map(|j| format!("q{j}")));
    head.extend((1..=7).map(|j| format!("tau{j}")));
    head.extend(["fx", "fy", "fz"].map(String::from));
    std::fs::write(dir.join("log.csv"), head.join(",") + "\n" + log).unwrap();
    std::fs::write(
        dir.join("truth.csv"),
        touchfit_lab::logs::TRUTH_HEADER.join(",") + "\n" + truth_rows,
    )
    .unwrap();
}

#[test]
fn run_files_read_back_and_bad_fields_are_named() {
    let dir = std::env::temp_dir().join(format!("touchfit-replay-files-{}", std::process::id()));
    let q = "0.1,0.2,0.3,0.4,0.5,0.6,0.7";
    let tau = "1,1,1,1,1,1,1";
    write(
        &dir,
        &format!("0.0020,touch,{q},{tau},,,\n0.0040,touch,{q},{tau},1.5,0,-2\n"),
        "0.0200,0,0,0,0,0,1,0,0,0,0,,,\n0.0400,0,0,0,0,0,1,3,0,0,0,0.1,0.2,0.3\n",
    );
    let f = RunFiles::read(&dir).unwrap();
    assert_eq!(f.task, "t");
    assert_eq!(f.x_wb_true.translation.vector, Vector3::new(0.5, 0.0, 0.0));
    assert_eq!(f.log.len(), 2);
    assert_eq!(f.log[0].force_w, None);
    assert_eq!(f.log[1].force_w, Some(Vector3::new(1.5, 0.0, -2.0)));
    assert!((f.log[1].q[6] - 0.7).abs() < 1e-15 && f.log[1].step == "touch");
    assert_eq!(f.truth[0].contact_b, None);
    assert_eq!(f.truth[1].contact_b, Some(Vector3::new(0.1, 0.2, 0.3)));
    assert_eq!(
        f.updates[0].contact_points_w,
        vec![Vector3::new(1.0, 2.0, 3.0)]
    );

    write(&dir, &format!("0.002,touch,{q},{tau},1,,\n"), "");
    let e = format!("{:#}", RunFiles::read(&dir).unwrap_err());
    assert!(
        e.contains("log.csv row 2") && e.contains("partly empty"),
        "{e}"
    );
    write(
        &dir,
        &format!("0.002,touch,0.1,x,0.3,0.4,0.5,0.6,0.7,{tau},,,\n"),
        "",
    );
    let e = format!("{:#}", RunFiles::read(&dir).unwrap_err());
    assert!(e.contains("log.csv row 2: field 4"), "{e}");
    // A good log again, so that the truth file's error is the one reported.
    write(&dir, &format!("0.002,touch,{q},{tau},,,\n"), "");
    std::fs::write(dir.join("truth.csv"), "time,oops\n").unwrap();
    let e = format!("{:#}", RunFiles::read(&dir).unwrap_err());
    assert!(e.contains("truth.csv") && e.contains("column 2"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
