//! Forward kinematics of the WAM (Eq. 14, Appendix A.1): the tool-plate pose, every link
//! frame, the geometric Jacobian and the manipulability measure.
//!
//! `cargo run -p touchfit --example 01_forward_kinematics`

use touchfit::{
    kinematics::{fk, jacobian_world, link_frames, manipulability},
    math::Joints,
    model::ArmModel,
};

fn main() {
    // The model is data: the DH table, limits, home and inertias of crates/touchfit/data/wam7.toml.
    let wam = ArmModel::wam();

    // All joints at zero: the arm points straight up, the tool plate at l1 + l2 + l3 = 0.91 m.
    let zero = Joints::zeros();
    let x_we = fk(&wam, &zero);
    println!(
        "zero configuration: tool plate at {:?} m",
        x_we.translation.vector.as_slice()
    );

    // A working configuration: the origin of every link frame (DH frames 1..7, in the world
    // frame at the shoulder).
    let q = Joints::from([0.3, 0.8, -0.2, 1.6, 0.1, 0.6, 0.0]);
    for (i, f) in link_frames(&wam, &q).iter().enumerate() {
        println!(
            "frame {}: origin ({:7.4}, {:7.4}, {:7.4}) m",
            i + 1,
            f.p.x,
            f.p.y,
            f.p.z
        );
    }

    // The 6x7 geometric Jacobian (rows: linear velocity, then angular; world frame, at the
    // tool-plate origin). Its null space is the self-motion of the elbow that theta3 spans.
    let j = jacobian_world(&wam, &q);
    println!("Jacobian (world frame):{j:.3}");
    println!(
        "manipulability sqrt(det(J J^T)) = {:.5} here, {:.5} stretched out (singular)",
        manipulability(&wam, &q),
        manipulability(&wam, &zero)
    );
}
