//! Choosing the goal configuration of a path when no reference exists (3.2.1): the
//! grasp-posture heuristic (push the links away from the held part, behind the tool plate
//! along its z axis) and, as the alternative criterion, maximum manipulability.
//!
//! `cargo run -p touchfit --example 03_grasp_posture`

use touchfit::{
    kinematics::{
        fk, grasp_posture, grasp_posture_score, link_frames, manipulability, max_manipulability,
        WamIk,
    },
    math::Joints,
    model::ArmModel,
};

fn main() {
    let wam = ArmModel::wam();
    let ik = WamIk::new(&wam).expect("the WAM has the structure the analytic IK needs");

    // A goal pose: the tool plate pointing down over a table in front of the robot.
    let x_goal = fk(&wam, &Joints::from([0.0, 1.0, 0.0, 1.8, 0.0, 0.35, 0.0]));

    // Both criteria search the whole theta3 grid (an exhaustive search: no initial estimate).
    let g = grasp_posture(&wam, &ik, &x_goal, &wam.home, 0.01).expect("reachable");
    let w = max_manipulability(&wam, &ik, &x_goal, &wam.home, 0.01).expect("reachable");
    for (name, s) in [("grasp posture", g), ("max manipulability", w)] {
        let frames = link_frames(&wam, &s.joints);
        let plate = &frames[6];
        // How far the elbow (frame 4) sits behind the plate along the plate's z axis.
        let elbow_behind = (plate.p - frames[3].p).dot(&plate.r.column(2));
        println!(
            "{name:<19} theta3 {:6.3}  score {:.3}  elbow {:.3} m behind the plate  \
             manipulability {:.4}  ({} IK evaluations)",
            s.theta3,
            grasp_posture_score(&wam, &s.joints),
            elbow_behind,
            manipulability(&wam, &s.joints),
            s.evaluations
        );
    }
}
