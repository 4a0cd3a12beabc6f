//! `touchfit kinematics-demo`: the kinematics demonstration.
//!
//! It shows forward kinematics at a few configurations, every IK branch of one pose, and the
//! dissertation's path conversion (3.2.1): a densely sampled straight slide of the tool
//! plate converted knot by knot backwards from the goal, each knot's closest IK solution to
//! the next knot's, by every closest-IK search, with evaluations, times and differences.

use anyhow::{bail, Result};
use clap::Args;
use nalgebra::{Translation3, Vector3};
use std::time::Instant;
use touchfit::{
    closest_ik, fk, grasp_posture, manhattan, manipulability, ArmModel, Joints, Pose, SearchMethod,
    SearchOptions, WamIk,
};

/// Arguments of `touchfit kinematics-demo`.
#[derive(Debug, Args)]
pub struct KinematicsDemoArgs {
    /// Repetitions of each path conversion for the timing medians.
    #[arg(long, default_value_t = 15)]
    pub reps: usize,
}

/// The demo path: the tool plate tilted in front of the robot, slid 8 cm along a horizontal
/// diagonal in 1 mm knots (81 poses) while turning 10 degrees about its own z axis, as a
/// held part might be screwed along a slot. Returns the knots, goal last.
pub fn slide_path(model: &ArmModel) -> Vec<Pose> {
    let q_mid = Joints::from(DEMO_MID);
    let x_mid = fk(model, &q_mid);
    let dir = Vector3::new(0.6, 0.8, 0.0);
    (0..=80)
        .map(|k| {
            let s = -0.04 + 0.001 * f64::from(k);
            let turn = nalgebra::UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                (10f64).to_radians() * s / 0.08,
            );
            Translation3::from(dir * s) * x_mid * turn
        })
        .collect()
}

/// The configuration at the middle of the demo path. From the grasp-posture goal, the path
/// passes the wrist singularity (theta6 = 0) about a third of the way back, where the
/// searches part ways.
pub const DEMO_MID: [f64; 7] = [0.1, 1.3, 0.9, 2.4, -1.6, 0.5, 0.0];

/// The goal configuration of a path: the grasp-posture heuristic of 3.2.1 at the last knot.
pub fn goal_configuration(model: &ArmModel, ik: &WamIk, knots: &[Pose]) -> Option<Joints> {
    let goal = knots.last()?;
    grasp_posture(model, ik, goal, &model.home, 0.01).map(|g| g.joints)
}

/// One conversion of a path to joints.
#[derive(Debug, Clone)]
pub struct PathRun {
    /// Joint configuration per knot (same order as the knots).
    pub joints: Vec<Joints>,
    /// Analytic IK evaluations over all knots (the goal's not included).
    pub evaluations: usize,
    /// Knots where the search found nothing and the exhaustive search was used instead.
    pub fallbacks: usize,
}

/// Converts `knots` backwards from `goal_q` (the configuration at the last knot): each
/// knot's closest IK solution to the next knot's configuration (3.2.1). A local search that
/// finds nothing falls back to the exhaustive search. `None` if a knot is out of reach.
pub fn convert_backwards(
    ik: &WamIk,
    knots: &[Pose],
    goal_q: &Joints,
    method: SearchMethod,
    opts: &SearchOptions,
) -> Option<PathRun> {
    let n = knots.len();
    let mut joints = vec![*goal_q; n];
    let mut evaluations = 0;
    let mut fallbacks = 0;
    for k in (0..n.saturating_sub(1)).rev() {
        let reference = joints[k + 1];
        let sol = match closest_ik(ik, &knots[k], &reference, method, opts) {
            Some(s) => s,
            None => {
                fallbacks += 1;
                closest_ik(ik, &knots[k], &reference, SearchMethod::Exhaustive, opts)?
            }
        };
        evaluations += sol.evaluations;
        joints[k] = sol.joints;
    }
    Some(PathRun {
        joints,
        evaluations,
        fallbacks,
    })
}

/// Median wall time (s) of `reps` runs of `f`.
fn median_s<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let s = Instant::now();
            std::hint::black_box(f());
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn fmt_q(q: &Joints) -> String {
    q.iter()
        .map(|v| format!("{v:7.4}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs the demo.
pub fn run(a: &KinematicsDemoArgs) -> Result<()> {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m)?;
    println!("touchfit kinematics demo: {}", m.name);

    println!("\n1. Forward kinematics (tool-plate position, manipulability sqrt(det(J J^T)))");
    let zero = Joints::zeros();
    let ready = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.45, 0.0]);
    let bent = Joints::from([0.3, -0.6, 1.2, 2.0, -2.0, 0.8, 1.0]);
    for (name, q) in [
        ("zero", zero),
        ("home", m.home),
        ("ready", ready),
        ("bent", bent),
    ] {
        let p = fk(&m, &q).translation.vector;
        println!(
            "   {name:<6} q = [{}]  p = ({:7.4}, {:7.4}, {:7.4}) m  w = {:.5}",
            fmt_q(&q),
            p.x,
            p.y,
            p.z,
            manipulability(&m, &q)
        );
    }
    println!("   (zero: straight up at l1 + l2 + l3 = 0.91 m; home is folded, near-singular)");

    println!("\n2. Analytic IK (Appendix A.2): every branch of the 'bent' pose at theta3 = 1.2");
    let x = fk(&m, &bent);
    let sols = ik.solve(&x, bent[2], &bent);
    for s in sols.iter() {
        let xs = fk(&m, s);
        let err = (xs.translation.vector - x.translation.vector).norm()
            + xs.rotation.angle_to(&x.rotation);
        let mark = if manhattan(s, &bent) < 1e-9 {
            "  <- q"
        } else {
            ""
        };
        println!("   [{}]  pose error {err:.1e}{mark}", fmt_q(s));
    }
    println!("   {} branch(es) inside the joint limits", sols.len());

    println!("\n3. Path conversion (3.2.1): 8 cm slide of the tool plate, 1 mm knots, backwards");
    let knots = slide_path(&m);
    let Some(goal_q) = goal_configuration(&m, &ik, &knots) else {
        bail!("the demo path's goal is out of reach");
    };
    println!(
        "   {} knots; goal configuration by the grasp-posture heuristic: [{}]",
        knots.len(),
        fmt_q(&goal_q)
    );
    let opts = SearchOptions::default();
    let mut runs = Vec::new();
    for method in SearchMethod::ALL {
        let Some(run) = convert_backwards(&ik, &knots, &goal_q, method, &opts) else {
            bail!(
                "the demo path is out of reach for the {} search",
                method.name()
            );
        };
        let secs = median_s(a.reps, || {
            convert_backwards(&ik, &knots, &goal_q, method, &opts)
        });
        runs.push((method, run, secs));
    }
    let (_, ex_run, ex_secs) = runs[0].clone();
    println!(
        "   {:<13} {:>11} {:>9} {:>10} {:>9} {:>14} {:>9} {:>8}",
        "search",
        "evaluations",
        "per knot",
        "time (ms)",
        "speed-up",
        "max |dq| vs ex",
        "max step",
        "farther"
    );
    for (method, run, secs) in &runs {
        let max_diff = run
            .joints
            .iter()
            .zip(&ex_run.joints)
            .map(|(a, b)| manhattan(a, b))
            .fold(0.0, f64::max);
        // At each knot, is this search's answer farther from its own reference than the
        // exhaustive search's answer from that same reference?
        let farther = (0..knots.len() - 1)
            .filter(|&k| {
                let r = run.joints[k + 1];
                let ex = closest_ik(&ik, &knots[k], &r, SearchMethod::Exhaustive, &opts)
                    .map_or(f64::INFINITY, |s| s.manhattan);
                manhattan(&run.joints[k], &r) > ex + 1e-12
            })
            .count();
        let max_step = run
            .joints
            .windows(2)
            .map(|w| manhattan(&w[0], &w[1]))
            .fold(0.0, f64::max);
        println!(
            "   {:<13} {:>11} {:>9.2} {:>10.3} {:>8.1}x {:>14.3} {:>9.4} {:>5}/{}{}",
            method.name(),
            run.evaluations,
            run.evaluations as f64 / (knots.len() - 1) as f64,
            secs * 1e3,
            ex_secs / secs,
            max_diff,
            max_step,
            farther,
            knots.len() - 1,
            if run.fallbacks > 0 {
                format!("  ({} fallbacks)", run.fallbacks)
            } else {
                String::new()
            }
        );
    }
    println!(
        "   speed-up: median time of the exhaustive conversion over this one (same run, {} reps);",
        a.reps
    );
    println!("   max |dq| vs ex: largest Manhattan distance between its joint path and the exhaustive one;");
    println!("   max step: largest Manhattan distance between neighbouring knots (smoothness of the path);");
    println!("   farther: knots where it is farther from its reference than exhaustive search from the same reference.");
    Ok(())
}
