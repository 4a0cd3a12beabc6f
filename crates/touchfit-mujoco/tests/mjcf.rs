//! The MJCF generation against independent truths, without the engine: the bodies' frames and
//! joint axes reproduce the DH forward kinematics, the combined link-7 inertia is the parallel
//! axis sum, every geom is named once, a cylinder's prism keeps to the cylinder, and bad
//! shapes are refused by name.

use nalgebra::{Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use touchfit::kinematics::fk_all;
use touchfit::math::{Joints, Pose, DOF};
use touchfit_mujoco::mjcf::{
    body_of_link, link_inertial, prism, scene_mjcf, GeomOwner, CYLINDER_SIDES,
};
use touchfit_mujoco::MujocoError;
use touchfit_sim::{ArmBody, FixedPart, HeldPart, Obstacle, PartShape, Scene};

/// A seeded stream of joint vectors (SplitMix64) within +-2 rad.
fn configurations(n: usize) -> Vec<Joints> {
    let mut s: u64 = 0x5eed;
    let mut next = || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| Joints::from_fn(|_, _| 4.0 * next() - 2.0))
        .collect()
}

/// The vertex numbers of the mesh asset `name` in `xml`.
fn mesh_vertices(xml: &str, name: &str) -> Vec<f64> {
    let v = xml
        .split(&format!("<mesh name=\"{name}\" vertex=\""))
        .nth(1)
        .unwrap_or_else(|| panic!("no mesh {name}"));
    v.split('"')
        .next()
        .unwrap()
        .split(' ')
        .map(|t| t.parse().unwrap())
        .collect()
}

/// A hinge's motion: a rotation by `q` about `axis` through `anchor`.
fn hinge(axis: &Vector3<f64>, anchor: &Vector3<f64>, q: f64) -> Pose {
    let r = UnitQuaternion::from_axis_angle(&Unit::new_normalize(*axis), q);
    Translation3::from(*anchor) * r * Translation3::from(-anchor)
}

#[test]
fn bodies_and_hinges_reproduce_the_dh_chain() {
    let mut scene = Scene::wam_free(Joints::zeros());
    // A theta offset, as a realistic plant's physical arm has, must be honoured too.
    scene.arm.dh[3].theta_offset = 0.01;
    for q in configurations(200) {
        let want = fk_all(&scene.arm, &q);
        let mut x = Pose::identity();
        for i in 0..DOF {
            let (body, axis, anchor) = body_of_link(&scene, i);
            x = x * body * hinge(&axis, &anchor, q[i]);
            let d = (x.translation.vector - want[i].translation.vector).norm();
            let a = x.rotation.angle_to(&want[i].rotation);
            assert!(
                d < 1e-12 && a < 1e-12,
                "link {}: {d} m, {a} rad at {q:?}",
                i + 1
            );
        }
    }
}

#[test]
fn link_seven_carries_the_held_mass_by_the_parallel_axis_theorem() {
    let mut scene = Scene::wam_free(Joints::zeros());
    let x_ea = Pose::from_parts(
        Translation3::new(0.01, -0.02, 0.12),
        UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
    );
    scene.held = Some(HeldPart {
        name: "peg".into(),
        shape: PartShape::Cylinder {
            radius: 0.02,
            half_height: 0.05,
        },
        x_ea,
        mass: 0.7,
    });
    let l = scene.arm.links[DOF - 1];
    let (m, c, inertia) = link_inertial(&scene, DOF - 1);
    assert!((m - (l.mass + 0.7)).abs() < 1e-15);
    // First moment about the link origin.
    let moment = l.com * l.mass + x_ea.translation.vector * 0.7;
    assert!((c * m - moment).norm() < 1e-15);
    // Inertia about the link origin, summed from the two bodies' own terms.
    let about_origin = |i: Matrix3<f64>, mass: f64, at: Vector3<f64>| {
        i + (Matrix3::identity() * at.norm_squared() - at * at.transpose()) * mass
    };
    let want = about_origin(l.inertia, l.mass, l.com)
        + about_origin(Matrix3::zeros(), 0.7, x_ea.translation.vector);
    let got = about_origin(inertia, m, c);
    assert!((got - want).norm() < 1e-14, "{got} vs {want}");
    // Other links are the model's.
    assert_eq!(link_inertial(&scene, 2).0, scene.arm.links[2].mass);
}

fn block(x_wb: Pose) -> FixedPart {
    let h = [0.05, 0.04, 0.03];
    let mut points = Vec::new();
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                points.push([sx * h[0], sy * h[1], sz * h[2]]);
            }
        }
    }
    FixedPart {
        name: "block".into(),
        shape: PartShape::Compound {
            pieces: vec![
                (
                    Pose::identity(),
                    PartShape::ConvexHull {
                        points: points.clone(),
                    },
                ),
                (
                    Pose::translation(0.0, 0.0, 0.06),
                    PartShape::ConvexHull { points },
                ),
            ],
        },
        x_wb,
    }
}

#[test]
fn a_cylinder_is_a_prism_within_a_hundredth_of_a_millimetre_of_it() {
    // The cradle task's cylinder.
    let (r, h) = (0.041275, 0.15);
    let pts = prism(r, h);
    let n = CYLINDER_SIDES;
    assert_eq!(pts.len(), 2 * n);
    // Analytic: the vertices at r_v = 2 r / (1 + cos(pi / n)), the flats' middles at
    // r_v cos(pi / n); both r (1 - cos) / (1 + cos) from the cylinder, on either side.
    let dev = r * (1.0 - (std::f64::consts::PI / n as f64).cos())
        / (1.0 + (std::f64::consts::PI / n as f64).cos());
    assert!(dev < 1.2e-5, "{dev}");
    for (k, p) in pts.iter().enumerate() {
        let q = pts[if k % n == n - 1 { k + 1 - n } else { k + 1 }];
        let rho = p.coords.xy().norm();
        let mid = ((p.coords + q.coords) / 2.0).xy().norm();
        assert!((rho - (r + dev)).abs() < 1e-15, "vertex {k} at {rho}");
        assert!((mid - (r - dev)).abs() < 1e-15, "flat {k} at {mid}");
        assert_eq!(p.z, if k < n { -h } else { h });
        assert_eq!(q.z, p.z);
    }
    // A held cylinder is written as that prism, on link 7 at x_ea.
    let mut scene = Scene::wam_free(Joints::zeros());
    let x_ea = Pose::translation(0.0, 0.0, 0.2);
    scene.held = Some(HeldPart {
        name: "cylinder".into(),
        shape: PartShape::Cylinder {
            radius: r,
            half_height: h,
        },
        x_ea,
        mass: 0.4,
    });
    let m = scene_mjcf(&scene).unwrap();
    let nums = mesh_vertices(&m.xml, "held");
    assert_eq!(nums.len(), 6 * n);
    for (p, want) in nums.chunks(3).zip(&pts) {
        assert!((Point3::new(p[0], p[1], p[2]) - x_ea * want).norm() < 1e-15);
    }
    assert!(
        m.xml
            .contains(r#"<geom name="held" type="mesh" mesh="held""#),
        "{}",
        m.xml
    );
}

#[test]
fn every_geom_is_named_once_with_its_owner_and_meshes_are_in_the_world() {
    let mut scene = Scene::wam_free(Joints::zeros());
    let x_wb = Pose::from_parts(
        Translation3::new(0.5, 0.1, -0.3),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4),
    );
    scene.parts.push(block(x_wb));
    let m = scene_mjcf(&scene).unwrap();
    let names: Vec<&str> = m.geoms.iter().map(|(n, _)| n.as_str()).collect();
    let mut unique = names.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), names.len());
    // Links 3..7 have colliders, then B's two pieces and the table.
    assert_eq!(
        names,
        ["link3", "link4", "link5", "link6", "link7", "part0_0", "part0_1", "table"]
    );
    assert_eq!(m.geoms[0].1, GeomOwner::Arm(ArmBody::Link(3)));
    assert_eq!(m.geoms[6].1, GeomOwner::Obstacle(Obstacle::Part(0)));
    for n in &names {
        assert_eq!(
            m.xml.matches(&format!("<geom name=\"{n}\"")).count(),
            1,
            "{n}"
        );
    }
    // The second piece's vertices are written in the world: its top corner is there.
    let corner = x_wb * Point3::new(0.05, 0.04, 0.09);
    let nums = mesh_vertices(&m.xml, "part0_1");
    let found = nums
        .chunks(3)
        .any(|p| (Point3::new(p[0], p[1], p[2]) - corner).norm() < 1e-15);
    assert!(found, "corner {corner} not among {nums:?}");
    assert!((m.period - 0.002).abs() < 1e-15);
}

#[test]
fn bad_shapes_and_settings_are_refused_by_name() {
    let mut scene = Scene::wam_free(Joints::zeros());
    scene.parts.push(FixedPart {
        name: "flat".into(),
        shape: PartShape::ConvexHull {
            points: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        },
        x_wb: Pose::identity(),
    });
    let e = scene_mjcf(&scene).unwrap_err();
    assert!(
        matches!(&e, MujocoError::BadShape { part, .. } if part == "part0"),
        "{e}"
    );
    let mut scene = Scene::wam_free(Joints::zeros());
    scene.held = Some(HeldPart {
        name: "peg".into(),
        shape: PartShape::Ball { radius: -1.0 },
        x_ea: Pose::identity(),
        mass: 0.0,
    });
    assert!(scene_mjcf(&scene).unwrap_err().to_string().contains("held"));
    let mut scene = Scene::wam_free(Joints::zeros());
    scene.q0[4] = f64::NAN;
    assert!(scene_mjcf(&scene)
        .unwrap_err()
        .to_string()
        .contains("q0[4]"));
    let mut scene = Scene::wam_free(Joints::zeros());
    scene.friction = -0.1;
    assert!(scene_mjcf(&scene)
        .unwrap_err()
        .to_string()
        .contains("friction"));
}
