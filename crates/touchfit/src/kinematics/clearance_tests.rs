use super::*;
use crate::kinematics::fk::fk;
use parry3d_f64::math::Vector as GVec;
use parry3d_f64::shape::{Capsule, Shape};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TABLE_Z: f64 = -0.26;

fn random_joints(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
    Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]))
}

/// The lowest point of each link's capsule from parry's own bounding box of the shape.
fn parry_lowest(m: &ArmModel, q: &Joints, outline: &LinkOutline) -> Option<Clearance> {
    let frames = link_frames(m, q);
    let mut prev = GVec::ZERO;
    let mut best: Option<Clearance> = None;
    for (i, f) in frames.iter().enumerate() {
        let p = GVec::new(f.p.x, f.p.y, f.p.z);
        let r = outline.radius[i];
        if r > 0.0 {
            let aabb = Capsule::new(prev, p, r).compute_local_aabb();
            let d = aabb.mins.z - TABLE_Z;
            if best.is_none_or(|c| d < c.distance) {
                best = Some(Clearance {
                    link: i + 1,
                    distance: d,
                });
            }
        }
        prev = p;
    }
    best
}

#[test]
fn the_upright_arm_clears_by_its_upper_arm() {
    // All joints zero: the arm points straight up from the shoulder, so the upper arm (link
    // 3, from the shoulder at z = 0, radius 5 cm) is the lowest link: 0.26 - 0.05 above.
    let m = ArmModel::wam();
    let c = table_clearance(&m, &Joints::zeros(), &LinkOutline::wam(), TABLE_Z).unwrap();
    assert_eq!(c.link, 3);
    assert!((c.distance - 0.21).abs() < 1e-12, "{c:?}");
}

#[test]
fn clearance_matches_parry_capsules_over_random_configurations() {
    let m = ArmModel::wam();
    let outline = LinkOutline::wam();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..500 {
        let q = random_joints(&m, &mut rng);
        let got = table_clearance(&m, &q, &outline, TABLE_Z).unwrap();
        let want = parry_lowest(&m, &q, &outline).unwrap();
        assert_eq!(got.link, want.link, "{q:?}");
        assert!(
            (got.distance - want.distance).abs() < 1e-9,
            "{got:?} {want:?}"
        );
    }
}

#[test]
fn no_outline_no_clearance() {
    let m = ArmModel::wam();
    let none = LinkOutline { radius: [0.0; DOF] };
    assert!(table_clearance(&m, &Joints::zeros(), &none, TABLE_Z).is_none());
    let keep = TableKeepout {
        outline: none,
        table_z: 10.0,
        margin: 1.0,
    };
    assert!(keep.clears(&m, &Joints::zeros()));
}

#[test]
fn closest_clear_ik_is_the_closest_clear_grid_solution() {
    // Where the cradle task's approach ended in a run (sensed joints): A held level low beside B;
    // the solution closest to the start (elbow turned down) has the elbow on the table.
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let reference = Joints::from([1.978, 1.624, -2.28, 2.087, 0.002, 1.134, -0.712]);
    let x_we = fk(
        &m,
        &Joints::from([2.093, 1.987, -1.914, 2.387, 0.374, 1.108, -0.629]),
    );
    let keepout = TableKeepout {
        outline: LinkOutline::wam(),
        table_z: TABLE_Z,
        margin: 0.03,
    };
    let step = 0.01;
    let got = closest_clear_ik(&m, &ik, &x_we, &reference, step, &keepout).unwrap();
    let f = fk(&m, &got.joints);
    assert!((f.translation.vector - x_we.translation.vector).norm() < 1e-9);
    assert!(f.rotation.angle_to(&x_we.rotation) < 1e-9);
    assert!(keepout.clears(&m, &got.joints));
    // Brute force over the same grid: no clear solution is closer, and some solution that
    // does not clear is (else the test would not exercise the keep-out).
    let (lo, hi) = ik.theta3_range();
    let mut closer_unclear = false;
    let mut t3 = lo;
    while t3 <= hi {
        for q in ik.solve(&x_we, t3, &reference).iter() {
            let d = manhattan(q, &reference);
            if keepout.clears(&m, q) {
                assert!(d >= got.manhattan - 1e-12, "{q:?} is closer");
            } else if d < got.manhattan {
                closer_unclear = true;
            }
        }
        t3 += step;
    }
    assert!(closer_unclear, "the keep-out changed nothing here");
}

#[test]
fn closest_clear_ik_refuses_what_no_solution_clears() {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let q = Joints::from([0.3, 0.9, 0.2, 1.6, 0.1, 0.5, 0.0]);
    let keepout = TableKeepout {
        outline: LinkOutline::wam(),
        table_z: 0.5, // above the shoulder: no configuration clears it
        margin: 0.03,
    };
    assert!(closest_clear_ik(&m, &ik, &fk(&m, &q), &q, 0.01, &keepout).is_none());
    assert!(closest_clear_ik(&m, &ik, &fk(&m, &q), &q, f64::NAN, &keepout).is_none());
}
