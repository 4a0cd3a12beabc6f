//! Shared pieces of the end-to-end checks: tool-down poses, straight Cartesian lines turned
//! into joint knots by the analytic IK, a constant-speed joint trajectory, the Eq. 22 force
//! estimate, and a control loop that runs the library's saturated PID (Eqs. 17-19)
//! against the simulator and logs what an executor would see.
#![allow(dead_code)]

use nalgebra::{Point3, SMatrix, UnitQuaternion, Vector3, Vector6};
use touchfit::{
    control::JointController,
    kinematics::{fk, jacobian_world, WamIk},
    math::{Joints, Pose, DOF},
    model::ArmModel,
};
use touchfit_sim::{HeldPart, PartShape, SimRobot, SimTruth, SimWorld};

pub mod acceptance;

/// Tool plate at `p` with its z axis pointing straight down (world -z).
pub fn tool_down(p: Vector3<f64>) -> Pose {
    Pose::from_parts(
        p.into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// The reference posture for tool-down work in front of the WAM.
pub fn reference_posture() -> Joints {
    Joints::from([0.0, 1.1, 0.0, 2.5, -3.1, 0.5, 0.0])
}

/// Joints for `x_we` with theta3 = 0 nearest to `reference`.
pub fn ik(model: &ArmModel, x_we: &Pose, reference: &Joints) -> Joints {
    let ik = WamIk::new(model).unwrap();
    ik.solve(x_we, reference[2], reference)
        .closest_to(reference)
        .expect("the test pose is reachable")
        .0
}

/// The held part of these checks: a cylinder of radius 2 cm, 10 cm long, on the tool-plate
/// axis, its end face 10 cm past the plate.
pub const PEG_RADIUS: f64 = 0.02;
pub const PEG_LENGTH: f64 = 0.10;

pub fn peg() -> HeldPart {
    HeldPart {
        name: "peg".into(),
        shape: PartShape::Cylinder {
            radius: PEG_RADIUS,
            half_height: PEG_LENGTH / 2.0,
        },
        x_ea: Pose::translation(0.0, 0.0, PEG_LENGTH / 2.0),
        mass: 0.0,
    }
}

/// The peg's support point in world direction `d` (its farthest point along `d`) when the
/// tool plate is at `x_we`: the contact point against a face of outward normal -d, from the
/// part's geometry alone.
pub fn peg_support(x_we: &Pose, d: &Vector3<f64>) -> Vector3<f64> {
    let x_wa = x_we * peg().x_ea;
    let axis = x_wa.rotation * Vector3::z();
    let along = if axis.dot(d) >= 0.0 { 1.0 } else { -1.0 };
    let end_centre = x_wa * Point3::new(0.0, 0.0, along * PEG_LENGTH / 2.0);
    let radial = d - axis * axis.dot(d);
    let rim = if radial.norm() > 1e-12 {
        radial.normalize() * PEG_RADIUS
    } else {
        Vector3::zeros()
    };
    end_centre.coords + rim
}

/// Joint knots along the straight tool-plate line from `a` to `b` (tool down), one per
/// `step` metres, each the IK solution nearest the previous knot (theta3 held).
pub fn line_knots(
    model: &ArmModel,
    a: Vector3<f64>,
    b: Vector3<f64>,
    step: f64,
    q_start: &Joints,
) -> Vec<Joints> {
    let n = ((b - a).norm() / step).ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(n + 1);
    let mut prev = *q_start;
    for k in 0..=n {
        let p = a + (b - a) * (k as f64 / n as f64);
        let q = ik(model, &tool_down(p), &prev);
        out.push(q);
        prev = q;
    }
    out
}

/// Desired joints and velocities at time t along knots traversed in `duration` with a
/// minimum-jerk time scaling (zero velocity and acceleration at both ends, as a time-scaled
/// path would have); held at the end afterwards.
pub fn sample(knots: &[Joints], duration: f64, t: f64) -> (Joints, Joints) {
    let n = knots.len() - 1;
    if t >= duration || n == 0 {
        return (knots[n], Joints::zeros());
    }
    let tau = t.max(0.0) / duration;
    let (p, dp) = (
        tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau),
        30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration,
    );
    let s = p * n as f64;
    let k = (s.floor() as usize).min(n - 1);
    let f = s - k as f64;
    let q = knots[k] + (knots[k + 1] - knots[k]) * f;
    let qd = (knots[k + 1] - knots[k]) * (n as f64 * dp);
    (q, qd)
}

/// Eq. 22: the wrench at the tool plate (force, then moment) that best explains the PID
/// torques, `J^T F = tau_PID`, solved by least squares (SVD). This is the force the arm
/// exerts on its environment.
pub fn force_estimate(model: &ArmModel, q: &Joints, tau_pid: &Joints) -> Vector6<f64> {
    let j = jacobian_world(model, q);
    let jt: SMatrix<f64, DOF, 6> = j.transpose();
    jt.svd(true, true).solve(tau_pid, 1e-12).unwrap()
}

/// The largest force (not moment) at the tool plate that torques within +-`torque_limits`
/// can hold in equilibrium: every equilibrium wrench is F = (J^T)^+ tau with
/// |tau_i| <= torque_limits_i, and
/// |F| is convex in tau, so its maximum over the box is at one of the 2^7 vertices.
pub fn force_bound(model: &ArmModel, q: &Joints, torque_limits: &Joints) -> f64 {
    let j = jacobian_world(model, q);
    let jt: SMatrix<f64, DOF, 6> = j.transpose();
    let pinv = jt.pseudo_inverse(1e-12).unwrap();
    let mut best: f64 = 0.0;
    for mask in 0..(1u32 << DOF) {
        let tau = Joints::from_fn(|i, _| {
            if mask & (1 << i) != 0 {
                torque_limits[i]
            } else {
                -torque_limits[i]
            }
        });
        let w = pinv * tau;
        best = best.max(Vector3::new(w[0], w[1], w[2]).norm());
    }
    best
}

/// One logged control tick.
#[derive(Debug, Clone)]
pub struct Tick {
    pub time: f64,
    pub q: Joints,
    pub tau: Joints,
    pub tau_pid: Joints,
    /// Desired and sensed (FK of sensed joints) tool-plate positions.
    pub p_desired: Vector3<f64>,
    pub p_sensed: Vector3<f64>,
    pub stopped: bool,
    pub truth: SimTruth,
}

/// Runs `ticks` control ticks of the joint controller along `knots` (traversed in
/// `duration`), stopping and holding the sensed position once the Eq. 32 error exceeds
/// `stop_error` (if given).
pub fn run(
    sim: &mut SimRobot,
    controller: &mut JointController,
    knots: &[Joints],
    duration: f64,
    ticks: usize,
    stop_error: Option<f64>,
) -> Vec<Tick> {
    let model = sim.model().clone();
    run_world(sim, &model, controller, knots, duration, ticks, stop_error)
}

/// [`run`] on any engine's world, `model` being the controller's (nominal) arm model.
pub fn run_world(
    sim: &mut dyn SimWorld,
    model: &ArmModel,
    controller: &mut JointController,
    knots: &[Joints],
    duration: f64,
    ticks: usize,
    stop_error: Option<f64>,
) -> Vec<Tick> {
    let model = model.clone();
    let dt = sim.period();
    let mut log = Vec::with_capacity(ticks);
    let mut state = sim.state();
    let mut hold: Option<Joints> = None;
    for _ in 0..ticks {
        let (qd_des, qdd_des) = match hold {
            Some(q) => (q, Joints::zeros()),
            None => sample(knots, duration, state.time),
        };
        let p_desired = fk(&model, &qd_des).translation.vector;
        let p_sensed = fk(&model, &state.q).translation.vector;
        if hold.is_none() {
            if let Some(e) = stop_error {
                // Eq. 32: stop, and hold where the arm is.
                if (p_desired - p_sensed).norm() > e {
                    hold = Some(state.q);
                }
            }
        }
        let (q_cmd, qd_cmd) = match hold {
            Some(q) => (q, Joints::zeros()),
            None => (qd_des, qdd_des),
        };
        let cmd = controller.update(dt, &q_cmd, &qd_cmd, &state.q, &state.qd);
        let q_now = state.q;
        state = sim.apply_torques(&cmd.total).unwrap();
        log.push(Tick {
            time: state.time,
            q: q_now,
            tau: cmd.total,
            tau_pid: cmd.pid,
            p_desired,
            p_sensed,
            stopped: hold.is_some(),
            truth: sim.truth(),
        });
    }
    log
}
