//! `touchfit ik`: joint configurations for a tool-plate pose (Appendix A.2, 2.3.1, 3.2.1).

use crate::args::{load_model, parse_joints, parse_numbers};
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use touchfit::{
    kinematics::{closest_ik, SearchMethod, SearchOptions, WamIk},
    math::{pose_from_row_major, Joints, Pose},
};

/// The closest-IK search, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SearchArg {
    /// Every theta3 on the grid (Fig. 3).
    Exhaustive,
    /// Fast local search on the grid around the reference's theta3.
    Local,
    /// Local search, then refinement of theta3 between grid points.
    Refined,
    /// Fig. 6 as printed.
    LocalFig6,
    /// Fig. 6 then Fig. 8 as printed.
    RefinedFig8,
}

impl From<SearchArg> for SearchMethod {
    fn from(s: SearchArg) -> Self {
        match s {
            SearchArg::Exhaustive => SearchMethod::Exhaustive,
            SearchArg::Local => SearchMethod::Local,
            SearchArg::Refined => SearchMethod::Refined,
            SearchArg::LocalFig6 => SearchMethod::LocalFig6,
            SearchArg::RefinedFig8 => SearchMethod::RefinedFig8,
        }
    }
}

/// Arguments of `touchfit ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
    /// Tool-plate pose x_we: 16 numbers of the 4x4 homogeneous matrix, row-major.
    #[arg(long, allow_hyphen_values = true)]
    pub pose: String,
    /// Fix joint 3 (rad) and print every valid branch instead of searching.
    #[arg(long, allow_hyphen_values = true)]
    pub theta3: Option<String>,
    /// Reference configuration q1..q7 (rad): the search returns the solution closest to it
    /// in Manhattan distance. The model's home by default.
    #[arg(long, allow_hyphen_values = true)]
    pub reference: Option<String>,
    /// Search over theta3.
    #[arg(long, value_enum, default_value = "exhaustive")]
    pub search: SearchArg,
    /// Grid step over theta3 (rad).
    #[arg(long, default_value_t = 0.01, value_parser = crate::args::theta3_step)]
    pub step: f64,
    /// Arm model file (TOML); the WAM by default.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Print JSON: with --theta3 {"solutions": [[7 angles], ...]}, otherwise
    /// {"joints": [...], "theta3": t, "manhattan": d, "evaluations": n}.
    #[arg(long)]
    pub json: bool,
}

fn fmt_joints(q: &Joints) -> String {
    q.iter()
        .map(|v| format!("{v:.6}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Runs the command.
pub fn run(a: &IkArgs) -> Result<()> {
    let model = load_model(a.model.as_ref())?;
    let ik = WamIk::new(&model)?;
    let nums = parse_numbers(&a.pose, 16, "--pose")?;
    let x_we = pose_from_row_major(&nums, 1e-6).context("--pose")?;
    let reference = match &a.reference {
        Some(t) => parse_joints(t, "--reference")?,
        None => model.home,
    };
    match &a.theta3 {
        Some(t) => branches(a, &ik, &x_we, t, &reference),
        None => closest(a, &ik, &x_we, &reference),
    }
}

/// With `--theta3`: every valid branch at that theta3.
fn branches(a: &IkArgs, ik: &WamIk, x_we: &Pose, theta3: &str, reference: &Joints) -> Result<()> {
    let (lo, hi) = ik.theta3_range();
    let t3 = parse_numbers(theta3, 1, "--theta3")?[0];
    if !(lo..=hi).contains(&t3) {
        bail!("--theta3 {t3} is outside joint 3's range [{lo}, {hi}]");
    }
    let sols = ik.solve(x_we, t3, reference);
    if sols.is_empty() {
        bail!(
            "no IK solution for this pose with theta3 = {t3} (out of reach or every \
             branch outside the joint limits)"
        );
    }
    let list: Vec<Vec<f64>> = sols.iter().map(|q| q.iter().copied().collect()).collect();
    if a.json {
        println!("{}", serde_json::json!({ "solutions": list }));
    } else {
        println!("{} IK branch(es) with theta3 = {t3}:", sols.len());
        for q in sols.iter() {
            println!("  [{}]", fmt_joints(q));
        }
    }
    Ok(())
}

/// Without `--theta3`: the closest solution to the reference by the chosen search.
fn closest(a: &IkArgs, ik: &WamIk, x_we: &Pose, reference: &Joints) -> Result<()> {
    let (lo, hi) = ik.theta3_range();
    if !(a.step.is_finite() && a.step > 0.0 && a.step <= hi - lo) {
        bail!(
            "--step must be a positive number of radians up to {}",
            hi - lo
        );
    }
    let opts = SearchOptions {
        step: a.step,
        ..SearchOptions::default()
    };
    let method: SearchMethod = a.search.into();
    let mut sol = closest_ik(ik, x_we, reference, method, &opts);
    if sol.is_none() && method != SearchMethod::Exhaustive {
        // A local search finds nothing when no solution lies near the reference's theta3;
        // fall back to the exhaustive search, as the path conversion does.
        sol = closest_ik(ik, x_we, reference, SearchMethod::Exhaustive, &opts);
        if sol.is_some() {
            eprintln!(
                "note: the {} search found nothing near the reference's theta3; the answer \
                 (and its evaluation count) is the exhaustive search's",
                method.name()
            );
        }
    }
    let Some(s) = sol else {
        bail!(
            "no IK solution for this pose at any theta3 on the {} rad grid (out of reach or \
             outside the joint limits)",
            opts.step
        );
    };
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "joints": s.joints.iter().copied().collect::<Vec<f64>>(),
                "theta3": s.theta3,
                "manhattan": s.manhattan,
                "evaluations": s.evaluations,
            })
        );
    } else {
        println!("closest IK solution ({} search):", method.name());
        println!("  joints    [{}]", fmt_joints(&s.joints));
        println!("  theta3    {:.6}", s.theta3);
        println!("  manhattan {:.6} rad from the reference", s.manhattan);
        println!("  evaluations {} analytic IK calls", s.evaluations);
    }
    Ok(())
}
