//! Ground truth of a simulation, for scoring and tests only.
//!
//! Nothing here is reachable through [`touchfit::robot::Robot`]: an executor or estimator handed a
//! `&mut dyn Robot` cannot see it. Evaluation code asks the simulator itself
//! ([`crate::SimRobot::truth`]) and compares estimates against it.

use nalgebra::Vector3;
use touchfit::math::{Joints, Pose, DOF};

/// An arm-side body in a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmBody {
    /// Link 1..=7 of the arm (its collision shape).
    Link(usize),
    /// The held part A.
    Held,
}

/// The environment side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Obstacle {
    /// The fixed part with this index in the scene's `parts`.
    Part(usize),
    /// The table.
    Table,
    /// The held part A once released ([`crate::SimRobot::release_held`]), touched by an arm
    /// link (the arm side of the contact).
    Held,
}

/// One contact point carrying force at the end of the last physics step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactTruth {
    /// Arm side.
    pub arm: ArmBody,
    /// Environment side.
    pub obstacle: Obstacle,
    /// Contact point in the world (m): the midpoint of the two surface points.
    pub point_w: Vector3<f64>,
    /// Unit contact normal in the world, pointing from the obstacle towards the arm.
    pub normal_w: Vector3<f64>,
    /// Normal force magnitude (N): the step's normal impulse over the step length.
    pub normal_force: f64,
    /// Total force (normal and friction) the obstacle exerts on the arm (N). The friction
    /// part takes its direction from the solver's last substep.
    pub force_on_arm: Vector3<f64>,
    /// Penetration depth at the last contact update (m); negative is a gap.
    pub penetration: f64,
}

/// A snapshot of the true state of the simulated world.
#[derive(Debug, Clone, PartialEq)]
pub struct SimTruth {
    /// Simulated time (s).
    pub time: f64,
    /// True joint positions (rad), before encoder quantisation and noise.
    pub q: Joints,
    /// True joint velocities (rad/s).
    pub qd: Joints,
    /// True poses of the link frames 1..7 in the world (DH frames; the last is `x_we`).
    pub link_poses: [Pose; DOF],
    /// True tool-plate pose.
    pub x_we: Pose,
    /// True pose of the held part, if any (`x_we * x_ea`).
    pub x_wa: Option<Pose>,
    /// Fixed parts: name and true pose `x_wb`.
    pub parts: Vec<(String, Pose)>,
    /// Contact points carrying force.
    pub contacts: Vec<ContactTruth>,
}

impl SimTruth {
    /// Total force the fixed part `part` exerts on the held part (N).
    #[must_use]
    pub fn held_force_from(&self, part: usize) -> Vector3<f64> {
        self.contacts
            .iter()
            .filter(|c| c.arm == ArmBody::Held && c.obstacle == Obstacle::Part(part))
            .map(|c| c.force_on_arm)
            .sum()
    }

    /// The contacts between the held part and fixed part `part`.
    pub fn held_contacts_with(&self, part: usize) -> impl Iterator<Item = &ContactTruth> {
        self.contacts
            .iter()
            .filter(move |c| c.arm == ArmBody::Held && c.obstacle == Obstacle::Part(part))
    }

    /// What the held part touches (after a release also the arm's links, as
    /// [`Obstacle::Held`] contacts), one entry per contact point.
    pub fn held_touches(&self) -> impl Iterator<Item = &ContactTruth> {
        self.contacts
            .iter()
            .filter(|c| c.arm == ArmBody::Held || c.obstacle == Obstacle::Held)
    }

    /// Whether any link (not the held part) touches anything.
    #[must_use]
    pub fn links_in_contact(&self) -> bool {
        self.contacts
            .iter()
            .any(|c| matches!(c.arm, ArmBody::Link(_)))
    }
}
