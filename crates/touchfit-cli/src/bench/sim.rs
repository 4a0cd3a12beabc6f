//! Simulator figures: real-time factor of the simulated WAM at 500 Hz control (simulated
//! seconds per wall second) and physics steps per second, in free space, sliding on a
//! block face (1 and 2 physics substeps per tick, 1 and 4 solver iterations), and with the
//! peg's end sliding in a compound cradle's groove; the free-space, block-face and groove
//! scenes again with the arm's own chain dynamics stepping free space (`chain dynamics` in
//! the name; rapier's multibody steps every tick with a contact in reach). Each tick includes the controller (RNEA
//! gravity model, PID) and one ground-truth contact read, as a scoring run would. A binary
//! built with MuJoCo (`--features mujoco`) adds MuJoCo's rows for the same scenes, run in the
//! same loop (`(mujoco)` in the row name; rapier's rows keep their names).

use super::BenchRow;
use nalgebra::{UnitQuaternion, Vector3};
use std::time::Instant;
use touchfit::{
    control::JointController,
    geometry::{cradle_pieces, CradleSpec},
    kinematics::WamIk,
    math::{Joints, Pose},
    model::ArmModel,
};
use touchfit_sim::{FixedPart, HeldPart, PartShape, PlantProfile, Scene, SimRobot, SimWorld};

const FACE_Z: f64 = -0.25;
const PEG: f64 = 0.10;

fn tool_down(p: Vector3<f64>) -> Pose {
    Pose::from_parts(
        p.into(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

fn ik(m: &ArmModel, p: Vector3<f64>) -> Joints {
    let reference = Joints::from([0.0, 1.1, 0.0, 2.5, -3.1, 0.5, 0.0]);
    WamIk::new(m)
        .expect("the WAM has the WAM's structure")
        .solve(&tool_down(p), 0.0, &reference)
        .closest_to(&reference)
        .expect("bench poses are reachable")
        .0
}

struct Case {
    name: &'static str,
    scene: Scene,
    /// Joint-space segment commanded with a smooth (minimum-jerk) profile.
    from: Joints,
    to: Joints,
}

fn cases() -> Vec<Case> {
    let m = ArmModel::wam();
    let peg = HeldPart {
        name: "peg".into(),
        shape: PartShape::Cylinder {
            radius: 0.02,
            half_height: PEG / 2.0,
        },
        x_ea: Pose::translation(0.0, 0.0, PEG / 2.0),
        mass: 0.0,
    };
    let block = FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    };
    // Sliding: peg tip planned 1 cm into the face, 12 cm along y.
    let s0 = ik(&m, Vector3::new(0.4, -0.06, FACE_Z - 0.01 + PEG));
    let s1 = ik(&m, Vector3::new(0.4, 0.06, FACE_Z - 0.01 + PEG));
    let mut slide = Scene::wam_free(ik(&m, Vector3::new(0.4, -0.06, FACE_Z + PEG)));
    slide.held = Some(peg.clone());
    slide.parts.push(block);
    let mut slide2 = slide.clone();
    slide2.physics.substeps = 2;
    let mut slide4 = slide.clone();
    slide4.physics.solver_iterations = 4;
    let mut free = Scene::wam_free(ik(&m, Vector3::new(0.4, -0.06, FACE_Z + 0.05 + PEG)));
    let free_to = ik(&m, Vector3::new(0.4, 0.06, FACE_Z + 0.05 + PEG));
    free.held = Some(peg.clone());
    // The same move on a realistic plant (the sweeps' default): joint friction and stops are
    // constraints of rapier's multibody, solved every step.
    let mut free_realistic = free.clone();
    free_realistic.plant = PlantProfile::realistic().draw(1);
    // Cradle: the peg's end pressed into the groove (many convex pieces near the contact),
    // sliding across it: the task files' cradle (geometry::cradle_pieces), 18 slabs a side.
    let spec = CradleSpec {
        width: 0.1,
        height: 0.06,
        length: 0.2,
        slot_radius: 0.021,
        back_wall: 0.01,
        slabs: 18,
    };
    // Part y up (world z), the groove (part z) along world x: columns (part x, y, z) =
    // world (y, z, x).
    let turn = UnitQuaternion::from_matrix(&nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        1.0, 0.0, 0.0, //
        0.0, 1.0, 0.0,
    ));
    let mut cradle = slide.clone();
    cradle.physics.substeps = 1;
    cradle.parts = vec![FixedPart {
        name: "cradle".into(),
        shape: PartShape::from_pieces(&cradle_pieces(&spec, "cradle").expect("valid cradle")),
        x_wb: Pose::from_parts(nalgebra::Translation3::new(0.4, 0.0, FACE_Z), turn),
    }];
    cradle.q0 = ik(&m, Vector3::new(0.4, -0.06, FACE_Z + 0.005 + PEG));
    let (free_chain, free_realistic_chain) = (by_chain(&free), by_chain(&free_realistic));
    let (slide_chain, cradle_chain) = (by_chain(&slide), by_chain(&cradle));
    vec![
        Case {
            name: "free space",
            from: free.q0,
            to: free_to,
            scene: free,
        },
        Case {
            name: "free space, realistic plant",
            from: free_realistic.q0,
            to: free_to,
            scene: free_realistic,
        },
        Case {
            name: "sliding on a block face, 1 substep",
            from: s0,
            to: s1,
            scene: slide,
        },
        Case {
            name: "sliding on a block face, 2 substeps",
            from: s0,
            to: s1,
            scene: slide2,
        },
        Case {
            name: "sliding on a block face, 4 solver iterations",
            from: s0,
            to: s1,
            scene: slide4,
        },
        Case {
            name: "peg end in a 36-slab cradle groove",
            from: ik(&m, Vector3::new(0.4, -0.06, FACE_Z - 0.01 + PEG)),
            to: ik(&m, Vector3::new(0.4, 0.06, FACE_Z - 0.01 + PEG)),
            scene: cradle,
        },
        // The same scenes with the arm's own chain dynamics stepping free space (rapier's
        // multibody every tick with a contact in reach): side by side in one run.
        Case {
            name: "free space, chain dynamics",
            from: free_chain.q0,
            to: free_to,
            scene: free_chain,
        },
        Case {
            name: "free space, realistic plant, chain dynamics",
            from: free_realistic_chain.q0,
            to: free_to,
            scene: free_realistic_chain,
        },
        Case {
            name: "sliding on a block face, 1 substep, chain dynamics in free space",
            from: s0,
            to: s1,
            scene: slide_chain,
        },
        Case {
            name: "peg end in a 36-slab cradle groove, chain dynamics in free space",
            from: ik(&m, Vector3::new(0.4, -0.06, FACE_Z - 0.01 + PEG)),
            to: ik(&m, Vector3::new(0.4, 0.06, FACE_Z - 0.01 + PEG)),
            scene: cradle_chain,
        },
    ]
}

/// `scene` with the arm's own chain dynamics stepping free space (`FreeSpaceDynamics::Chain`).
fn by_chain(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.physics.free_space = touchfit_sim::FreeSpaceDynamics::Chain;
    s
}

/// Runs `ticks` control ticks; returns (wall seconds, ticks with the held part in contact).
fn run_case(c: &Case, ticks: usize, engine: Engine) -> (f64, usize) {
    let mut sim = engine.world(&c.scene);
    let model = c.scene.arm.clone();
    let mut ctl = JointController::experiments(&model);
    let dt = sim.period();
    let duration = ticks as f64 * dt * 0.9;
    let mut state = sim.state();
    let mut in_contact = 0;
    let start = Instant::now();
    for _ in 0..ticks {
        let tau = (state.time / duration).min(1.0);
        let s = tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let ds = if tau < 1.0 {
            30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration
        } else {
            0.0
        };
        let q_d = c.from + (c.to - c.from) * s;
        let qd_d = (c.to - c.from) * ds;
        let cmd = ctl.update(dt, &q_d, &qd_d, &state.q, &state.qd);
        state = sim
            .apply_torques(&cmd.total)
            .expect("bench runs stay finite");
        if sim
            .truth()
            .contacts
            .iter()
            .any(|k| k.arm == touchfit_sim::ArmBody::Held)
        {
            in_contact += 1;
        }
    }
    (start.elapsed().as_secs_f64(), in_contact)
}

/// The engines a bench runs: rapier always, MuJoCo in a binary built with it.
#[derive(Clone, Copy, PartialEq)]
enum Engine {
    Rapier,
    #[cfg(feature = "mujoco")]
    Mujoco,
}

impl Engine {
    fn all() -> Vec<Engine> {
        #[allow(unused_mut)]
        let mut v = vec![Engine::Rapier];
        #[cfg(feature = "mujoco")]
        v.push(Engine::Mujoco);
        v
    }

    /// The row name's suffix: none for rapier (the rows from before there was a second
    /// engine keep their names).
    fn suffix(self) -> &'static str {
        match self {
            Engine::Rapier => "",
            #[cfg(feature = "mujoco")]
            Engine::Mujoco => " (mujoco)",
        }
    }

    /// Whether the case is one the engine has: the solver's iteration count and who steps
    /// free space are rapier's alone (physics substeps per tick are the scene's, for both).
    fn runs(self, c: &Case) -> bool {
        self == Engine::Rapier
            || !(c.name.contains("solver iterations") || c.name.contains("chain dynamics"))
    }

    fn world(self, scene: &Scene) -> Box<dyn SimWorld> {
        match self {
            Engine::Rapier => Box::new(SimRobot::new(scene).expect("bench scenes are valid")),
            #[cfg(feature = "mujoco")]
            Engine::Mujoco => {
                Box::new(touchfit_mujoco::MujocoRobot::new(scene).expect("bench scenes are valid"))
            }
        }
    }
}

/// Measures the simulator figures (median of repeated runs).
pub fn run(quick: bool) -> Vec<BenchRow> {
    let (ticks, reps) = if quick { (100, 1) } else { (1000, 5) };
    let mut rows = Vec::new();
    for (c, engine) in cases()
        .iter()
        .flat_map(|c| Engine::all().into_iter().map(move |e| (c, e)))
        .filter(|(c, e)| e.runs(c))
    {
        let mut walls = Vec::new();
        let mut contact = 0;
        for _ in 0..reps {
            let (w, k) = run_case(c, ticks, engine);
            walls.push(w);
            contact = k;
        }
        walls.sort_by(f64::total_cmp);
        let wall = walls[walls.len() / 2];
        let simulated = ticks as f64 / c.scene.arm.control.control_rate_hz;
        let steps = (ticks * c.scene.physics.substeps) as f64;
        let note = format!(
            "{ticks} ticks at 500 Hz, median of {reps}; held part in contact {contact}/{ticks} ticks"
        );
        rows.push(BenchRow::new(
            "sim",
            &format!("real-time factor: {}{}", c.name, engine.suffix()),
            simulated / wall,
            "x",
            note.clone(),
        ));
        rows.push(BenchRow::new(
            "sim",
            &format!("physics steps/s: {}{}", c.name, engine.suffix()),
            steps / wall,
            "steps/s",
            note,
        ));
    }
    rows
}
