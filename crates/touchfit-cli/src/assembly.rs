//! One simulated assembly: the task's scene in the simulator, the executor on it, the log
//! written as the run goes, scoring from the simulator's ground truth, the report and plots.
//!
//! The executor sees only the `Robot` trait; this module (the scoring side) is the only one
//! that reads the simulator's truth.

use crate::plots::{self, ForceSample, Outline, OutlineStyle, StepSpan};
use anyhow::{bail, Context, Result};
use nalgebra::{Isometry3, Translation3, Vector3};
use serde_json::{json, Value};
use std::io::Write;
use std::time::Instant;
use touchfit::{
    execute, pose_to_row_major, preflight, ExecEvent, ExecOptions, Execution, Joints, Pose, Robot,
    RobotError, RobotState, ShapeSpec, TaskSpec,
};
use touchfit_sim::{
    ArmBody, HeldPart, Obstacle, PartShape, Scene, SensorModel, SimRobot, StaticPart, Table,
};

/// The simulator scene of a task with B at `x_wb_true`.
///
/// The simulator puts a held part's mass at the part's origin, so the held part is given to
/// it in a frame at its centroid (`x_aa'`, returned for converting the truth back).
pub fn scene_for(task: &TaskSpec, x_wb_true: &Pose, seed: u64) -> Result<(Scene, Pose)> {
    let truth = task
        .truth
        .as_ref()
        .context("the task has no [truth] section: nothing to simulate")?;
    let hull = |m: &touchfit::ConvexMesh| PartShape::ConvexHull {
        points: m.vertices().iter().map(|v| [v.x, v.y, v.z]).collect(),
    };
    // Held part, in a frame at its centroid.
    let (held_shape, x_aac) = match &task.held.shape {
        ShapeSpec::Cylinder { radius, length } => (
            PartShape::Cylinder {
                radius: *radius,
                half_height: length / 2.0,
            },
            Pose::translation(0.0, 0.0, length / 2.0),
        ),
        _ => {
            let mut c = Vector3::zeros();
            let mut n = 0.0;
            for p in &task.held.pieces {
                for v in p.vertices() {
                    c += v.coords;
                    n += 1.0;
                }
            }
            let x = Pose::from(Translation3::from(c / n));
            let inv = x.inverse();
            let pieces = task.held.pieces.iter().map(|p| (inv, hull(p))).collect();
            (PartShape::Compound { pieces }, x)
        }
    };
    let fixed_shape = PartShape::Compound {
        pieces: task
            .fixed
            .pieces
            .iter()
            .map(|p| (Pose::identity(), hull(p)))
            .collect(),
    };
    let mut scene = Scene::wam_free(task.start_joints);
    scene.arm = task.arm.clone();
    scene.held = Some(HeldPart {
        name: task.held.name.clone(),
        shape: held_shape,
        x_ea: task.x_ea * x_aac,
        mass: task.held.mass,
    });
    scene.parts = vec![StaticPart {
        name: task.fixed.name.clone(),
        shape: fixed_shape,
        x_wb: *x_wb_true,
    }];
    scene.table = Some(Table {
        height_below_shoulder: -task.table.height,
        half_size: 1.0,
    });
    scene.friction = truth.friction;
    scene.sensor = SensorModel {
        quantum: if truth.encoder_resolution_rad > 0.0 {
            truth.encoder_resolution_rad
        } else {
            SensorModel::default().quantum
        },
        position_noise: truth.encoder_noise_rad,
        velocity_noise: 0.0,
        seed,
    };
    Ok((scene, x_aac))
}

/// Wraps the simulator for scoring: records the peak contact force between the parts from
/// the truth after every period. The executor sees it as a plain `Robot`.
struct Scored {
    sim: SimRobot,
    peak_force: f64,
    /// First time (s) of each kind of contact: held part with B, held part with the table,
    /// an arm link with B, an arm link with the table.
    first_contact: [Option<f64>; 4],
    /// truth.csv, written every `TRUTH_EVERY` periods: where A truly is in B's true frame.
    truth_log: Option<TruthLog>,
}

/// The kind of a contact, as an index: 0 the held part with B, 1 the held part with the
/// table, 2 an arm link with B, 3 an arm link with the table.
fn contact_kind(c: &touchfit_sim::ContactTruth) -> usize {
    match (c.arm, c.obstacle) {
        (ArmBody::Held, Obstacle::Part(_)) => 0,
        (ArmBody::Held, Obstacle::Table) => 1,
        (ArmBody::Link(_), Obstacle::Part(_)) => 2,
        (ArmBody::Link(_), Obstacle::Table) => 3,
    }
}

/// Periods between rows of truth.csv (50 Hz at the 500 Hz control rate).
const TRUTH_EVERY: usize = 10;

/// The writer of truth.csv and what it needs to express A in B's true frame.
struct TruthLog {
    /// Line-buffered: 50 rows a second, and an interrupted run keeps every row.
    w: std::io::LineWriter<std::fs::File>,
    x_aac: Pose,
    x_wb: Pose,
    ticks: usize,
    error: Option<std::io::Error>,
}

impl TruthLog {
    const HEADER: &'static str =
        "time,ax_b,ay_b,az_b,axis_x_b,axis_y_b,axis_z_b,force_ab_n,force_link_b_n,force_link_table_n,force_a_table_n,contact_x_b,contact_y_b,contact_z_b";

    fn record(&mut self, t: &touchfit_sim::SimTruth) {
        self.ticks += 1;
        if self.error.is_some() || self.ticks % TRUTH_EVERY != 0 {
            return;
        }
        let Some(x_wac) = t.x_wa else { return };
        let x_ba = self.x_wb.inverse() * x_wac * self.x_aac.inverse();
        let p = x_ba.translation.vector;
        let z = x_ba.rotation * Vector3::z();
        let mut f = [0.0; 4];
        // The held part's strongest contact with B, in B's frame.
        let mut strongest: Option<(f64, Vector3<f64>)> = None;
        for c in &t.contacts {
            if c.arm == ArmBody::Held
                && matches!(c.obstacle, Obstacle::Part(_))
                && strongest.is_none_or(|(fmax, _)| c.normal_force > fmax)
            {
                strongest = Some((c.normal_force, c.point_w));
            }
            f[contact_kind(c)] += c.normal_force;
        }
        // Columns: A with B, links with B, links with the table, A with the table.
        let mut line = format!(
            "{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3},{:.3},{:.3},{:.3}",
            t.time, p.x, p.y, p.z, z.x, z.y, z.z, f[0], f[2], f[3], f[1]
        );
        match strongest {
            Some((_, c_w)) => {
                let c = self
                    .x_wb
                    .inverse_transform_point(&nalgebra::Point3::from(c_w));
                line.push_str(&format!(",{:.6},{:.6},{:.6}", c.x, c.y, c.z));
            }
            None => line.push_str(",,,"),
        }
        if let Err(e) = writeln!(self.w, "{line}") {
            self.error = Some(e);
        }
    }
}

impl Robot for Scored {
    fn period(&self) -> f64 {
        self.sim.period()
    }
    fn state(&self) -> RobotState {
        self.sim.state()
    }
    fn apply_torques(&mut self, tau: &Joints) -> std::result::Result<RobotState, RobotError> {
        let s = self.sim.apply_torques(tau)?;
        let t = self.sim.truth();
        self.peak_force = self.peak_force.max(t.held_force_from(0).norm());
        for c in &t.contacts {
            self.first_contact[contact_kind(c)].get_or_insert(t.time);
        }
        if let Some(l) = self.truth_log.as_mut() {
            l.record(&t);
        }
        Ok(s)
    }
}

/// Seating of A in B from the true poses.
#[derive(Debug, Clone, Copy)]
pub struct Seat {
    /// Within the goal's tolerances.
    pub seated: bool,
    /// Distance of A's origin from the goal position (m).
    pub position_error_m: f64,
    /// Angle between A's axis and the goal's (deg).
    pub axis_error_deg: f64,
    /// The goal position's error along B's axes (m).
    pub error_b: [f64; 3],
}

/// Scores the true A pose against the task's goal in the true B frame.
pub fn seat(task: &TaskSpec, x_wa: &Pose, x_wb: &Pose) -> Option<Seat> {
    let goal = task.goal?;
    let x_ba = x_wb.inverse() * x_wa;
    let d = x_ba.translation.vector - goal.x_ba.translation.vector;
    let za = x_ba.rotation * Vector3::z();
    let zg = goal.x_ba.rotation * Vector3::z();
    let ang = za.angle(&zg);
    Some(Seat {
        seated: d.norm() <= goal.position_tolerance && ang <= goal.axis_tolerance,
        position_error_m: d.norm(),
        axis_error_deg: ang.to_degrees(),
        error_b: [d.x, d.y, d.z],
    })
}

/// Translation error in the table plane (m) and rotation about the table normal (deg)
/// between two poses of B.
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let d = b.translation.vector - a.translation.vector;
    let dr = b.rotation * a.rotation.inverse();
    let yaw = dr.scaled_axis().z;
    ((d.x * d.x + d.y * d.y).sqrt(), yaw.to_degrees().abs())
}

/// What one run produced.
#[derive(Debug)]
pub struct RunOutcome {
    /// The report (report.json's content).
    pub report: Value,
    /// The execution.
    pub execution: Execution,
    /// Seated?
    pub success: bool,
}

/// Options of one run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Estimation on or off.
    pub estimation: bool,
    /// Seed of the simulator's sensor noise.
    pub seed: u64,
    /// The true pose of B (overrides the task's truth).
    pub x_wb_true: Option<Pose>,
    /// Write log.csv, report.json and the plots here.
    pub out: Option<std::path::PathBuf>,
}

fn row_major(x: &Pose) -> Vec<f64> {
    pose_to_row_major(x).to_vec()
}

/// Runs the task once in the simulator.
pub fn run_once(task: &TaskSpec, opts: &RunOptions) -> Result<RunOutcome> {
    preflight(task)
        .map_err(|e| anyhow::anyhow!("task {}: {e} (checked before any motion)", task.name))?;
    let truth = task
        .truth
        .as_ref()
        .context("the task has no [truth] section: nothing to simulate")?;
    let x_wb_true = opts.x_wb_true.unwrap_or(truth.x_wb);
    let (scene, x_aac) = scene_for(task, &x_wb_true, opts.seed)?;
    let sim = SimRobot::new(&scene).map_err(|e| anyhow::anyhow!("simulator: {e}"))?;
    let truth_log = match &opts.out {
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            let path = dir.join("truth.csv");
            let f = std::fs::File::create(&path)
                .with_context(|| format!("cannot write {}", path.display()))?;
            let mut w = std::io::LineWriter::new(f);
            writeln!(w, "{}", TruthLog::HEADER)?;
            Some(TruthLog {
                w,
                x_aac,
                x_wb: x_wb_true,
                ticks: 0,
                error: None,
            })
        }
        None => None,
    };
    let mut robot = Scored {
        sim,
        peak_force: 0.0,
        first_contact: [None; 4],
        truth_log,
    };

    let mut log = match &opts.out {
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            let f = std::fs::File::create(dir.join("log.csv"))
                .with_context(|| format!("cannot write {}", dir.join("log.csv").display()))?;
            let mut w = std::io::BufWriter::new(f);
            let mut h = vec!["time".to_string(), "step".into()];
            h.extend((1..=7).map(|j| format!("q{j}")));
            h.extend((1..=7).map(|j| format!("tau{j}")));
            h.extend(["fx", "fy", "fz"].map(String::from));
            writeln!(w, "{}", h.join(","))?;
            Some(w)
        }
        None => None,
    };
    let mut forces: Vec<ForceSample> = Vec::new();
    let mut spans: Vec<StepSpan> = Vec::new();
    let mut io_error: Option<std::io::Error> = None;
    let wall = Instant::now();
    let exec_opts = ExecOptions {
        estimation: opts.estimation,
        ..ExecOptions::default()
    };
    let execution = execute(task, &mut robot, &exec_opts, &mut |e| match e {
        ExecEvent::StepStart { step, .. } => {
            spans.push(StepSpan {
                name: step.name.clone(),
                t0: f64::NAN,
                t1: f64::NAN,
            });
        }
        ExecEvent::Tick { index, record } => {
            let f = record
                .force
                .as_ref()
                .map_or([f64::NAN; 3], |f| [f.force.x, f.force.y, f.force.z]);
            if let Some(s) = spans.last_mut() {
                if s.t0.is_nan() {
                    s.t0 = record.time;
                }
                s.t1 = record.time;
            }
            forces.push(ForceSample { t: record.time, f });
            if let (Some(w), None) = (log.as_mut(), io_error.as_ref()) {
                let mut line = format!("{:.4},{}", record.time, task.steps[index].name);
                for v in record.q.iter().chain(record.torque.total.iter()) {
                    line.push_str(&format!(",{v:.7}"));
                }
                for v in f {
                    if v.is_finite() {
                        line.push_str(&format!(",{v:.4}"));
                    } else {
                        line.push(',');
                    }
                }
                if let Err(e) = writeln!(w, "{line}") {
                    io_error = Some(e);
                }
            }
        }
        ExecEvent::StepEnd(_) => {
            // A step's rows reach the disk when it ends, so an interrupted run keeps them.
            if let Some(w) = log.as_mut() {
                if let Err(e) = w.flush() {
                    io_error = Some(e);
                }
            }
        }
        ExecEvent::Update(_) => {}
    });
    if let Some(mut w) = log {
        w.flush()?;
    }
    if let Some(e) = io_error {
        bail!("writing log.csv: {e}");
    }
    if let Some(l) = robot.truth_log.as_mut() {
        if let Some(e) = l.error.take() {
            bail!("writing truth.csv: {e}");
        }
        l.w.flush().context("writing truth.csv")?;
    }
    let wall_s = wall.elapsed().as_secs_f64();

    // Scoring from the truth.
    let t = robot.sim.truth();
    let x_wa_true = t
        .x_wa
        .map(|x| x * x_aac.inverse())
        .context("the simulator holds no part")?;
    let seat = seat(task, &x_wa_true, &x_wb_true);
    let seated = seat.is_some_and(|s| s.seated);
    let failure: Option<String> = match (&execution.failure, seat) {
        (Some(f), _) => Some(format!("{}: {f}", f.reason())),
        (None, Some(s)) if !s.seated => Some(
            if s.axis_error_deg > 2.0 * task.goal.map_or(1.0, |g| g.axis_tolerance.to_degrees())
                || s.error_b[1].abs() > 0.01
            {
                format!(
                    "jammed: not in the slot (axis {:.1} deg off, {:.1} mm above the seat)",
                    s.axis_error_deg,
                    s.error_b[1] * 1e3
                )
            } else {
                format!(
                    "not seated: {:.1} mm from the seat ({:.1} mm short of the back wall)",
                    s.position_error_m * 1e3,
                    -s.error_b[2] * 1e3
                )
            },
        ),
        (None, None) => Some("no goal in the task: cannot score".into()),
        _ => None,
    };
    let (e0_m, e0_deg) = pose_error(&task.x_wb_nominal, &x_wb_true);
    let (e1_m, e1_deg) = pose_error(&execution.x_wb_final, &x_wb_true);
    let estimates: Vec<Value> = execution
        .updates
        .iter()
        .map(|u| {
            let sigma: serde_json::Map<String, Value> =
                u.sigma.iter().map(|(n, s)| (n.clone(), json!(s))).collect();
            json!({
                "step": u.step,
                "estimator": format!("{:?}", u.estimator),
                "x_wb": row_major(&u.x_wb),
                "sigma": sigma,
                "points": u.contact_points.len(),
                "rms_m": u.rms_m,
            })
        })
        .collect();
    let steps: Vec<Value> = execution
        .steps
        .iter()
        .map(|s| {
            json!({
                "name": s.name, "kind": format!("{:?}", s.kind), "duration_s": s.t_end - s.t_start,
                "samples": s.samples, "stop_reason": s.stop_reason, "knots": s.knots,
                "max_position_error_m": s.max_position_error,
            })
        })
        .collect();
    let report = json!({
        "task": task.name,
        "success": seated,
        "failure": failure,
        "estimation": opts.estimation,
        "seed": opts.seed,
        "x_wb_nominal": row_major(&task.x_wb_nominal),
        "x_wb_true": row_major(&x_wb_true),
        "x_wb_final": row_major(&execution.x_wb_final),
        "estimates": estimates,
        "initial_error_m": e0_m,
        "initial_error_deg": e0_deg,
        "final_error_m": e1_m,
        "final_error_deg": e1_deg,
        "seat": seat.map(|s| json!({"position_error_m": s.position_error_m, "axis_error_deg": s.axis_error_deg, "error_b": s.error_b})),
        "peak_force_n": robot.peak_force,
        "first_contact_s": {
            "held_part_with_static_part": robot.first_contact[0],
            "held_part_with_table": robot.first_contact[1],
            "arm_link_with_static_part": robot.first_contact[2],
            "arm_link_with_table": robot.first_contact[3],
        },
        "steps": steps,
        "sim_time_s": execution.end_time,
        "wall_time_s": wall_s,
    });
    if let Some(dir) = &opts.out {
        std::fs::write(
            dir.join("report.json"),
            serde_json::to_string_pretty(&report)?,
        )
        .with_context(|| format!("cannot write {}", dir.join("report.json").display()))?;
        let spans: Vec<StepSpan> = spans
            .into_iter()
            .filter(|s| s.t0.is_finite() && s.t1 > s.t0)
            .collect();
        if !forces.is_empty() {
            plots::forces_png(
                &dir.join("forces.png"),
                &forces,
                &spans,
                &format!("{}: estimated end-effector force (Eq. 22)", task.name),
            )?;
        }
        let pieces: Vec<Vec<[f64; 3]>> = task
            .fixed
            .pieces
            .iter()
            .map(|p| p.vertices().iter().map(|v| [v.x, v.y, v.z]).collect())
            .collect();
        let iso = |x: &Pose| -> Isometry3<f64> { *x };
        let mut outlines = vec![
            Outline {
                label: "nominal".into(),
                polygon: plots::footprint(&pieces, &iso(&task.x_wb_nominal)),
                style: OutlineStyle::Nominal,
            },
            Outline {
                label: "true".into(),
                polygon: plots::footprint(&pieces, &iso(&x_wb_true)),
                style: OutlineStyle::True,
            },
        ];
        if opts.estimation {
            outlines.push(Outline {
                label: "estimated".into(),
                polygon: plots::footprint(&pieces, &iso(&execution.x_wb_final)),
                style: OutlineStyle::Estimated,
            });
        }
        let points: Vec<[f64; 2]> = execution
            .updates
            .iter()
            .flat_map(|u| u.contact_points.iter().map(|p| [p.x, p.y]))
            .collect();
        plots::topview_png(
            &dir.join("topview.png"),
            &outlines,
            &points,
            &format!("{}: B from above", task.name),
        )?;
    }
    Ok(RunOutcome {
        report,
        execution,
        success: seated,
    })
}
