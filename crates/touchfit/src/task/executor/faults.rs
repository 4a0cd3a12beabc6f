//! Faults of the world, found from sensed data alone (`[monitor]`): an encoder reading that
//! jumps further than any motion could in one tick, a compliant slide whose contact falls
//! away faster than any turn of the face explains (B moved), an unplanned stop on a free move
//! (an obstacle), and an insertion that stops short of a feature the model places (jammed).
//! Each ends the step with the arm holding where it is sensed and the run with a named
//! [`Fault`].

use super::contact::face_of;
use crate::control::{FollowReport, StopReason, TickRecord, TickWatch};
use crate::kinematics::{fk, fk_frame};
use crate::math::{Joints, Pose, DOF};
use crate::task::plan::feature_plane_distance;
use crate::task::{Step, StepKind, Task};
use nalgebra::Vector3;
use std::collections::VecDeque;

/// A fault of the world the executor found, with what it measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Fault {
    /// A joint reading moved further in one tick than `monitor.max_joint_speed` allows.
    #[error("encoder jump: joint {joint}'s reading moved {:.4} rad in one tick (at most {:.4} rad: no motion explains it)", jump_rad.abs(), limit_rad)]
    EncoderJump {
        /// The joint, 1..=7.
        joint: usize,
        /// The jump (rad).
        jump_rad: f64,
        /// The most a tick allows (rad).
        limit_rad: f64,
    },
    /// A compliant slide's contact fell away suddenly: the part is no longer where it was.
    #[error("contact lost on `{feature}`: the held-back distance fell {:.1} mm within {:.1} mm of planned travel (a turned face explains at most a slow fall; B moved)", drop_m * 1e3, travel_m * 1e3)]
    ContactLost {
        /// The feature of B being slid on.
        feature: String,
        /// How far the held-back distance fell (m).
        drop_m: f64,
        /// Over how much planned travel (m).
        travel_m: f64,
    },
    /// A free move was stopped by its guard: something the model does not have is in the way.
    #[error("obstacle: the free move stopped ({stop}) at the tool plate ({:.3}, {:.3}, {:.3}) m", at_w[0], at_w[1], at_w[2])]
    Obstacle {
        /// The stop, for people.
        stop: String,
        /// Where the tool plate was sensed at the stop (m, world).
        at_w: [f64; 3],
    },
    /// An insertion stopped short of the feature of B it moves into, which the model places.
    #[error("jammed insertion: stopped {:.1} mm short of `{feature}` (at most {:.1} mm)", short_m * 1e3, limit_m * 1e3)]
    Jammed {
        /// The feature of B.
        feature: String,
        /// How far A's feature stopped from it (m).
        short_m: f64,
        /// `monitor.jam_m` (m).
        limit_m: f64,
    },
}

impl Fault {
    /// A short machine-readable name: encoder-jump, contact-lost, obstacle, jammed-insertion.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Fault::EncoderJump { .. } => "encoder-jump",
            Fault::ContactLost { .. } => "contact-lost",
            Fault::Obstacle { .. } => "obstacle",
            Fault::Jammed { .. } => "jammed-insertion",
        }
    }
}

/// The watch on one step's ticks: the encoder jump on every move, the contact on a slide.
pub(super) struct StepWatch<'a> {
    task: &'a Task,
    /// The most a joint reading may move in a tick (rad).
    jump_limit: f64,
    /// The last reading seen, carried over from the step before.
    pub(super) last_q: Option<Joints>,
    contact: Option<ContactWatch>,
    /// What the watch found.
    pub(super) found: Option<Fault>,
}

/// A slide's contact: where it is measured and how its held-back distance went.
struct ContactWatch {
    feature: String,
    /// The measuring point in the tool-plate frame (A's contact point at the start).
    point_e: Vector3<f64>,
    /// The face's outward normal in the world, as estimated.
    normal_w: Vector3<f64>,
    /// Held back by more than this (m): in contact.
    held_back: f64,
    /// A fall by more than this (m) within `travel` of planned travel: lost.
    drop: f64,
    travel: f64,
    start_w: Option<Vector3<f64>>,
    established: bool,
    /// (planned travel, held-back distance) within the last `travel`.
    window: VecDeque<(f64, f64)>,
}

impl<'a> StepWatch<'a> {
    /// The watch of `step`, planned from `x_wb`, measuring at `point_e` (tool-plate frame),
    /// the controller running at period `dt`; `last_q` is the last reading of the step before.
    pub(super) fn new(
        task: &'a Task,
        step: &Step,
        x_wb: &Pose,
        point_e: Vector3<f64>,
        contact_fraction: f64,
        dt: f64,
        last_q: Option<Joints>,
    ) -> StepWatch<'a> {
        let m = &task.monitor;
        let contact = (step.kind == StepKind::Slide && step.penetration > 0.0)
            .then(|| face_of(task, step))
            .flatten()
            .map(|(plane, _)| ContactWatch {
                feature: step.feature_b.clone().unwrap_or_default(),
                point_e,
                normal_w: x_wb.rotation * plane.normal.into_inner(),
                held_back: contact_fraction * step.penetration,
                drop: m.contact_drop_fraction * step.penetration,
                travel: m.contact_drop_travel_m,
                start_w: None,
                established: false,
                window: VecDeque::new(),
            });
        StepWatch {
            task,
            jump_limit: m.max_joint_speed * dt,
            last_q,
            contact,
            found: None,
        }
    }

    fn encoder(&mut self, q: &Joints) -> Option<Fault> {
        let prev = self.last_q.replace(*q)?;
        (0..DOF).find_map(|j| {
            let jump = q[j] - prev[j];
            (jump.abs() > self.jump_limit).then_some(Fault::EncoderJump {
                joint: j + 1,
                jump_rad: jump,
                limit_rad: self.jump_limit,
            })
        })
    }
}

impl ContactWatch {
    fn check(&mut self, task: &Task, r: &TickRecord) -> Option<Fault> {
        let at = |q: &Joints| {
            let f = fk_frame(&task.arm, q);
            f.r * self.point_e + f.p
        };
        let planned = at(&r.q_planned);
        let held = (at(&r.q) - planned).dot(&self.normal_w);
        let start = *self.start_w.get_or_insert(planned);
        let (drop_m, travel_m) = self.observe((planned - start).norm(), held)?;
        Some(Fault::ContactLost {
            feature: self.feature.clone(),
            drop_m,
            travel_m,
        })
    }

    /// One sample: `s` (m) of planned travel, the contact point held back `held` (m) from
    /// its plan along the face normal. Once in contact, a fall of more than `drop` from the
    /// largest held-back distance within the last `travel` of planned travel is a lost
    /// contact: returns the fall and the travel it took.
    fn observe(&mut self, s: f64, held: f64) -> Option<(f64, f64)> {
        self.established |= held > self.held_back;
        while self
            .window
            .front()
            .is_some_and(|(s0, _)| *s0 < s - self.travel)
        {
            self.window.pop_front();
        }
        self.window.push_back((s, held));
        if !self.established {
            return None;
        }
        let (s_max, d_max) = self
            .window
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("just pushed");
        (d_max - held > self.drop).then_some((d_max - held, s - s_max))
    }
}

impl TickWatch for StepWatch<'_> {
    fn fault(&mut self, r: &TickRecord) -> bool {
        if self.found.is_some() {
            return true;
        }
        self.found = self.encoder(&r.q);
        if self.found.is_none() {
            if let Some(c) = self.contact.as_mut() {
                self.found = c.check(self.task, r);
            }
        }
        self.found.is_some()
    }
}

/// The faults found from how a move ended: a free move's guard stop (an obstacle), an
/// insertion's stop short of its feature (jammed). The insertion is judged only once the
/// run has estimated B (`informed`): before that, the feature is where the nominal pose puts
/// it, whose error the monitor cannot bound (a part that lands on a groove's edge is the
/// model's error, not a jam).
pub(super) fn at_end(
    task: &Task,
    step: &Step,
    x_wb: &Pose,
    informed: bool,
    report: &FollowReport,
) -> Option<Fault> {
    let free = matches!(
        step.kind,
        StepKind::Approach | StepKind::Rotate | StepKind::Lift | StepKind::Place
    );
    let guard = matches!(
        report.stop,
        StopReason::PositionError { .. } | StopReason::Force { .. }
    );
    if free && guard {
        let p = fk(&task.arm, &report.final_state.q).translation.vector;
        return Some(Fault::Obstacle {
            stop: report.stop.to_string(),
            at_w: [p.x, p.y, p.z],
        });
    }
    // A `slide_to_stop` that estimates is the one that locates its feature (the back wall:
    // nothing before it bounds where that is), so its stop is no jam. An `insert` is judged
    // against the estimate before its own update, which it is there to refine: a cylinder
    // put down on B's top instead of into the groove is a jam whether or not the step then
    // reads the floor's height.
    if !(step.judged_for_jams() && guard && informed) {
        return None;
    }
    let short_m = stop_distance(task, step, x_wb, &report.final_state.q)?;
    (short_m > task.monitor.jam_m).then(|| Fault::Jammed {
        feature: step.feature_b.clone().unwrap_or_default(),
        short_m,
        limit_m: task.monitor.jam_m,
    })
}

/// How far A's feature is from the step's plane of B (outside positive), A sensed at `q`
/// and B at the estimate `x_wb`; `None` when the step's features give no distance.
fn stop_distance(task: &Task, step: &Step, x_wb: &Pose, q: &Joints) -> Option<f64> {
    let (plane, _) = face_of(task, step)?;
    let fa = task.feature_a(step.feature_a.as_deref()?)?;
    let x_ba = x_wb.inverse() * fk(&task.arm, q) * task.x_ea;
    feature_plane_distance(&fa.transformed(&x_ba), &plane)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cradle's slide: 1 cm planned penetration, contact beyond 3 mm held back, lost on a
    /// fall of 5 mm within 3 mm of travel.
    fn watch() -> ContactWatch {
        ContactWatch {
            feature: "side_face".into(),
            point_e: Vector3::zeros(),
            normal_w: Vector3::x(),
            held_back: 0.003,
            drop: 0.005,
            travel: 0.003,
            start_w: None,
            established: false,
            window: VecDeque::new(),
        }
    }

    /// Samples every 0.1 mm of planned travel over `length` (m), held back `held(s)`.
    fn slide(w: &mut ContactWatch, length: f64, held: impl Fn(f64) -> f64) -> Option<f64> {
        let n = (length / 1e-4).round() as usize;
        (0..=n).find_map(|k| {
            let s = k as f64 * 1e-4;
            w.observe(s, held(s)).map(|_| s)
        })
    }

    #[test]
    fn a_face_turned_away_loses_contact_slowly_and_is_no_fault() {
        // Pressed in over 5 mm, then a face turned 30 deg away: the held-back distance falls
        // by tan 30 deg a metre of travel until the part tracks its plan.
        for deg in [5.0f64, 15.0, 30.0, 45.0] {
            let t = deg.to_radians().tan();
            let held = |s: f64| {
                if s < 0.005 {
                    0.01 * s / 0.005
                } else {
                    (0.01 - (s - 0.005) * t).max(0.0)
                }
            };
            assert_eq!(slide(&mut watch(), 0.08, held), None, "{deg} deg");
        }
    }

    #[test]
    fn a_part_that_moves_away_is_found_within_the_travel() {
        // In contact at 1 cm, then from 40 mm on the arm springs through the penetration in
        // 1 mm of planned travel.
        let held = |s: f64| {
            if s < 0.04 {
                0.01
            } else {
                (0.01 - (s - 0.04) * 10.0).max(0.0)
            }
        };
        let found = slide(&mut watch(), 0.08, held).expect("a lost contact");
        assert!((0.04..0.0412).contains(&found), "found at {found}");
    }

    #[test]
    fn no_contact_no_loss() {
        // Never pressed in beyond the contact threshold: nothing to lose.
        assert_eq!(
            slide(&mut watch(), 0.08, |s| 0.0025 * (s * 300.0).sin()),
            None
        );
    }
}
