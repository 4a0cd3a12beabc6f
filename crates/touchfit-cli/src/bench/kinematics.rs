//! Kinematics figures: FK, Jacobian, one analytic IK call, and the closest-IK searches along
//! the library's sample path ([`sample_slide_turn`]: 81 knots, 1 mm apart, the one the demo
//! converts), converted backwards knot by knot ([`closest_ik_chain`]).

use super::{median_ns, BenchRow};
use std::time::Instant;
use touchfit::{
    kinematics::{fk, grasp_posture, jacobian_world, SearchMethod, SearchOptions, WamIk},
    math::Joints,
    model::ArmModel,
    path::{closest_ik_chain, sample_slide_turn},
};

/// Measures the kinematics figures.
pub fn run(quick: bool) -> Vec<BenchRow> {
    let reps = if quick { 200 } else { 20_000 };
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).expect("the WAM has the WAM's structure");
    let q = Joints::from([0.3, 0.6, -0.4, 1.6, 0.2, 0.7, -0.1]);
    let x = fk(&m, &q);
    let fk_ns = median_ns(reps, || fk(&m, &q));
    let jac_ns = median_ns(reps, || jacobian_world(&m, &q));
    let ik_ns = median_ns(reps, || ik.solve(&x, q[2], &q));
    let mut rows = vec![
        BenchRow::new(
            "kinematics",
            "fk (tool-plate pose)",
            fk_ns,
            "ns",
            format!("median of {reps}"),
        ),
        BenchRow::new(
            "kinematics",
            "geometric Jacobian 6x7",
            jac_ns,
            "ns",
            format!("median of {reps}"),
        ),
        BenchRow::new(
            "kinematics",
            "analytic IK, one theta3 (all branches)",
            ik_ns,
            "ns",
            format!("median of {reps}"),
        ),
    ];
    rows.extend(path_searches(&m, &ik, quick));
    rows
}

/// Every search converting the demo path, the methods interleaved in each repetition so that
/// machine noise affects them alike; medians and ratios of medians.
fn path_searches(m: &ArmModel, ik: &WamIk, quick: bool) -> Vec<BenchRow> {
    let reps = if quick { 3 } else { 31 };
    let Ok(path) = sample_slide_turn(m) else {
        return vec![];
    };
    let Some(goal) = grasp_posture(m, ik, path.goal(), &m.home, 0.01).map(|g| g.joints) else {
        return vec![];
    };
    let opts = SearchOptions::default();
    let methods = SearchMethod::ALL;
    let mut times: Vec<Vec<f64>> = vec![Vec::with_capacity(reps); methods.len()];
    let mut evals = vec![0usize; methods.len()];
    for _ in 0..reps {
        for (i, &method) in methods.iter().enumerate() {
            let t = Instant::now();
            let run = closest_ik_chain(ik, &path, &goal, method, &opts);
            times[i].push(t.elapsed().as_nanos() as f64);
            evals[i] = std::hint::black_box(run).map_or(0, |r| r.ik_evaluations);
        }
    }
    let median: Vec<f64> = times
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect();
    let n_knots = path.len() - 1;
    let note = format!("{n_knots} knots, 1 mm apart, step 0.01 rad; median of {reps}");
    let mut rows = Vec::new();
    for (i, method) in methods.iter().enumerate() {
        rows.push(BenchRow::new(
            "kinematics",
            &format!("path conversion, {} search", method.name()),
            median[i] / 1e3,
            "us",
            note.clone(),
        ));
        rows.push(BenchRow::new(
            "kinematics",
            &format!("evaluations per knot, {}", method.name()),
            evals[i] as f64 / n_knots as f64,
            "evaluations",
            format!("{} analytic IK calls over the path", evals[i]),
        ));
    }
    for (i, method) in methods.iter().enumerate().skip(1) {
        rows.push(BenchRow::new(
            "kinematics",
            &format!("time ratio exhaustive/{}", method.name()),
            median[0] / median[i],
            "ratio",
            "medians of the whole-path conversion, same run",
        ));
    }
    rows.push(BenchRow::new(
        "kinematics",
        "ns per IK evaluation inside the exhaustive search",
        median[0] / evals[0].max(1) as f64,
        "ns",
        "path conversion time / evaluations",
    ));
    rows
}
