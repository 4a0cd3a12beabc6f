//! How far the arm's links stay from the table: the link outline (a capsule per link between
//! consecutive DH frame origins, as the simulator builds them) and its lowest point, and the
//! closest-IK solution that keeps every link a margin above the table.

use super::dh::Frame;
use super::fk::link_frames;
use super::ik::WamIk;
use super::search::{best_over_theta3, ClosestIk};
use crate::math::{manhattan, Joints, Pose, DOF};
use crate::model::ArmModel;

/// The arm's outline for clearance checks: link i (1-based) is a capsule of `radius[i-1]`
/// around the segment from the origin of DH frame i-1 (the base for link 1) to the origin of
/// frame i. A radius of 0 leaves that link out. For link 7 the simulator builds a cylinder
/// ending flush with the tool plate; the capsule contains it, so a capsule's clearance is a
/// lower bound of the cylinder's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkOutline {
    /// Radius per link (m), link 1 first.
    pub radius: [f64; DOF],
}

impl LinkOutline {
    /// The WAM's outline, rounded up from Barrett's drawings: the shoulder pieces (links 1
    /// and 2) sit at the shoulder, far above any table the arm reaches down to, and are left
    /// out; upper arm and elbow 5 cm, forearm 4.5 cm, wrist 4 cm, tool plate 4.5 cm.
    #[must_use]
    pub const fn wam() -> LinkOutline {
        LinkOutline {
            radius: [0.0, 0.0, 0.05, 0.05, 0.045, 0.04, 0.045],
        }
    }
}

impl Default for LinkOutline {
    fn default() -> Self {
        LinkOutline::wam()
    }
}

/// The lowest link of a configuration: which (1-based) and its clearance (m) above the plane
/// z = `table_z` (negative: the link's outline reaches below it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// The link, 1..=7.
    pub link: usize,
    /// Height of the link's lowest point above the table (m).
    pub distance: f64,
}

/// The lowest link of configuration `q` above the table plane z = `table_z` (world z up),
/// with the outline `outline`. `None` when every radius is 0.
#[must_use]
pub fn table_clearance(
    model: &ArmModel,
    q: &Joints,
    outline: &LinkOutline,
    table_z: f64,
) -> Option<Clearance> {
    clearance_of_frames(&link_frames(model, q), outline, table_z)
}

fn clearance_of_frames(
    frames: &[Frame; DOF],
    outline: &LinkOutline,
    table_z: f64,
) -> Option<Clearance> {
    let mut lowest: Option<Clearance> = None;
    let mut prev_z = 0.0_f64; // the base frame's origin: the world origin at the shoulder
    for (i, f) in frames.iter().enumerate() {
        let z = f.p.z;
        let r = outline.radius[i];
        if r > 0.0 {
            let d = prev_z.min(z) - r - table_z;
            if lowest.is_none_or(|c| d < c.distance) {
                lowest = Some(Clearance {
                    link: i + 1,
                    distance: d,
                });
            }
        }
        prev_z = z;
    }
    lowest
}

/// The space the arm's links keep from the table: the outline, the table plane z = `table_z`
/// (world z up) and the least clearance `margin` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableKeepout {
    /// The links' outline.
    pub outline: LinkOutline,
    /// World z of the table surface (m).
    pub table_z: f64,
    /// Least clearance between any link and the table (m).
    pub margin: f64,
}

impl TableKeepout {
    /// The lowest link of `q` ([`table_clearance`]).
    #[must_use]
    pub fn lowest(&self, model: &ArmModel, q: &Joints) -> Option<Clearance> {
        table_clearance(model, q, &self.outline, self.table_z)
    }

    /// Whether every link of `q` clears the table by the margin.
    #[must_use]
    pub fn clears(&self, model: &ArmModel, q: &Joints) -> bool {
        self.lowest(model, q)
            .is_none_or(|c| c.distance >= self.margin)
    }
}

/// Over the theta3 grid of spacing `step` and every IK branch, the solution for the tool-plate
/// pose `x_we` closest (Manhattan) to `reference` that `keepout` [clears](TableKeepout::clears);
/// `None` when no grid solution does.
#[must_use]
pub fn closest_clear_ik(
    model: &ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
    keepout: &TableKeepout,
) -> Option<ClosestIk> {
    // The largest score is the smallest Manhattan distance among the postures that clear.
    best_over_theta3(ik, x_we, reference, step, |q| {
        keepout.clears(model, q).then(|| -manhattan(q, reference))
    })
}

#[cfg(test)]
#[path = "clearance_tests.rs"]
mod tests;
