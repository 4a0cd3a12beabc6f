//! Compliant slide (issue 8): a move planned to penetrate a face by 1 cm slides along it,
//! keeping contact over 8 cm; the contact point computed from the *sensed* joints (FK, then
//! x_ea and the held part's geometry) lies on the true face within 0.5 mm throughout.

mod common;

use common::*;
use nalgebra::Vector3;
use touchfit::{control::JointController, kinematics::fk, math::Pose};
use touchfit_sim::{FixedPart, PartShape, Scene, SimRobot};

const FACE_Z: f64 = -0.25;

#[test]
fn slides_along_a_face_keeping_contact() {
    let model = touchfit::model::ArmModel::wam();
    // Tip 1 mm above the face at y = -6 cm; down to 1 cm below the face; then 12 cm along y.
    let a = Vector3::new(0.4, -0.06, FACE_Z + 0.001 + PEG_LENGTH);
    let b = Vector3::new(0.4, -0.06, FACE_Z - 0.01 + PEG_LENGTH);
    let c = Vector3::new(0.4, 0.06, FACE_Z - 0.01 + PEG_LENGTH);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let mut knots = line_knots(&model, a, b, 0.001, &q0);
    let last = *knots.last().unwrap();
    knots.extend(line_knots(&model, b, c, 0.001, &last).into_iter().skip(1));
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    });
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let log = run(&mut sim, &mut ctl, &knots, 2.0, 1050, None);

    // The longest stretch of consecutive ticks in contact, and the slide length within it.
    let mut best = (0usize, 0usize);
    let mut start = None;
    for (k, t) in log.iter().enumerate() {
        let touching = t.truth.held_contacts_with(0).next().is_some();
        match (touching, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if k - s > best.1 - best.0 {
                    best = (s, k);
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        if log.len() - s > best.1 - best.0 {
            best = (s, log.len());
        }
    }
    let (s, e) = best;
    let slide = log[e - 1].truth.x_we.translation.y - log[s].truth.x_we.translation.y;
    let mut worst: f64 = 0.0;
    for t in &log[s..e] {
        // Contact point from sensed joints and the nominal face normal only.
        let x_we = fk(&model, &t.q);
        let p = peg_support(&x_we, &-Vector3::z());
        worst = worst.max((p.z - FACE_Z).abs());
        // The simulator's own contact points lie on the face too, with upward normals.
        for c in t.truth.held_contacts_with(0) {
            assert!(
                (c.point_w.z - FACE_Z).abs() < 1e-4,
                "truth point {:?}",
                c.point_w
            );
            assert!(c.normal_w.z > 0.99, "truth normal {:?}", c.normal_w);
        }
    }
    // Coulomb friction while sliding: the block's force on the peg opposes the motion (+y)
    // and is mu = 0.3 times the normal force.
    let mut ratios = Vec::new();
    for w in log[s..e].windows(2) {
        let v = (w[1].truth.x_we.translation.y - w[0].truth.x_we.translation.y) / 0.002;
        if v > 0.02 {
            let f = w[1].truth.held_force_from(0);
            assert!(f.y < 0.0, "friction does not oppose sliding: {f:?}");
            ratios.push(-f.y / f.z);
        }
    }
    ratios.sort_by(f64::total_cmp);
    let mu = ratios[ratios.len() / 2];
    println!(
        "sliding friction ratio (median over {} ticks): {mu:.3}",
        ratios.len()
    );
    assert!((mu - scene.friction).abs() < 0.03, "{mu}");
    let tilt = log[s..e]
        .iter()
        .map(|t| (t.truth.x_we.rotation * Vector3::z()).angle(&-Vector3::z()))
        .fold(0.0, f64::max);
    println!(
        "slide: contact kept over {:.1} mm ({} ticks); worst sensed contact point off the face \
         {:.3} mm; worst peg tilt {:.2} deg",
        slide * 1e3,
        e - s,
        worst * 1e3,
        tilt.to_degrees()
    );
    assert!(slide > 0.08, "contact kept over only {slide} m");
    assert!(worst < 5e-4, "sensed contact point {worst} m off the face");
    assert!(log.iter().all(|t| !t.truth.links_in_contact()));
}
