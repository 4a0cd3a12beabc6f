//! Free space by the arm's own chain dynamics (`FreeSpaceDynamics::Chain`, the lab's engine
//! `rapier-chain`):
//! while no arm shape is near an obstacle the chain steps the arm in place of rapier's
//! multibody. It must be the same arm: its 2 ms steps come no farther from the same world
//! stepped 16 times finer than rapier's own 2 ms steps, on the ideal and realistic plants
//! (friction and all), and rapier takes over before any contact.

mod common;

use common::acceptance::{free_space_setup, scene_and_path, FACE_Z};
use common::*;
use touchfit::{control::JointController, kinematics::fk, math::Joints, robot::Robot};
use touchfit_sim::{FreeSpaceDynamics, PlantProfile, Scene, SimRobot};

/// Tool-plate positions and true joints, tick by tick.
type Path = Vec<(nalgebra::Vector3<f64>, Joints)>;

/// The tool-plate positions and joints of the free-space tracking move (15 cm in 1.5 s),
/// and the robot's step counts.
fn track(scene: &Scene) -> (Path, (u64, u64)) {
    let (_, knots) = free_space_setup();
    let mut sim = SimRobot::new(scene).unwrap();
    let mut ctl = JointController::libbarrett(sim.model());
    let log = run(&mut sim, &mut ctl, &knots, 1.5, 800, None);
    let path = log
        .iter()
        .map(|t| (t.truth.x_we.translation.vector, t.truth.q))
        .collect();
    (path, sim.steps_by_chain_and_rapier())
}

fn worst_gap(a: &Path, b: &Path) -> (f64, f64) {
    a.iter().zip(b).fold((0.0f64, 0.0f64), |(p, q), (x, y)| {
        (p.max((x.0 - y.0).norm()), q.max((x.1 - y.1).amax()))
    })
}

#[test]
fn the_chain_moves_the_arm_as_rapier_does_in_free_space() {
    let (base, _) = free_space_setup();
    let plants = [
        ("ideal plant", None),
        ("realistic plant, draw 1", PlantProfile::realistic().draw(1)),
        ("realistic plant, draw 2", PlantProfile::realistic().draw(2)),
    ];
    for (name, plant) in plants {
        let mut scene = base.clone();
        scene.plant = plant;
        scene.physics.free_space = FreeSpaceDynamics::Chain;
        let (chain, steps) = track(&scene);
        // Every step but the first (rapier sets the bodies' masses there) is the chain's.
        assert_eq!(steps, (799, 1), "{name}: steps by the chain and by rapier");
        scene.physics.free_space = FreeSpaceDynamics::Rapier;
        let (rapier, steps) = track(&scene);
        assert_eq!(steps, (0, 0), "{name}: rapier alone");
        // rapier's own error at 2 ms: against the same world stepped 16 times finer.
        scene.physics.substeps = 16;
        let (fine, _) = track(&scene);
        let (dp, dq) = worst_gap(&chain, &rapier);
        let (ep, eq) = worst_gap(&rapier, &fine);
        let (cp, cq) = worst_gap(&chain, &fine);
        println!(
            "{name}: chain - rapier {:.4} mm, {dq:.2e} rad; from 16 substeps: rapier {:.4} mm, {eq:.2e} rad, chain {:.4} mm, {cq:.2e} rad",
            dp * 1e3,
            ep * 1e3,
            cp * 1e3
        );
        // The chain's error is no larger than rapier's own, by half at most (measured: the
        // ideal plant's 0.013 and 0.013 mm; on the realistic plants the chain, which solves
        // the joints' dry friction to convergence where rapier makes one sweep a step, is
        // the nearer of the two to the finer steps: 0.25 against 0.46 mm on draw 1).
        assert!(
            cp < 1.5 * ep && cq < 1.5 * eq,
            "{name}: the chain is {cp} m / {cq} rad from the fine steps, rapier {ep} m / {eq} rad"
        );
    }
}

/// A guarded move from 1 cm above a block's face down into it: the chain steps the first
/// part of the descent and rapier every tick with a contact, and the stop comes as it does
/// with rapier alone.
#[test]
fn rapier_takes_over_before_the_peg_touches() {
    let (scene, knots) = scene_and_path(0.04);
    let stop_error = scene.arm.control.position_error_max_m;
    let run_with = |free_space| {
        let mut scene = scene.clone();
        scene.physics.free_space = free_space;
        let mut sim = SimRobot::new(&scene).unwrap();
        let model = sim.model().clone();
        let mut ctl = JointController::experiments(&model);
        let mut ticks = Vec::new();
        let mut hold: Option<Joints> = None;
        for _ in 0..700 {
            let state = sim.state();
            let (q_des, qd_des) = match hold {
                Some(q) => (q, Joints::zeros()),
                None => sample(&knots, 1.0, state.time),
            };
            let p_err = (fk(&model, &q_des).translation.vector
                - fk(&model, &state.q).translation.vector)
                .norm();
            if hold.is_none() && p_err > stop_error {
                hold = Some(state.q);
            }
            let (q_cmd, qd_cmd) = hold.map_or((q_des, qd_des), |q| (q, Joints::zeros()));
            let cmd = ctl.update(sim.period(), &q_cmd, &qd_cmd, &state.q, &state.qd);
            let before = sim.steps_by_chain_and_rapier().0;
            sim.apply_torques(&cmd.total).unwrap();
            let by_chain = sim.steps_by_chain_and_rapier().0 > before;
            let t = sim.truth();
            let tip = t.x_we.translation.z - PEG_LENGTH;
            ticks.push(Tick {
                by_chain,
                contact: !t.contacts.is_empty(),
                tip,
                held: hold.is_some(),
                distances: sim.free_space_distances(),
            });
        }
        ticks
    };
    let chain = run_with(FreeSpaceDynamics::Chain);
    let rapier = run_with(FreeSpaceDynamics::Rapier);
    let by_chain = chain.iter().filter(|t| t.by_chain).count();
    assert!(
        by_chain > 100,
        "the chain stepped {by_chain} ticks of the descent"
    );
    for (i, t) in chain.iter().enumerate() {
        if t.by_chain {
            assert!(
                !t.contact,
                "tick {i}: the chain stepped a tick with a contact"
            );
            assert!(
                t.tip - FACE_Z > 1e-3,
                "tick {i}: the chain stepped with the tip {} mm from the face",
                (t.tip - FACE_Z) * 1e3
            );
        }
    }
    let first = |v: &[Tick], f: fn(&Tick) -> bool| v.iter().position(f).expect("it happens");
    let (touch_c, touch_r) = (first(&chain, |t| t.contact), first(&rapier, |t| t.contact));
    let (stop_c, stop_r) = (first(&chain, |t| t.held), first(&rapier, |t| t.held));
    let rest = |v: &[Tick]| v.last().unwrap().tip;
    println!(
        "chain steps {by_chain}; first contact at tick {touch_c} (rapier alone {touch_r}), stop at {stop_c} ({stop_r}), tip at rest {:.4} mm from the face ({:.4})",
        (rest(&chain) - FACE_Z) * 1e3,
        (rest(&rapier) - FACE_Z) * 1e3
    );
    assert!(
        touch_c.abs_diff(touch_r) <= 1,
        "first contact {touch_c} vs {touch_r}"
    );
    assert!(stop_c.abs_diff(stop_r) <= 1, "stop {stop_c} vs {stop_r}");
    assert!((rest(&chain) - rest(&rapier)).abs() < 1e-5);
    // Pressed on the face, the peg is found near from rapier's own contact points: the free
    // check runs every 25-50 ticks, and measures no distance (a GJK distance each time,
    // before the contacts were read) on a tick that follows one with a contact. After a step
    // in which rapier held no contact point (the peg off the face for a step: one of the 537
    // pressing ticks here) it measures, as designed. The descent itself measures.
    let pressing = chain.len() - touch_c;
    let measured = chain.last().unwrap().distances - chain[touch_c].distances;
    let after_contact = (touch_c + 1..chain.len())
        .filter(|&i| chain[i - 1].contact && chain[i].distances > chain[i - 1].distances)
        .count();
    println!(
        "{} distances measured before the contact, {measured} in the {pressing} ticks of contact",
        chain[touch_c].distances
    );
    assert!(pressing > 300, "{pressing} ticks of contact");
    assert!(chain[touch_c].distances > 0);
    assert_eq!(
        after_contact, 0,
        "distances measured after a tick in contact"
    );
    // Without the shortcut: 12.
    assert!(
        measured <= 2,
        "{measured} distances measured while in contact"
    );
    assert_eq!(
        rapier.last().unwrap().distances,
        0,
        "rapier alone measures none"
    );
}

/// One tick of [`rapier_takes_over_before_the_peg_touches`].
struct Tick {
    by_chain: bool,
    contact: bool,
    /// The peg's tip height (m).
    tip: f64,
    /// The guarded stop has held the arm.
    held: bool,
    /// Exact distances the free check has measured so far.
    distances: u64,
}

/// The simulator's acceptance checks (tests/common/acceptance.rs), run on rapier with the
/// chain stepping free space: the same bounds as rapier alone and MuJoCo.
mod acceptance_with_the_chain {
    use super::common::acceptance;
    use touchfit_sim::{FreeSpaceDynamics, Scene, SimRobot, SimWorld};

    fn rapier_chain(scene: &Scene) -> Box<dyn SimWorld> {
        let mut scene = scene.clone();
        scene.physics.free_space = FreeSpaceDynamics::Chain;
        Box::new(SimRobot::new(&scene).unwrap())
    }

    #[test]
    fn tracks_a_trajectory_within_a_millimetre() {
        acceptance::tracks_a_trajectory_within_a_millimetre(rapier_chain);
    }

    #[test]
    fn without_gravity_compensation_the_arm_sags() {
        acceptance::without_gravity_compensation_the_arm_sags(rapier_chain);
    }

    #[test]
    fn guarded_move_stops_on_contact() {
        acceptance::guarded_move_stops_on_contact(rapier_chain);
    }

    #[test]
    fn pressing_force_is_bounded_and_estimated() {
        acceptance::pressing_force_is_bounded_and_estimated(rapier_chain);
    }

    #[test]
    fn slides_along_a_face_keeping_contact() {
        acceptance::slides_along_a_face_keeping_contact(rapier_chain);
    }

    #[test]
    fn a_forked_world_goes_on_exactly_as_the_original() {
        acceptance::a_forked_world_goes_on_exactly_as_the_original(rapier_chain);
    }
}
