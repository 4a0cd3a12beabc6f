//! The `k` crate's `JacobianIkSolver` against touchfit's closest IK (local search), side by
//! side on the same WAM chain (built from our DH table) and the same seeded targets: two
//! criterion benches, then one summary line on stderr (medians, means, success rates and the
//! median ratio over 500 targets, the two solvers alternating).
//!
//! `cargo bench -p touchfit-kbench --features k` (add `-- --measurement-time 1` for a quick
//! run). Without the feature this crate builds nothing, so `k` and its second nalgebra stay
//! out of every other build.

use criterion::{criterion_group, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;
use touchfit::{
    kinematics::{closest_ik, fk, fk_frame, SearchMethod, SearchOptions, WamIk},
    math::{Joints, Pose},
    model::ArmModel,
};

/// Seeded random configuration inside the limits with a margin.
fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng, margin: f64) -> Joints {
    Joints::from_fn(|i, _| rng.random_range(m.joint_min[i] + margin..m.joint_max[i] - margin))
}

/// The WAM as a `k` chain: node i rotates about its z axis after the fixed part
/// Trans_z(d) Trans_x(a) Rot_x(alpha) of DH row i-1 (Eq. 14); a fixed tool node carries
/// row 7's. nalgebra 0.30 (k's) is reached through plain numbers only.
fn k_chain(m: &ArmModel) -> k::SerialChain<f64> {
    use k::nalgebra as kna;
    let fixed = |row: &touchfit::model::DhRow| {
        kna::Isometry3::from_parts(
            kna::Translation3::new(row.a, 0.0, row.d),
            kna::UnitQuaternion::from_axis_angle(&kna::Vector3::x_axis(), row.alpha),
        )
    };
    let mut nodes: Vec<k::Node<f64>> = Vec::new();
    for i in 0..7 {
        let origin = if i == 0 {
            kna::Isometry3::identity()
        } else {
            fixed(&m.dh[i - 1])
        };
        let node = k::NodeBuilder::new()
            .name(&format!("j{}", i + 1))
            .joint_type(k::JointType::Rotational {
                axis: kna::Vector3::z_axis(),
            })
            .limits(Some(k::joint::Range::new(m.joint_min[i], m.joint_max[i])))
            .origin(origin)
            .into_node();
        if let Some(p) = nodes.last() {
            node.set_parent(p);
        }
        nodes.push(node);
    }
    let tool = k::NodeBuilder::new()
        .name("tool_plate")
        .origin(fixed(&m.dh[6]))
        .into_node();
    tool.set_parent(nodes.last().unwrap());
    let chain = k::SerialChain::from_end(&tool);
    // Keep the nodes alive through the chain (it holds them by Arc).
    drop(nodes);
    chain
}

fn to_k(x: &Pose) -> k::nalgebra::Isometry3<f64> {
    let t = x.translation.vector;
    let q = x.rotation.quaternion();
    k::nalgebra::Isometry3::from_parts(
        k::nalgebra::Translation3::new(t.x, t.y, t.z),
        k::nalgebra::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(
            q.w, q.i, q.j, q.k,
        )),
    )
}

/// Seeded targets for the comparison: FK of a random configuration, and a start 0.1 rad per
/// joint away from it (as when tracking a path from a nearby configuration).
fn k_targets(m: &ArmModel, n: usize) -> Vec<(Pose, Joints)> {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    (0..n)
        .map(|_| {
            let q = random_q(m, &mut rng, 0.15);
            let dq = Joints::from_fn(|_, _| rng.random_range(-0.1..0.1));
            (fk(m, &q), q + dq)
        })
        .collect()
}

/// Pose error: metres of translation plus radians of rotation.
fn pose_error(m: &ArmModel, q: &Joints, x: &Pose) -> f64 {
    let f = fk_frame(m, q);
    let xr = x.rotation.to_rotation_matrix();
    (f.p - x.translation.vector).norm() + touchfit::math::rotation_angle_between(&f.r, xr.matrix())
}

const TOL: f64 = 1e-6;

fn k_solver() -> k::JacobianIkSolver<f64> {
    // Same accuracy demand as ours (1e-6 m / rad); k's default step multiplier; enough tries
    // for that accuracy from 0.1 rad away.
    k::JacobianIkSolver::new(TOL / 2.0, TOL / 2.0, 0.5, 100)
}

fn solve_k(
    arm: &k::SerialChain<f64>,
    solver: &k::JacobianIkSolver<f64>,
    x: &k::nalgebra::Isometry3<f64>,
    start: &Joints,
) -> Option<Joints> {
    use k::InverseKinematicsSolver;
    arm.set_joint_positions_clamped(start.as_slice());
    solver.solve(arm, x).ok()?;
    Some(Joints::from_row_slice(&arm.joint_positions()))
}

fn solve_ours(ik: &WamIk, x: &Pose, start: &Joints) -> Option<Joints> {
    closest_ik(ik, x, start, SearchMethod::Local, &SearchOptions::default()).map(|s| s.joints)
}

fn versus_k(c: &mut Criterion) {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let arm = k_chain(&m);
    let solver = k_solver();
    let targets = k_targets(&m, 200);
    let k_targets: Vec<_> = targets.iter().map(|(x, _)| to_k(x)).collect();
    let mut g = c.benchmark_group("versus_k");
    g.bench_function("k_jacobian_ik_solver", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % targets.len();
            solve_k(&arm, &solver, &k_targets[i], &targets[i].1)
        })
    });
    g.bench_function("touchfit_closest_ik_local", |b| {
        let mut i = 0;
        b.iter(|| {
            i = (i + 1) % targets.len();
            solve_ours(&ik, &targets[i].0, &targets[i].1)
        })
    });
    g.finish();
}

/// One pass over the same targets, the two solvers alternating, for the summary line.
fn summary() {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let arm = k_chain(&m);
    let solver = k_solver();
    // The k chain is the same arm: its FK agrees with ours.
    let q = Joints::from([0.3, 0.6, -0.4, 1.6, 0.2, 0.7, -0.1]);
    arm.set_joint_positions_clamped(q.as_slice());
    let xk = arm.end_transform();
    let x = fk(&m, &q);
    let dt = (xk.translation.vector.x - x.translation.vector.x).abs()
        + (xk.translation.vector.y - x.translation.vector.y).abs()
        + (xk.translation.vector.z - x.translation.vector.z).abs();
    assert!(
        dt < 1e-12,
        "the k chain differs from the DH table by {dt} m"
    );

    let targets = k_targets(&m, 500);
    let (mut t_k, mut t_ours) = (Vec::new(), Vec::new());
    let (mut ok_k, mut ok_ours) = (0, 0);
    for (x, start) in &targets {
        let xk = to_k(x);
        let s = Instant::now();
        let rk = black_box(solve_k(&arm, &solver, &xk, start));
        t_k.push(s.elapsed().as_secs_f64());
        let s = Instant::now();
        let ro = black_box(solve_ours(&ik, x, start));
        t_ours.push(s.elapsed().as_secs_f64());
        let good = |r: Option<Joints>| {
            r.is_some_and(|q| m.within_limits(&q) && pose_error(&m, &q, x) < TOL)
        };
        ok_k += usize::from(good(rk));
        ok_ours += usize::from(good(ro));
    }
    let med = |t: &mut Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let mean = |t: &Vec<f64>| t.iter().sum::<f64>() / t.len() as f64;
    let (mean_k, mean_o) = (mean(&t_k), mean(&t_ours));
    let (med_k, med_o) = (med(&mut t_k), med(&mut t_ours));
    let n = targets.len() as f64;
    eprintln!(
        "versus k: {} seeded WAM targets, start 0.1 rad/joint away, success = in limits and \
         pose error < {TOL:e}: k JacobianIkSolver median {:.1} us (mean {:.1} us) per solve, \
         success {:.1}%; touchfit closest IK (local) median {:.2} us (mean {:.2} us), success \
         {:.1}%; median ratio {:.0}x",
        targets.len(),
        med_k * 1e6,
        mean_k * 1e6,
        100.0 * ok_k as f64 / n,
        med_o * 1e6,
        mean_o * 1e6,
        100.0 * ok_ours as f64 / n,
        med_k / med_o
    );
}

criterion_group!(benches, versus_k);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    summary();
}
