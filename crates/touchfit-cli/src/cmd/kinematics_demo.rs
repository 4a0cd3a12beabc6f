//! `touchfit kinematics-demo`: the kinematics demonstration.
//!
//! It shows forward kinematics at a few configurations, every IK branch of one pose, and the
//! dissertation's path conversion (3.2.1): the library's sample path (a densely sampled slide
//! of the tool plate, [`sample_slide_turn`]) converted knot by knot backwards from the goal,
//! each knot's closest IK solution to the next knot's ([`closest_ik_chain`]), by every
//! closest-IK search, with evaluations, times and differences.

use anyhow::{bail, Result};
use clap::Args;
use std::time::Instant;
use touchfit::{
    kinematics::{
        closest_ik, fk, grasp_posture, manipulability, SearchMethod, SearchOptions, WamIk,
    },
    math::{manhattan, Joints},
    model::ArmModel,
    path::{closest_ik_chain, sample_slide_turn, CartesianPath, IkChain},
};

/// Arguments of `touchfit kinematics-demo`.
#[derive(Debug, Args)]
pub struct KinematicsDemoArgs {
    /// Repetitions of each path conversion for the timing medians.
    #[arg(long, default_value_t = 15, value_parser = crate::args::count_in::<1, 1000>)]
    pub reps: usize,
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
    forward_kinematics(&m);
    analytic_ik(&m, &ik);
    path_conversion(&m, &ik, a.reps)
}

/// Section 1: FK and manipulability at four configurations.
fn forward_kinematics(m: &ArmModel) {
    println!("\n1. Forward kinematics (tool-plate position, manipulability sqrt(det(J J^T)))");
    let zero = Joints::zeros();
    let ready = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.45, 0.0]);
    for (name, q) in [
        ("zero", zero),
        ("home", m.home),
        ("ready", ready),
        ("bent", bent()),
    ] {
        let p = fk(m, &q).translation.vector;
        println!(
            "   {name:<6} q = [{}]  p = ({:7.4}, {:7.4}, {:7.4}) m  w = {:.5}",
            fmt_q(&q),
            p.x,
            p.y,
            p.z,
            manipulability(m, &q)
        );
    }
    println!("   (zero: straight up at l1 + l2 + l3 = 0.91 m; home is folded, near-singular)");
}

/// The configuration whose pose section 2 solves.
fn bent() -> Joints {
    Joints::from([0.3, -0.6, 1.2, 2.0, -2.0, 0.8, 1.0])
}

/// Section 2: every IK branch of one pose at its own theta3.
fn analytic_ik(m: &ArmModel, ik: &WamIk) {
    println!("\n2. Analytic IK (Appendix A.2): every branch of the 'bent' pose at theta3 = 1.2");
    let bent = bent();
    let x = fk(m, &bent);
    let sols = ik.solve(&x, bent[2], &bent);
    for s in sols.iter() {
        let xs = fk(m, s);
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
}

/// Section 3: the sample path converted by every search, timed side by side.
fn path_conversion(m: &ArmModel, ik: &WamIk, reps: usize) -> Result<()> {
    println!("\n3. Path conversion (3.2.1): 8 cm slide of the tool plate, 1 mm knots, backwards");
    let path = sample_slide_turn(m)?;
    let Some(goal) = grasp_posture(m, ik, path.goal(), &m.home, 0.01) else {
        bail!("the demo path's goal is out of reach");
    };
    let goal_q = goal.joints;
    println!(
        "   {} knots; goal configuration by the grasp-posture heuristic: [{}]",
        path.len(),
        fmt_q(&goal_q)
    );
    let opts = SearchOptions::default();
    let mut runs = Vec::new();
    for method in SearchMethod::ALL {
        let Some(run) = closest_ik_chain(ik, &path, &goal_q, method, &opts) else {
            bail!(
                "the demo path is out of reach for the {} search",
                method.name()
            );
        };
        let secs = median_s(reps, || closest_ik_chain(ik, &path, &goal_q, method, &opts));
        runs.push((method, run, secs));
    }
    print_table(ik, &path, &runs, &opts);
    println!(
        "   speed-up: median time of the exhaustive conversion over this one (same run, {reps} reps);"
    );
    println!("   max |dq| vs ex: largest Manhattan distance between its joint path and the exhaustive one;");
    println!("   max step: largest Manhattan distance between neighbouring knots (smoothness of the path);");
    println!("   farther: knots where it is farther from its reference than exhaustive search from the same reference.");
    Ok(())
}

/// The table of section 3, one row per search; `runs[0]` is the exhaustive search's.
fn print_table(
    ik: &WamIk,
    path: &CartesianPath,
    runs: &[(SearchMethod, IkChain, f64)],
    opts: &SearchOptions,
) {
    let knots = path.knots();
    let (_, ex_run, ex_secs) = &runs[0];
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
    for (method, run, secs) in runs {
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
                let ex = closest_ik(ik, &knots[k], &r, SearchMethod::Exhaustive, opts)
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
            run.ik_evaluations,
            run.ik_evaluations as f64 / (knots.len() - 1) as f64,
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
}
