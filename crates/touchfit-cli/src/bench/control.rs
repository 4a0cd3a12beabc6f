//! Control figures: the gravity model, the mass matrix, Eq. 22, one controller tick and one
//! follower tick on the model-based test double, measured side by side.

use super::{median_ns, BenchRow};
use touchfit::{
    control::{
        estimate_force, JointController, ModelRobot, PidGains, SampledTrajectory,
        TrajectoryFollower,
    },
    dynamics::{
        forward_dynamics, gravity_torques, gravity_torques_at, inverse_dynamics, mass_matrix, rnea,
        ArmDynamics,
    },
    kinematics::dh_chain_frames,
    math::Joints,
    model::ArmModel,
    robot::{Robot, RobotError, RobotState},
};

/// The configuration every control figure is measured at.
const Q: [f64; 7] = [0.3, 0.6, -0.4, 1.6, 0.2, 0.7, -0.1];

/// Measures the control figures.
pub fn run(quick: bool) -> Vec<BenchRow> {
    let m = ArmModel::wam();
    let d = ArmDynamics::new(&m);
    let mut rows = model_rows(&m, &d, quick);
    rows.extend(follower_rows(&m, &d, quick));
    rows
}

/// The dynamics, Eq. 22 and one controller tick, each alone.
fn model_rows(m: &ArmModel, d: &ArmDynamics, quick: bool) -> Vec<BenchRow> {
    let reps = if quick { 200 } else { 20_000 };
    let q = Joints::from(Q);
    let qd = Joints::from([0.1, -0.2, 0.3, 0.1, -0.5, 0.2, 0.4]);
    let tau = Joints::from([1.0, 5.0, -0.5, 2.0, 0.1, -0.2, 0.05]);
    let gravity_ns = median_ns(reps, || gravity_torques(d, &q));
    let z = Joints::zeros();
    let gravity_rnea_ns = median_ns(reps, || {
        rnea(d, &dh_chain_frames(&d.dh, &q), &z, &z, &d.gravity)
    });
    let frames = dh_chain_frames(&d.dh, &q);
    let gravity_shared_ns = median_ns(reps, || gravity_torques_at(d, &frames));
    let id_ns = median_ns(reps, || inverse_dynamics(d, &q, &qd, &tau));
    let mass_ns = median_ns(reps, || mass_matrix(d, &q));
    let fd_ns = median_ns(reps, || forward_dynamics(d, &q, &qd, &tau));
    let force_ns = median_ns(reps, || estimate_force(m, &q, &tau));
    let mut ctl = JointController::experiments(m);
    let tick_ns = median_ns(reps, || ctl.update(0.002, &q, &qd, &q, &Joints::zeros()));
    let note = |what: &str| format!("median of {reps}; {what}");
    vec![
        BenchRow::new(
            "control",
            "gravity torques G(q) (RNEA)",
            gravity_ns,
            "ns",
            note("the DH loop and the statics pass (`gravity_torques`); one RNEA pass until 2026-12-24, the row's name"),
        ),
        BenchRow::new(
            "control",
            "gravity torques G(q), full RNEA at rest",
            gravity_rnea_ns,
            "ns",
            note("the DH loop and one RNEA pass with zero velocity and acceleration, side by side with the row above"),
        ),
        BenchRow::new(
            "control",
            "gravity torques G(q) on the follower's frames",
            gravity_shared_ns,
            "ns",
            note("the statics pass alone (`gravity_torques_at`), the DH loop's frames given, as the follower's tick has them"),
        ),
        BenchRow::new(
            "control",
            "inverse dynamics M qdd + C qd + G",
            id_ns,
            "ns",
            note("1 RNEA pass"),
        ),
        BenchRow::new(
            "control",
            "mass matrix M(q)",
            mass_ns,
            "ns",
            note("7 RNEA columns"),
        ),
        BenchRow::new(
            "control",
            "forward dynamics (M, bias, Cholesky)",
            fd_ns,
            "ns",
            note("8 RNEA passes"),
        ),
        BenchRow::new(
            "control",
            "mass matrix / gravity",
            mass_ns / gravity_ns,
            "ratio",
            "side by side",
        ),
        BenchRow::new(
            "control",
            "force estimate Eq. 22 (Jacobian + QR)",
            force_ns,
            "ns",
            note("the DH loop, the Jacobian, a 7x6 QR and Q^T tau by its reflections"),
        ),
        BenchRow::new(
            "control",
            "controller tick Eq. 17 (PID + G_hat)",
            tick_ns,
            "ns",
            note("no robot"),
        ),
    ]
}

/// A robot that only advances time (the plant costs nothing): what the control loop adds to
/// any simulator's step.
struct Still {
    t: u64,
    q: Joints,
}

impl Robot for Still {
    fn period(&self) -> f64 {
        0.002
    }
    fn state(&self) -> RobotState {
        RobotState {
            time: self.t as f64 * 0.002,
            q: self.q,
            qd: Joints::zeros(),
        }
    }
    fn apply_torques(&mut self, _: &Joints) -> Result<RobotState, RobotError> {
        self.t += 1;
        Ok(self.state())
    }
}

/// Whole follower runs holding `Q` for 1 s at 500 Hz: on the model-based test double, and on
/// [`Still`].
fn follower_rows(m: &ArmModel, d: &ArmDynamics, quick: bool) -> Vec<BenchRow> {
    let q = Joints::from(Q);
    // A whole follower run on the test double: 1 s hold of q at 500 Hz, 4 substeps.
    let period = 0.002;
    let armature = PidGains::from_model(m).stabilising_armature(period);
    let reference = SampledTrajectory::new(&[(0.0, q), (1.0, q)]).expect("valid");
    let runs = if quick { 3 } else { 21 };
    let mut ticks = 0usize;
    let run_ns = median_ns(runs, || {
        let mut robot = ModelRobot::new(d.with_armature(armature), q, period, 4);
        let mut f = TrajectoryFollower::new(m, JointController::experiments(m));
        f.options.settle_time = 0.0;
        let r = f
            .follow(&mut robot, &reference, &mut |_| {})
            .expect("the test double does not fail");
        ticks = r.ticks;
        r.ticks
    });
    let per_tick = run_ns / ticks as f64;

    // The follower alone, on a robot that only advances time.
    let mut still_ticks = 0usize;
    let still_ns = median_ns(runs, || {
        let mut robot = Still { t: 0, q };
        let mut f = TrajectoryFollower::new(m, JointController::experiments(m));
        f.options.settle_time = 0.0;
        let r = f
            .follow(&mut robot, &reference, &mut |_| {})
            .expect("never fails");
        still_ticks = r.ticks;
        r.ticks
    });
    let follower_only = still_ns / still_ticks as f64;
    vec![
        BenchRow::new(
            "control",
            "follower tick, control only (no plant)",
            follower_only,
            "ns",
            format!("median of {runs} runs; FK x2, Eq. 17, Eq. 22, Eq. 32"),
        ),
        BenchRow::new(
            "control",
            "follower tick on ModelRobot (4 substeps)",
            per_tick,
            "ns",
            format!("median of {runs} runs of {ticks} ticks; FK x2, Eq. 22, test double"),
        ),
        BenchRow::new(
            "control",
            "follower + test double real-time factor",
            2.0e6 / per_tick,
            "x",
            "simulated seconds per wall second at 500 Hz",
        ),
    ]
}
