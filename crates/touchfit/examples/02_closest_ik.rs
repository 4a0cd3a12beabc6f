//! Inverse kinematics with theta3 free (Appendix A.2) and the closest-IK searches over
//! theta3 (2.3.1, 3.2.1): all branches for one theta3, then the solution closest to a
//! reference by the exhaustive search (Fig. 3), the dissertation's local search (Fig. 6) and
//! touchfit's fast local and refined searches, with the IK evaluations each used.
//!
//! `cargo run -p touchfit --example 02_closest_ik`

use nalgebra::{Translation3, Vector3};
use touchfit::{
    kinematics::{closest_ik, fk, SearchMethod, SearchOptions, WamIk},
    math::Joints,
    model::ArmModel,
};

fn main() {
    let wam = ArmModel::wam();
    let ik = WamIk::new(&wam).expect("the WAM has the structure the analytic IK needs");

    // Up to 8 branches (2 elbow roots x 2 shoulder x 2 wrist) for a given theta3; those
    // inside the joint limits are returned.
    let q = Joints::from([0.3, 0.8, -0.2, 1.6, 0.1, 0.6, 0.0]);
    let x_we = fk(&wam, &q);
    let branches = ik.solve(&x_we, q[2], &q);
    println!("{} branch(es) at theta3 = {}:", branches.len(), q[2]);
    for s in branches.iter() {
        println!("  {:?}", s.as_slice());
    }

    // The next knot of a path, 1 mm further along x: its closest solution to q.
    let next = Translation3::from(Vector3::new(0.001, 0.0, 0.0)) * x_we;
    let opts = SearchOptions::default(); // 0.01 rad grid, as in the dissertation
    for method in SearchMethod::ALL {
        let s = closest_ik(&ik, &next, &q, method, &opts).expect("reachable");
        println!(
            "{:<13} theta3 {:8.5}  Manhattan distance to q {:.6} rad  ({} IK evaluations)",
            method.name(),
            s.theta3,
            s.manhattan,
            s.evaluations
        );
    }
}
