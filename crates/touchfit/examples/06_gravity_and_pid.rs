//! Gravity compensation and the saturated joint PID (dissertation Eqs. 17-19, 22, 32).
//!
//! Prints the gravity model at a few configurations, then runs a guarded move of the WAM
//! towards a spring wall on the model-based test double (`ModelRobot`: the arm's own
//! rigid-body dynamics, no physics engine) and prints how the move stops, the contact
//! force and the Eq. 22 estimate of it.
//!
//! Run: `cargo run -p touchfit --example 06_gravity_and_pid`

use nalgebra::Vector3;
use touchfit::{
    control::{
        JointController, ModelRobot, PenaltyWall, PidGains, SampledTrajectory, TrajectoryFollower,
    },
    dynamics::{gravity_torques, ArmDynamics},
    kinematics::{fk_frame, jacobian_world},
    math::Joints,
    model::ArmModel,
    robot::Robot,
};

fn main() {
    let wam = ArmModel::wam();
    let dynamics = ArmDynamics::new(&wam);

    println!("Gravity model G(q) (N m), standard gravity along world -z:");
    for (name, q) in [
        ("zero (straight up)", Joints::zeros()),
        ("home", wam.home),
        (
            "reaching forward",
            Joints::from([0.0, 0.9, 0.0, 1.2, 0.0, 0.6, 0.0]),
        ),
    ] {
        let g = gravity_torques(&dynamics, &q);
        let row: Vec<String> = g.iter().map(|t| format!("{t:7.3}")).collect();
        println!("  {name:20} [{}]", row.join(" "));
    }
    println!(
        "  experiments' PID limits  [{}]",
        wam.control
            .torque_limits
            .iter()
            .map(|t| format!("{t:7.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );

    // A guarded move: 4 cm along world +x towards a wall 5 mm in front of the tool plate.
    let q0 = Joints::from([0.0, 0.6, 0.0, 1.6, 0.0, 0.5, 0.0]);
    let p0 = fk_frame(&wam, &q0).p;
    let mut q1 = q0;
    for _ in 0..50 {
        // Damped least squares onto p0 + 4 cm x.
        let jp = jacobian_world(&wam, &q1).fixed_rows::<3>(0).into_owned();
        let err = p0 + Vector3::new(0.04, 0.0, 0.0) - fk_frame(&wam, &q1).p;
        let jjt = jp * jp.transpose() + nalgebra::Matrix3::identity() * 1e-6;
        q1 += jp.transpose() * jjt.try_inverse().expect("regularised") * err;
    }
    let samples: Vec<(f64, Joints)> = (0..=200)
        .map(|k| {
            let s = f64::from(k) / 200.0;
            let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            (2.0 * s, q0 + (q1 - q0) * blend)
        })
        .collect();
    let reference = SampledTrajectory::new(&samples).expect("valid samples");

    // The test double needs the reflected rotor inertia the model file lacks, or the
    // libbarrett wrist gains chatter at 500 Hz (see PidGains::stabilising_armature).
    let period = 1.0 / wam.control.control_rate_hz;
    let armature = PidGains::from_model(&wam).stabilising_armature(period);
    let mut robot = ModelRobot::new(dynamics.with_armature(armature), q0, period, 4);
    robot.wall = Some(PenaltyWall {
        point_w: p0 + Vector3::new(0.005, 0.0, 0.0),
        normal_w: Vector3::new(-1.0, 0.0, 0.0),
        stiffness: 2.0e4,
        damping: 300.0,
        contact_point_e: Vector3::zeros(),
    });

    let mut follower = TrajectoryFollower::new(&wam, JointController::experiments(&wam));
    follower.options.hold_time = 1.0;
    let mut peak = 0.0f64;
    let mut last_estimate = None;
    let report = {
        let mut sink = |r: &touchfit::control::TickRecord| {
            if let Some(f) = r.force {
                peak = peak.max(f.force.norm());
                last_estimate = Some(f.force);
            }
        };
        follower
            .follow(&mut robot, &reference, &mut sink)
            .expect("the test double does not fail")
    };
    println!("\nGuarded move 4 cm towards a wall 5 mm away (experiments' limits, Eq. 32 at 2 cm):");
    println!(
        "  stopped: {} at t = {:.3} s after {} ticks",
        report.stop, report.stop_time, report.ticks
    );
    println!(
        "  tool plate at the stop: {:.2} mm past the wall surface",
        (fk_frame(&wam, &report.hold).p.x - (p0.x + 0.005)) * 1e3
    );
    println!("  peak estimated force (Eq. 22): {peak:.2} N");
    let truth = -robot.contact_force();
    if let Some(est) = last_estimate {
        println!(
            "  after a 1 s hold: estimate [{:.3} {:.3} {:.3}] N, wall force on arm negated [{:.3} {:.3} {:.3}] N",
            est.x, est.y, est.z, truth.x, truth.y, truth.z
        );
    }
    let _ = robot.state();
}
