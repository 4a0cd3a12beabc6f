//! Kinematics figures: FK, Jacobian and one analytic IK call.

use super::{median_ns, BenchRow};
use touchfit::{fk, jacobian_world, ArmModel, Joints, WamIk};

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
    vec![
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
    ]
}
