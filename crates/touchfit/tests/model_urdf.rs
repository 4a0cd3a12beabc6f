//! URDF in and out: the exported WAM read back gives the same kinematics and gravity
//! torques; a URDF written by hand reads to the kinematics and gravity computed here from
//! the URDF directly, by a route that shares no code with the reader.

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use touchfit::dynamics::{gravity_torques, ArmDynamics, STANDARD_GRAVITY};
use touchfit::kinematics::{fk, link_frames, WamIk};
use touchfit::math::{Joints, DOF};
use touchfit::model::{ArmModel, UrdfExportOptions};

/// The simulator's default link radii (touchfit-sim `LinkShapes::default()`); the
/// library does not depend on the simulator, so the figures are repeated for this test.
const SIM_RADII: [f64; DOF] = [0.0, 0.0, 0.05, 0.05, 0.045, 0.04, 0.045];

fn opts() -> UrdfExportOptions {
    UrdfExportOptions {
        link_radii: SIM_RADII,
        velocity_limits: None,
    }
}

fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
    Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..=m.joint_max[i]))
}

#[test]
fn exported_wam_reads_back_to_the_same_fk_and_gravity() {
    let wam = ArmModel::wam();
    let text = wam.to_urdf(&opts());
    let back = ArmModel::from_urdf_str(&text, "wam.urdf").unwrap();
    assert_eq!(back.joint_min, wam.joint_min);
    assert_eq!(back.joint_max, wam.joint_max);
    assert_eq!(back.joint_damping, wam.joint_damping);
    assert_eq!(
        back.control.torque_limits_libbarrett,
        wam.control.torque_limits_libbarrett
    );
    // The analytic IK accepts the WAM read back: its exact zeros and twists survive.
    WamIk::new(&back).unwrap();
    let (d0, d1) = (ArmDynamics::new(&wam), ArmDynamics::new(&back));
    let mut rng = ChaCha8Rng::seed_from_u64(1501);
    let (mut fk_max, mut g_max) = (0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = random_q(&wam, &mut rng);
        let (a, b) = (link_frames(&wam, &q), link_frames(&back, &q));
        for i in 0..DOF {
            fk_max = fk_max
                .max((a[i].p - b[i].p).abs().max())
                .max((a[i].r - b[i].r).abs().max());
        }
        g_max = g_max.max(
            (gravity_torques(&d0, &q) - gravity_torques(&d1, &q))
                .abs()
                .max(),
        );
    }
    println!("round trip over 1000 configurations: FK {fk_max:.3e}, gravity {g_max:.3e} N m");
    assert!(fk_max < 1e-12, "FK differs by {fk_max:e}");
    assert!(g_max < 1e-9, "gravity torques differ by {g_max:e} N m");
}

#[test]
fn export_with_velocities_is_urdf_1_0_and_reads_back() {
    let wam = ArmModel::wam();
    let o = UrdfExportOptions {
        velocity_limits: Some(Joints::from_element(2.0)),
        ..opts()
    };
    let text = wam.to_urdf(&o);
    assert!(!text.contains("version=\"1.2\""));
    assert_eq!(text.matches("velocity=\"2.0\"").count(), DOF);
    let back = ArmModel::from_urdf_str(&text, "wam.urdf").unwrap();
    // Equal to rounding (the DH lengths come back through the frames' products: d5 reads
    // 0.30000000000000004), and the exact zeros and twists exactly.
    for (a, b) in back.dh.iter().zip(&wam.dh) {
        assert!(
            (a.d - b.d).abs() < 1e-15 && (a.a - b.a).abs() < 1e-15,
            "{a:?} {b:?}"
        );
        assert_eq!((a.alpha, a.theta_offset), (b.alpha, b.theta_offset));
        assert_eq!(a.a == 0.0, b.a == 0.0);
        assert_eq!(a.d == 0.0, b.d == 0.0);
    }
    let plain = wam.to_urdf(&opts());
    assert!(plain.contains("<robot name=\"Barrett WAM 7-DOF (wam7w)\" version=\"1.2\">"));
    assert!(!plain.contains("velocity="));
}

/// The world pose of a URDF `<origin xyz rpy>` chain element, written out by hand:
/// `R = Rz(yaw) Ry(pitch) Rx(roll)`, and a revolute joint's turn by Rodrigues' formula.
#[derive(Clone, Copy)]
struct Tf {
    r: Matrix3<f64>,
    p: Vector3<f64>,
}

impl Tf {
    fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> Tf {
        let rot = |axis: Vector3<f64>, t: f64| rodrigues(&axis, t);
        Tf {
            r: rot(Vector3::z(), rpy[2]) * rot(Vector3::y(), rpy[1]) * rot(Vector3::x(), rpy[0]),
            p: Vector3::from(xyz),
        }
    }
    fn then(&self, o: &Tf) -> Tf {
        Tf {
            r: self.r * o.r,
            p: self.r * o.p + self.p,
        }
    }
}

fn rodrigues(axis: &Vector3<f64>, t: f64) -> Matrix3<f64> {
    let k = axis.normalize();
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Matrix3::identity() + kx * t.sin() + kx * kx * (1.0 - t.cos())
}

/// The hand-written arm of tests/data/arm7_test.urdf, as tables: per joint (origin xyz,
/// rpy, axis), per link (inertial origin xyz, rpy, mass, inertia), then the fixed mount
/// and tool joints and the tool link's inertial.
/// A joint: origin xyz, origin rpy, axis.
type JointRow = ([f64; 3], [f64; 3], [f64; 3]);
/// An inertial: origin xyz, origin rpy, mass, ixx ixy ixz iyy iyz izz.
type InertialRow = ([f64; 3], [f64; 3], f64, [f64; 6]);

struct TestArm {
    mount: Tf,
    joints: [JointRow; DOF],
    inertials: [InertialRow; DOF],
    tool: Tf,
    tool_inertial: ([f64; 3], f64),
}

fn test_arm() -> TestArm {
    TestArm {
        mount: Tf::origin([0.0, 0.0, 0.05], [0.0; 3]),
        joints: [
            ([0.0, 0.0, 0.1], [0.0; 3], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 0.2], [0.0; 3], [0.0, 1.0, 0.0]),
            ([0.0, 0.0, 0.3], [0.0; 3], [0.0, 1.0, 0.0]),
            ([0.04, 0.0, 0.25], [0.0; 3], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 0.2], [0.0, 0.0, 0.4], [1.0, 0.0, 0.0]),
            ([0.1, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.0, 1.0]),
            ([0.0, 0.0, 0.07], [0.0; 3], [0.0, 0.0, -1.0]),
        ],
        // ixx ixy ixz iyy iyz izz
        inertials: [
            (
                [0.01, -0.02, 0.1],
                [0.1, 0.2, 0.3],
                3.0,
                [0.02, 0.001, -0.002, 0.03, 0.0005, 0.01],
            ),
            (
                [0.0, 0.03, 0.15],
                [-0.4, 0.0, 0.2],
                2.5,
                [0.025, 0.0, 0.001, 0.02, 0.0, 0.005],
            ),
            (
                [0.02, 0.0, 0.12],
                [0.0, 0.3, 0.0],
                1.5,
                [0.01, 0.0002, 0.0, 0.012, -0.0003, 0.003],
            ),
            (
                [0.0, 0.01, 0.08],
                [0.0; 3],
                1.0,
                [0.004, 0.0, 0.0, 0.004, 0.0, 0.001],
            ),
            (
                [0.05, 0.0, 0.01],
                [0.5, -0.2, 0.1],
                0.6,
                [0.0008, 0.0001, 0.0, 0.001, 0.0, 0.0009],
            ),
            (
                [0.0, 0.0, 0.03],
                [0.0; 3],
                0.4,
                [0.0003, 0.0, 0.0, 0.0003, 0.0, 0.0002],
            ),
            (
                [0.001, 0.002, 0.01],
                [0.0; 3],
                0.1,
                [0.00005, 0.0, 0.0, 0.00005, 0.0, 0.00008],
            ),
        ],
        tool: Tf::origin([0.0, 0.0, 0.05], [0.0, 0.0, 0.5]),
        tool_inertial: ([0.01, 0.0, 0.02], 0.2),
    }
}

/// Per moving link at `q`: its URDF frame (on its joint's axis), the axis in the world,
/// then the tool frame.
fn urdf_fk(arm: &TestArm, q: &Joints) -> ([Tf; DOF], [Vector3<f64>; DOF], Tf) {
    let mut x = arm.mount;
    let mut frames = [x; DOF];
    let mut axes = [Vector3::zeros(); DOF];
    for i in 0..DOF {
        let (xyz, rpy, axis) = arm.joints[i];
        x = x.then(&Tf::origin(xyz, rpy));
        let a = Vector3::from(axis);
        axes[i] = x.r * a.normalize();
        x = x.then(&Tf {
            r: rodrigues(&a, q[i]),
            p: Vector3::zeros(),
        });
        frames[i] = x;
    }
    (frames, axes, x.then(&arm.tool))
}

fn test_urdf() -> ArmModel {
    ArmModel::from_urdf(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/arm7_test.urdf"
    ))
    .unwrap()
}

#[test]
fn hand_written_urdf_reads_to_its_own_kinematics() {
    let m = test_urdf();
    let arm = test_arm();
    assert_eq!(m.name, "arm7_test");
    assert_eq!(m.joint_min[6], -3.1);
    assert_eq!(m.joint_max[0], 2.9);
    assert_eq!(m.control.torque_limits[1], 60.0);
    assert_eq!(m.joint_damping[0], 0.5);
    assert_eq!(m.home, Joints::zeros());
    // Rows 1 and 2 by hand. Axes 1 (z) and 2 (y) meet at z = 0.05 + 0.1 + 0.2: d1 = 0.35,
    // x1 = +x (within 90 degrees of x0), and z turns onto y about +x by -pi/2. Axes 2 and 3
    // are parallel 0.3 apart: the normal through frame 1's origin, x2 = -z (x1 x (-z) = +y
    // = z1, so theta_offset = +pi/2), a2 = -0.3 along x2, d2 = 0, no twist.
    let h = std::f64::consts::FRAC_PI_2;
    assert!((m.dh[0].d - 0.35).abs() < 1e-15, "{:?}", m.dh[0]);
    assert_eq!(
        (m.dh[0].a, m.dh[0].alpha, m.dh[0].theta_offset),
        (0.0, -h, 0.0)
    );
    assert!((m.dh[1].a + 0.3).abs() < 1e-15, "{:?}", m.dh[1]);
    assert_eq!(
        (m.dh[1].d, m.dh[1].alpha, m.dh[1].theta_offset),
        (0.0, 0.0, h)
    );
    // Not the WAM's structure: the analytic IK refuses it, naming what differs.
    let e = WamIk::new(&m).unwrap_err().to_string();
    assert!(e.contains("arm7_test") && e.contains("joint 2"), "{e}");

    let d = ArmDynamics::new(&m);
    let mut rng = ChaCha8Rng::seed_from_u64(1502);
    let (mut tool_max, mut axis_max, mut g_max) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = random_q(&m, &mut rng);
        let (frames, axes, tool) = urdf_fk(&arm, &q);
        // The tool plate is the URDF's last link.
        let x = fk(&m, &q);
        let r = x.rotation.to_rotation_matrix();
        tool_max = tool_max
            .max((x.translation.vector - tool.p).abs().max())
            .max((r.matrix() - tool.r).abs().max());
        // DH frame k-1 has its z on joint k's axis, through the URDF link frame's origin.
        let dh = link_frames(&m, &q);
        for k in 1..DOF {
            let f = &dh[k - 1];
            let z = f.r.column(2).into_owned();
            let off = (frames[k].p - f.p) - z * (frames[k].p - f.p).dot(&z);
            axis_max = axis_max.max((z - axes[k]).norm()).max(off.norm());
        }
        // Gravity holding torques from the links' centres of mass, by hand: joint k holds
        // the weight of everything beyond it, G_k = -sum_j ((c_j - o_k) x m_j g) . z_k.
        let mut coms: Vec<(f64, Vector3<f64>)> = (0..DOF)
            .map(|j| {
                let (xyz, rpy, mass, _) = arm.inertials[j];
                (mass, frames[j].then(&Tf::origin(xyz, rpy)).p)
            })
            .collect();
        let (txyz, tmass) = arm.tool_inertial;
        coms.push((tmass, tool.then(&Tf::origin(txyz, [0.0; 3])).p));
        let g = gravity_torques(&d, &q);
        for k in 0..DOF {
            let (o, z) = (frames[k].p, axes[k]);
            let by_hand: f64 = coms[k..]
                .iter()
                .map(|(mass, c)| {
                    let weight = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY * mass);
                    -(c - o).cross(&weight).dot(&z)
                })
                .sum();
            g_max = g_max.max((g[k] - by_hand).abs());
        }
    }
    println!("hand-written URDF: tool {tool_max:.3e}, axes {axis_max:.3e}, gravity {g_max:.3e}");
    assert!(tool_max < 1e-12, "tool frame differs by {tool_max:e}");
    assert!(
        axis_max < 1e-12,
        "DH z axes miss the joint axes by {axis_max:e}"
    );
    assert!(g_max < 1e-9, "gravity torques differ by {g_max:e}");
}

#[test]
fn hand_written_urdf_inertia_tensors_are_moved_into_the_dh_frames() {
    // Link 3's tensor, turned into the world at a random q both ways: from the model's DH
    // frame and from the URDF's inertial frame. Link 7 carries the tool's mass too.
    let m = test_urdf();
    let arm = test_arm();
    let mut rng = ChaCha8Rng::seed_from_u64(1503);
    for _ in 0..100 {
        let q = random_q(&m, &mut rng);
        let (frames, _, _) = urdf_fk(&arm, &q);
        let dh = link_frames(&m, &q);
        for j in 0..DOF - 1 {
            let (xyz, rpy, mass, t) = arm.inertials[j];
            let i_in = Matrix3::new(t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5]);
            let x_in = frames[j].then(&Tf::origin(xyz, rpy));
            let want = x_in.r * i_in * x_in.r.transpose();
            let got = dh[j].r * m.links[j].inertia * dh[j].r.transpose();
            assert!((want - got).abs().max() < 1e-15, "link {j}");
            assert_eq!(m.links[j].mass, mass);
            let com = dh[j].r * m.links[j].com + dh[j].p;
            assert!((com - x_in.p).norm() < 1e-12);
        }
        assert!((m.links[6].mass - 0.3).abs() < 1e-15);
    }
}

#[test]
fn export_collision_shapes_follow_the_link_frames() {
    // Each capsule's cylinder, read back with urdf-rs and placed by the exported joint
    // origins, runs from the origin of DH frame k-1 to that of frame k (world, at q).
    let wam = ArmModel::wam();
    let robot = urdf_rs::read_from_string(&wam.to_urdf(&opts())).unwrap();
    assert_eq!(robot.links.len(), DOF + 2);
    assert_eq!(robot.joints.len(), DOF + 1);
    let q = Joints::from([0.3, -0.8, 0.4, 1.9, -1.0, 0.6, 0.2]);
    let dh = link_frames(&wam, &q);
    let mut x = Tf::origin([0.0; 3], [0.0; 3]);
    for (i, joint) in robot.joints.iter().take(DOF).enumerate() {
        x = x.then(&Tf::origin(joint.origin.xyz.0, joint.origin.rpy.0));
        x = x.then(&Tf {
            r: rodrigues(&Vector3::from(joint.axis.xyz.0), q[i]),
            p: Vector3::zeros(),
        });
        let link = robot
            .links
            .iter()
            .find(|l| l.name == joint.child.link)
            .unwrap();
        let start = if i == 0 {
            Vector3::zeros()
        } else {
            dh[i - 1].p
        };
        let cylinders: Vec<_> = link
            .collision
            .iter()
            .filter_map(|c| match c.geometry {
                urdf_rs::Geometry::Cylinder { radius, length } => Some((c, radius, length)),
                _ => None,
            })
            .collect();
        if SIM_RADII[i] == 0.0 {
            assert!(link.collision.is_empty(), "link {}", i + 1);
            continue;
        }
        if (dh[i].p - start).norm() < 1e-6 {
            // Link 6 of the WAM: its frames 5 and 6 coincide, a ball.
            assert_eq!(link.collision.len(), 1);
            continue;
        }
        let (c, radius, length) = cylinders[0];
        assert_eq!(radius, SIM_RADII[i]);
        let xc = x.then(&Tf::origin(c.origin.xyz.0, c.origin.rpy.0));
        let half = xc.r.column(2) * (length / 2.0);
        let (e1, e2) = (xc.p - half, xc.p + half);
        let ends = ((e1 - start).norm() + (e2 - dh[i].p).norm())
            .min((e2 - start).norm() + (e1 - dh[i].p).norm());
        assert!(ends < 1e-12, "link {}: ends off by {ends:e}", i + 1);
        // Capsules have a sphere at each end; link 7 is a plain cylinder.
        let spheres = link.collision.len() - 1;
        assert_eq!(spheres, if i == DOF - 1 { 0 } else { 2 }, "link {}", i + 1);
    }
}
