//! Criterion benches of the kinematics: FK, Jacobian, analytic IK for one theta3, and every
//! closest-IK search on (pose, reference) pairs as along a densely sampled path.
//!
//! `cargo bench -p touchfit --bench kinematics` (add `-- --measurement-time 1` for a quick run).
//! The comparison with the `k` crate lives in crates/touchfit-kbench, so that no other build
//! compiles `k`: `cargo bench -p touchfit-kbench --features k`.

use criterion::{criterion_group, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use touchfit::{
    kinematics::{closest_ik, fk, jacobian_world, SearchMethod, SearchOptions, WamIk},
    math::{Joints, Pose},
    model::ArmModel,
};

/// Seeded random configuration inside the limits with a margin.
fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng, margin: f64) -> Joints {
    Joints::from_fn(|i, _| rng.random_range(m.joint_min[i] + margin..m.joint_max[i] - margin))
}

/// (pose, reference) pairs as between neighbouring 1 mm knots of a path.
fn near_pairs(m: &ArmModel, n: usize, seed: u64) -> Vec<(Pose, Joints)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let q = random_q(m, &mut rng, 0.05);
            let dq = Joints::from_fn(|_, _| rng.random_range(-1.5e-3..1.5e-3));
            (fk(m, &(q + dq)), q)
        })
        .collect()
}

fn primitives(c: &mut Criterion) {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let q = Joints::from([0.3, 0.6, -0.4, 1.6, 0.2, 0.7, -0.1]);
    let x = fk(&m, &q);
    let mut g = c.benchmark_group("kinematics");
    g.bench_function("fk", |b| b.iter(|| fk(&m, black_box(&q))));
    g.bench_function("jacobian_world", |b| {
        b.iter(|| jacobian_world(&m, black_box(&q)))
    });
    g.bench_function("ik_one_theta3", |b| {
        b.iter(|| ik.solve(black_box(&x), q[2], &q))
    });
    g.finish();
}

fn searches(c: &mut Criterion) {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let pairs = near_pairs(&m, 256, 11);
    let opts = SearchOptions::default();
    let mut g = c.benchmark_group("closest_ik");
    for method in SearchMethod::ALL {
        g.bench_function(method.name(), |b| {
            let mut i = 0;
            b.iter(|| {
                i = (i + 1) % pairs.len();
                let (x, r) = &pairs[i];
                closest_ik(&ik, x, r, method, &opts)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, primitives, searches);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
}
