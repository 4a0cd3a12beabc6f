//! `touchfit kinematics-demo`: the kinematics demonstration.
//!
//! It shows forward kinematics at a few configurations, every IK branch of one pose, and the
//! dissertation's path conversion (3.2.1): the library's sample path (a densely sampled slide
//! of the tool plate, [`sample_slide_turn`]) converted knot by knot backwards from the goal,
//! each knot's closest IK solution to the next knot's ([`closest_ik_chain`]), by every
//! closest-IK search, with evaluations, times and differences.

use anyhow::{bail, Result};
use clap::Args;
use serde::Serialize;
use std::time::Instant;
use touchfit::kinematics::{
    closest_ik, fk, grasp_posture, manipulability, SearchMethod, SearchOptions, WamIk,
};
use touchfit::math::{manhattan, Joints};
use touchfit::model::ArmModel;
use touchfit::path::{closest_ik_chain, sample_slide_turn, CartesianPath, IkChain};

/// Arguments of `touchfit kinematics-demo`.
#[derive(Debug, Args)]
pub struct KinematicsDemoArgs {
    /// Repetitions of each path conversion for the timing medians.
    #[arg(long, default_value_t = 15, value_parser = crate::args::count_in::<1, 1000>)]
    pub reps: usize,
    /// Print the three sections as JSON: {"model", "fk": [{"name", "joints", "position_m",
    /// "manipulability"}], "ik": {"theta3", "joints", "branches": [{"joints",
    /// "pose_error", "is_input"}]}, "path": {"knots", "goal_joints", "reps", "searches":
    /// [{"search", "ik_evaluations", "per_knot", "time_ms", "speed_up", "max_dq_vs_exhaustive",
    /// "max_step", "farther", "fallbacks"}]}}.
    #[arg(long)]
    pub json: bool,
}

/// Section 1's row: FK and manipulability at one configuration.
#[derive(Debug, Serialize)]
struct FkRow {
    name: &'static str,
    joints: Vec<f64>,
    position_m: [f64; 3],
    manipulability: f64,
}

/// Section 2: every IK branch of one pose.
#[derive(Debug, Serialize)]
struct IkSection {
    theta3: f64,
    joints: Vec<f64>,
    branches: Vec<IkBranch>,
}

/// One IK branch.
#[derive(Debug, Serialize)]
struct IkBranch {
    joints: Vec<f64>,
    /// Position error (m) plus rotation angle (rad) of FK(branch) against the pose.
    pose_error: f64,
    /// The branch is the configuration the pose came from.
    is_input: bool,
}

/// Section 3: the sample path converted by every search.
#[derive(Debug, Serialize)]
struct PathSection {
    knots: usize,
    goal_joints: Vec<f64>,
    reps: usize,
    searches: Vec<SearchRow>,
}

/// One search's row of section 3.
#[derive(Debug, Serialize)]
struct SearchRow {
    search: &'static str,
    ik_evaluations: usize,
    per_knot: f64,
    time_ms: f64,
    speed_up: f64,
    max_dq_vs_exhaustive: f64,
    max_step: f64,
    farther: usize,
    fallbacks: usize,
}

/// Everything the demo shows.
#[derive(Debug, Serialize)]
struct Demo {
    model: String,
    fk: Vec<FkRow>,
    ik: IkSection,
    path: PathSection,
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

fn fmt_q(q: &[f64]) -> String {
    q.iter()
        .map(|v| format!("{v:7.4}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs the demo.
pub fn run(a: &KinematicsDemoArgs) -> Result<()> {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m)?;
    let demo = Demo {
        model: m.name.clone(),
        fk: forward_kinematics(&m),
        ik: analytic_ik(&m, &ik),
        path: path_conversion(&m, &ik, a.reps)?,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&demo)?);
    } else {
        print_demo(&demo);
    }
    Ok(())
}

/// Section 1: FK and manipulability at four configurations.
fn forward_kinematics(m: &ArmModel) -> Vec<FkRow> {
    let ready = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.45, 0.0]);
    [
        ("zero", Joints::zeros()),
        ("home", m.home),
        ("ready", ready),
        ("bent", bent()),
    ]
    .into_iter()
    .map(|(name, q)| {
        let p = fk(m, &q).translation.vector;
        FkRow {
            name,
            joints: q.as_slice().to_vec(),
            position_m: [p.x, p.y, p.z],
            manipulability: manipulability(m, &q),
        }
    })
    .collect()
}

/// The configuration whose pose section 2 solves.
fn bent() -> Joints {
    Joints::from([0.3, -0.6, 1.2, 2.0, -2.0, 0.8, 1.0])
}

/// Section 2: every IK branch of one pose at its own theta3.
fn analytic_ik(m: &ArmModel, ik: &WamIk) -> IkSection {
    let bent = bent();
    let x = fk(m, &bent);
    let branches = ik
        .solve(&x, bent[2], &bent)
        .iter()
        .map(|s| {
            let xs = fk(m, s);
            IkBranch {
                joints: s.as_slice().to_vec(),
                pose_error: (xs.translation.vector - x.translation.vector).norm()
                    + xs.rotation.angle_to(&x.rotation),
                is_input: manhattan(s, &bent) < 1e-9,
            }
        })
        .collect();
    IkSection {
        theta3: bent[2],
        joints: bent.as_slice().to_vec(),
        branches,
    }
}

/// Section 3: the sample path converted by every search, timed side by side.
fn path_conversion(m: &ArmModel, ik: &WamIk, reps: usize) -> Result<PathSection> {
    let path = sample_slide_turn(m)?;
    let Some(goal) = grasp_posture(m, ik, path.goal(), &m.home, 0.01) else {
        bail!("the demo path's goal is out of reach");
    };
    let goal_q = goal.joints;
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
    Ok(PathSection {
        knots: path.len(),
        goal_joints: goal_q.as_slice().to_vec(),
        reps,
        searches: search_rows(ik, &path, &runs, &opts),
    })
}

/// The rows of section 3, one per search; `runs[0]` is the exhaustive search's.
fn search_rows(
    ik: &WamIk,
    path: &CartesianPath,
    runs: &[(SearchMethod, IkChain, f64)],
    opts: &SearchOptions,
) -> Vec<SearchRow> {
    let knots = path.knots();
    let (_, ex_run, ex_secs) = &runs[0];
    runs.iter()
        .map(|(method, run, secs)| {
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
            SearchRow {
                search: method.name(),
                ik_evaluations: run.ik_evaluations,
                per_knot: run.ik_evaluations as f64 / (knots.len() - 1) as f64,
                time_ms: secs * 1e3,
                speed_up: ex_secs / secs,
                max_dq_vs_exhaustive: max_diff,
                max_step,
                farther,
                fallbacks: run.fallbacks,
            }
        })
        .collect()
}

/// The text report of the three sections.
fn print_demo(d: &Demo) {
    println!("touchfit kinematics demo: {}", d.model);
    println!("\n1. Forward kinematics (tool-plate position, manipulability sqrt(det(J J^T)))");
    for r in &d.fk {
        let p = r.position_m;
        println!(
            "   {:<6} q = [{}]  p = ({:7.4}, {:7.4}, {:7.4}) m  w = {:.5}",
            r.name,
            fmt_q(&r.joints),
            p[0],
            p[1],
            p[2],
            r.manipulability
        );
    }
    println!("   (zero: straight up at l1 + l2 + l3 = 0.91 m; home is folded, near-singular)");
    println!("\n2. Analytic IK (Appendix A.2): every branch of the 'bent' pose at theta3 = 1.2");
    for b in &d.ik.branches {
        let mark = if b.is_input { "  <- q" } else { "" };
        println!(
            "   [{}]  pose error {:.1e}{mark}",
            fmt_q(&b.joints),
            b.pose_error
        );
    }
    println!(
        "   {} branch(es) inside the joint limits",
        d.ik.branches.len()
    );
    let p = &d.path;
    println!("\n3. Path conversion (3.2.1): 8 cm slide of the tool plate, 1 mm knots, backwards");
    println!(
        "   {} knots; goal configuration by the grasp-posture heuristic: [{}]",
        p.knots,
        fmt_q(&p.goal_joints)
    );
    print_table(p);
    println!(
        "   speed-up: median time of the exhaustive conversion over this one (same run, {} reps);",
        p.reps
    );
    println!("   max |dq| vs ex: largest Manhattan distance between its joint path and the exhaustive one;");
    println!("   max step: largest Manhattan distance between neighbouring knots (smoothness of the path);");
    println!("   farther: knots where it is farther from its reference than exhaustive search from the same reference.");
}

/// The table of section 3.
fn print_table(p: &PathSection) {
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
    for r in &p.searches {
        println!(
            "   {:<13} {:>11} {:>9.2} {:>10.3} {:>8.1}x {:>14.3} {:>9.4} {:>5}/{}{}",
            r.search,
            r.ik_evaluations,
            r.per_knot,
            r.time_ms,
            r.speed_up,
            r.max_dq_vs_exhaustive,
            r.max_step,
            r.farther,
            p.knots - 1,
            if r.fallbacks > 0 {
                format!("  ({} fallbacks)", r.fallbacks)
            } else {
                String::new()
            }
        );
    }
}
