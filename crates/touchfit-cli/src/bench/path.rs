//! Path conversion figures (dissertation 3.2): a 1,000-knot path converted end to end, with
//! the configured local search and with exhaustive search only, side by side.

use super::{median_ns, BenchRow};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;
use touchfit::{
    kinematics::{fk, SearchMethod, WamIk},
    math::{Joints, Pose},
    model::ArmModel,
    path::{
        check_segment, convert_path, time_knots, CartesianCheck, CartesianPath, Conversion,
        ConvertOptions, Goal, JointSpline, SingularityOptions, SpeedLimits,
    },
};

/// The benchmark path: the tool plate over a table traces a 5 cm circle in the horizontal
/// plane while turning about its own z axis by up to 0.3 rad and back; it ends where it
/// starts, at FK of a known configuration (the goal).
fn circle_path(m: &ArmModel, q: &Joints, n: usize) -> CartesianPath {
    let x0 = fk(m, q);
    let z_e = x0.rotation * Vector3::z_axis();
    let knots = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            let a = 2.0 * PI * s;
            let dp = Vector3::new(0.05 * (a.cos() - 1.0), 0.05 * a.sin(), 0.0);
            let turn = UnitQuaternion::from_axis_angle(&z_e, 0.3 * (PI * s).sin());
            Pose::from_parts(
                Translation3::from(x0.translation.vector + dp),
                turn * x0.rotation,
            )
        })
        .collect();
    CartesianPath::from_knots(knots).expect("finite knots")
}

/// Measures the path figures.
pub fn run(quick: bool) -> Vec<BenchRow> {
    let (n, reps) = if quick { (100, 1) } else { (1000, 5) };
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).expect("the WAM has the WAM's structure");
    let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
    let path = circle_path(&m, &q, n);
    let limits = SpeedLimits::new(0.05, 0.5, 1.0).expect("positive limits");
    let (c_local, mut rows) = end_to_end_rows(&m, &ik, &path, &Goal::Joints(q), &limits, reps);
    rows.extend(stage_rows(&m, &path, &c_local, &limits, reps));
    rows
}

/// The whole chain (conversion, timing, spline, sampling) with the refined and with the
/// exhaustive search, interleaved; returns the refined search's conversion and the rows.
fn end_to_end_rows(
    m: &ArmModel,
    ik: &WamIk,
    path: &CartesianPath,
    goal: &Goal,
    limits: &SpeedLimits,
    reps: usize,
) -> (Conversion, Vec<BenchRow>) {
    let n = path.len();
    let local = ConvertOptions::default();
    let exhaustive = ConvertOptions {
        method: SearchMethod::Exhaustive,
        ..local
    };
    let end_to_end = |opts: &ConvertOptions| {
        let c = convert_path(m, ik, path, goal, opts).expect("the goal is FK(q)");
        let t = time_knots(&path.knots()[c.valid_from..], &c.joints, limits).expect("timing");
        let s = JointSpline::fit_with_cartesian(&t.knots, m, limits).expect("spline");
        (c, s.sample(m.control.control_rate_hz).expect("rate").len())
    };
    let (c_local, samples) = end_to_end(&local);
    let (c_exh, _) = end_to_end(&exhaustive);
    // Interleave the two measurements so that machine noise affects both alike.
    let mut t_local = Vec::new();
    let mut t_exh = Vec::new();
    for _ in 0..reps {
        t_local.push(median_ns(1, || end_to_end(&local)));
        t_exh.push(median_ns(1, || end_to_end(&exhaustive)));
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (tl, te) = (med(&mut t_local), med(&mut t_exh));
    let per = |t: f64| t / n as f64;
    let note = format!(
        "{n}-knot circle, median of {reps}; valid_from {} (local) / {} (exhaustive); {samples} samples at 500 Hz",
        c_local.valid_from, c_exh.valid_from
    );
    let rows = vec![
        BenchRow::new(
            "path",
            "convert+time+spline, Refined search",
            per(tl),
            "ns/knot",
            note.clone(),
        ),
        BenchRow::new(
            "path",
            "convert+time+spline, Exhaustive only",
            per(te),
            "ns/knot",
            note,
        ),
        BenchRow::new(
            "path",
            "exhaustive / local (end to end)",
            te / tl,
            "ratio",
            "same path, same run, interleaved",
        ),
        BenchRow::new(
            "path",
            "IK evaluations per knot, Refined",
            c_local.ik_evaluations as f64 / n as f64,
            "evaluations",
            format!("{} exhaustive fallbacks", c_local.fallbacks),
        ),
        BenchRow::new(
            "path",
            "IK evaluations per knot, Exhaustive",
            c_exh.ik_evaluations as f64 / n as f64,
            "evaluations",
            "0.01 rad grid over theta3",
        ),
    ];
    (c_local, rows)
}

/// The singularity check and the spline stage alone, on the converted path `c`.
fn stage_rows(
    m: &ArmModel,
    path: &CartesianPath,
    c: &Conversion,
    limits: &SpeedLimits,
    reps: usize,
) -> Vec<BenchRow> {
    let n = path.len();
    // The singularity check alone (Eqs. 26-29), over every segment of the converted path.
    let sopts = SingularityOptions::default();
    let t_check = median_ns(reps.max(3), || {
        let mut faults = 0;
        for i in 1..c.joints.len() {
            let x = &path.knots()[c.valid_from + i - 1];
            faults +=
                usize::from(check_segment(m, &c.joints[i], &c.joints[i - 1], x, &sopts).is_some());
        }
        faults
    });
    // The spline stage alone: joint limits only, and joint plus tool-plate limits.
    let timed = time_knots(&path.knots()[c.valid_from..], &c.joints, limits).expect("timing");
    let t_spline = median_ns(reps.max(3), || {
        JointSpline::fit(&timed.knots, &limits.joint)
    });
    let t_spline_cart = median_ns(reps.max(3), || {
        JointSpline::fit_with_cartesian(&timed.knots, m, limits)
    });
    let t_spline_sampled = median_ns(reps.max(3), || {
        JointSpline::fit_with_cartesian_check(&timed.knots, m, limits, CartesianCheck::Sampled)
    });
    let bound = JointSpline::fit_with_cartesian(&timed.knots, m, limits).expect("spline");
    let sampled =
        JointSpline::fit_with_cartesian_check(&timed.knots, m, limits, CartesianCheck::Sampled)
            .expect("spline");
    // The bound's trajectory, sampled densely: its true peak against the limit.
    let (v_peak, w_peak) = bound.cartesian_peak(m, 64);
    let per = |t: f64| t / n as f64;
    vec![
        BenchRow::new(
            "path",
            "spline fit, joint limits only",
            per(t_spline),
            "ns/knot",
            format!("median of {}", reps.max(3)),
        ),
        BenchRow::new(
            "path",
            "spline fit, joint + tool-plate limits",
            per(t_spline_cart),
            "ns/knot",
            format!(
                "median of {}; the bound from one Jacobian per knot (CartesianCheck::Bound)",
                reps.max(3)
            ),
        ),
        BenchRow::new(
            "path",
            "spline fit, joint + tool-plate limits, sampled check",
            per(t_spline_sampled),
            "ns/knot",
            format!(
                "median of {}; 33 Jacobians per segment per round (CartesianCheck::Sampled)",
                reps.max(3)
            ),
        ),
        BenchRow::new(
            "path",
            "spline fit, sampled check / bound",
            t_spline_sampled / t_spline_cart,
            "ratio",
            "same knots, same run",
        ),
        BenchRow::new(
            "path",
            "spline duration, bound / sampled check",
            bound.duration() / sampled.duration(),
            "ratio",
            format!(
                "{:.4} s vs {:.4} s; bound's dense peak {:.5} m/s of {} and {:.4} rad/s of {}",
                bound.duration(),
                sampled.duration(),
                v_peak,
                limits.linear,
                w_peak,
                limits.angular
            ),
        ),
        BenchRow::new(
            "path",
            "singularity check (Eqs. 26-29) alone",
            t_check / (c.joints.len().max(2) - 1) as f64,
            "ns/segment",
            format!("median of {}", reps.max(3)),
        ),
    ]
}
