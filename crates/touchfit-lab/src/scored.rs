//! The simulator seen as a plain `Robot` by the executor, with the truth recorded beside it
//! for scoring: the peak contact force between the parts, the first contact of each kind,
//! and truth.csv's rows.

use crate::logs::{TruthRow, TruthWriter};
use nalgebra::{Point3, Vector3};
use serde::Serialize;
use touchfit::math::{Joints, Pose};
use touchfit::robot::{Robot, RobotError, RobotState};
use touchfit_sim::{ArmBody, ContactTruth, Obstacle, SimTruth, SimWorld};

/// The kind of a contact in the simulator's truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// The held part with B.
    HeldWithFixed,
    /// The held part with the table.
    HeldWithTable,
    /// An arm link with B.
    LinkWithFixed,
    /// An arm link with the table.
    LinkWithTable,
    /// An arm link with the held part after its release (not seen while the hand holds it).
    LinkWithReleased,
}

impl ContactKind {
    /// The kind of a contact.
    #[must_use]
    pub fn of(c: &ContactTruth) -> ContactKind {
        match (c.arm, c.obstacle) {
            (ArmBody::Held, Obstacle::Part(_)) => ContactKind::HeldWithFixed,
            (ArmBody::Held, Obstacle::Table) => ContactKind::HeldWithTable,
            (ArmBody::Link(_), Obstacle::Part(_)) => ContactKind::LinkWithFixed,
            (ArmBody::Link(_), Obstacle::Table) => ContactKind::LinkWithTable,
            (_, Obstacle::Held) => ContactKind::LinkWithReleased,
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The first time (s) of each kind of contact in a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct FirstContacts {
    /// The held part with B.
    pub held_part_with_static_part: Option<f64>,
    /// The held part with the table.
    pub held_part_with_table: Option<f64>,
    /// An arm link with B.
    pub arm_link_with_static_part: Option<f64>,
    /// An arm link with the table.
    pub arm_link_with_table: Option<f64>,
}

/// What a [`Scored`] world has recorded up to a tick.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct SoFar {
    peak_force: f64,
    first: [Option<f64>; 5],
}

/// Periods between rows of truth.csv (50 Hz at the 500 Hz control rate).
pub const TRUTH_EVERY: usize = 10;

/// The simulator wrapped for scoring. The executor sees it as a plain [`Robot`].
pub struct Scored<'w> {
    /// The simulated world (any engine's).
    pub sim: Box<dyn SimWorld>,
    /// Largest contact force between the parts so far (N).
    pub peak_force: f64,
    first: [Option<f64>; 5],
    truth_log: Option<TruthLog<'w>>,
}

impl std::fmt::Debug for Scored<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scored")
            .field("peak_force", &self.peak_force)
            .field("first", &self.first)
            .finish_non_exhaustive()
    }
}

/// truth.csv's writer and what it needs to express A in B's true frame.
struct TruthLog<'w> {
    w: &'w mut TruthWriter,
    x_aac: Pose,
    x_wb: Pose,
    ticks: usize,
}

impl<'w> Scored<'w> {
    /// Wraps `sim`; with `truth_log`, writes truth.csv rows every [`TRUTH_EVERY`] periods with
    /// A (its centroid frame `x_aac` taken back to A's frame) in B's true frame `x_wb`.
    #[must_use]
    pub fn new(
        sim: Box<dyn SimWorld>,
        truth_log: Option<(&'w mut TruthWriter, Pose, Pose)>,
    ) -> Self {
        Scored {
            sim,
            peak_force: 0.0,
            first: [None; 5],
            truth_log: truth_log.map(|(w, x_aac, x_wb)| TruthLog {
                w,
                x_aac,
                x_wb,
                ticks: 0,
            }),
        }
    }

    /// What the wrapper has recorded so far (peak force, first contacts), for a fork of the
    /// world to carry on from.
    pub(crate) fn so_far(&self) -> SoFar {
        SoFar {
            peak_force: self.peak_force,
            first: self.first,
        }
    }

    /// Carries on from what an earlier wrapper of this world's past recorded.
    pub(crate) fn carry_on(&mut self, so_far: SoFar) {
        self.peak_force = so_far.peak_force;
        self.first = so_far.first;
    }

    /// The first contact of each kind.
    #[must_use]
    pub fn first_contacts(&self) -> FirstContacts {
        FirstContacts {
            held_part_with_static_part: self.first[ContactKind::HeldWithFixed.index()],
            held_part_with_table: self.first[ContactKind::HeldWithTable.index()],
            arm_link_with_static_part: self.first[ContactKind::LinkWithFixed.index()],
            arm_link_with_table: self.first[ContactKind::LinkWithTable.index()],
        }
    }
}

impl TruthLog<'_> {
    fn record(&mut self, t: &SimTruth) {
        self.ticks += 1;
        if !self.ticks.is_multiple_of(TRUTH_EVERY) {
            return;
        }
        let Some(x_wac) = t.x_wa else { return };
        let x_ba = self.x_wb.inverse() * x_wac * self.x_aac.inverse();
        let mut force = [0.0; 5];
        // The held part's strongest contact with B, in B's frame.
        let mut strongest: Option<(f64, Vector3<f64>)> = None;
        for c in &t.contacts {
            let kind = ContactKind::of(c);
            if kind == ContactKind::HeldWithFixed
                && strongest.is_none_or(|(fmax, _)| c.normal_force > fmax)
            {
                strongest = Some((c.normal_force, c.point_w));
            }
            force[kind.index()] += c.normal_force;
        }
        self.w.row(&TruthRow {
            time: t.time,
            a_b: x_ba.translation.vector,
            axis_b: x_ba.rotation * Vector3::z(),
            force_ab_n: force[ContactKind::HeldWithFixed.index()],
            force_link_b_n: force[ContactKind::LinkWithFixed.index()],
            force_link_table_n: force[ContactKind::LinkWithTable.index()],
            force_a_table_n: force[ContactKind::HeldWithTable.index()],
            contact_b: strongest
                .map(|(_, c_w)| self.x_wb.inverse_transform_point(&Point3::from(c_w)).coords),
        });
    }
}

impl Robot for Scored<'_> {
    fn period(&self) -> f64 {
        self.sim.period()
    }
    fn state(&self) -> RobotState {
        self.sim.state()
    }
    fn apply_torques(&mut self, tau: &Joints) -> Result<RobotState, RobotError> {
        let s = self.sim.apply_torques(tau)?;
        let t = self.sim.truth();
        self.peak_force = self.peak_force.max(t.held_force_from(0).norm());
        for c in &t.contacts {
            self.first[ContactKind::of(c).index()].get_or_insert(t.time);
        }
        if let Some(l) = self.truth_log.as_mut() {
            l.record(&t);
        }
        Ok(s)
    }
}
