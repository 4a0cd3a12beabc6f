//! Convert a compliant path to a joint trajectory (dissertation 3.2):
//! an 8 cm slide of the held part, converted backwards from the goal, timed, splined and
//! sampled at the WAM's 500 Hz control rate.
//!
//! Run: `cargo run -p touchfit --example 04_convert_path`

use nalgebra::Vector3;
use touchfit::{
    kinematics::{fk, WamIk},
    math::Joints,
    model::ArmModel,
    path::{
        convert_path, time_knots, CartesianPath, ConvertOptions, Goal, JointSpline, SpeedLimits,
        StepLimits,
    },
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let wam = ArmModel::wam();
    let ik = WamIk::new(&wam)?;

    // Tool plate over a table in front of the robot, sliding 8 cm along world y in steps of
    // at most 5 mm / 0.02 rad (StepLimits::default()).
    let start = fk(&wam, &Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]));
    let path = CartesianPath::straight(
        &start,
        &Vector3::new(0.0, 0.08, 0.0),
        &StepLimits::default(),
    )?;

    // 3.2.1: the goal configuration by the grasp-posture heuristic, then every earlier knot
    // by closest-IK search; 3.2.2: each joint-space segment checked by Eqs. 26-29.
    let goal = Goal::GraspPosture(wam.clamp_to_limits(&wam.home));
    let conv = convert_path(&wam, &ik, &path, &goal, &ConvertOptions::default())?;
    match conv.singularity {
        None => println!("{} knots converted, no singularity", conv.joints.len()),
        Some(s) => println!(
            "stopped at knots {:?} ({}): valid tail from knot {}",
            s.between, s.reason, conv.valid_from
        ),
    }

    // 3.2.3: 2 cm/s, 0.2 rad/s at the plate, 0.5 rad/s per joint (Eqs. 30-31).
    let limits = SpeedLimits::new(0.02, 0.2, 0.5)?;
    let timing = time_knots(&path.knots()[conv.valid_from..], &conv.joints, &limits)?;
    println!(
        "Eq. 31: c = {:.3} (the joints are slow enough when c <= 1)",
        timing.c
    );

    // Monotone cubic spline through the joint knots, slowed where a joint or the plate
    // would exceed its limit between knots.
    let spline = JointSpline::fit_with_cartesian(&timing.knots, &wam, &limits)?;
    let samples = spline.sample(wam.control.control_rate_hz)?;
    println!(
        "{:.2} s, {} samples at {} Hz, peak joint speed {:.4} rad/s",
        spline.duration(),
        samples.len(),
        wam.control.control_rate_hz,
        spline.max_speed().max()
    );
    // The end-effector follows the slide: FK of the middle sample is on the line.
    let mid = fk(&wam, &samples[samples.len() / 2].q);
    let off = mid.translation.vector - start.translation.vector;
    println!(
        "middle sample: {:.1} mm along y, {:.3} mm off the line",
        off.y * 1e3,
        (off.x.powi(2) + off.z.powi(2)).sqrt() * 1e3
    );
    Ok(())
}
