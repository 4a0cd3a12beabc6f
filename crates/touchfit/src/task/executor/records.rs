//! What an execution records: each step's outcome and each update of x_wb.

use crate::control::StopReason;
use crate::estimate::PoseDof;
use crate::math::Joints;
use crate::math::Pose;
use crate::task::{EstimatorKind, StepKind};
use nalgebra::Vector3;

/// A degree of freedom of B's pose that an update estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EstimatedDof {
    /// Translation along the contacted face's normal (m).
    NormalOffset,
    /// Rotation about the table normal (rad).
    TableYaw,
    /// One of B's six pose parameters in the mesh fit's convention (world-axis translations
    /// and rotations through B's origin; m or rad).
    Pose(PoseDof),
}

impl EstimatedDof {
    /// The short name used in reports: `t_n`, `rz`, or the mesh fit's `b.tx` ... `b.rz`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            EstimatedDof::NormalOffset => "t_n",
            EstimatedDof::TableYaw => "rz",
            EstimatedDof::Pose(d) => d.name(),
        }
    }

    /// Whether the DOF is a rotation (rad) rather than a translation (m).
    #[must_use]
    pub fn is_rotation(self) -> bool {
        match self {
            EstimatedDof::NormalOffset => false,
            EstimatedDof::TableYaw => true,
            EstimatedDof::Pose(d) => d.is_rotation(),
        }
    }
}

impl std::fmt::Display for EstimatedDof {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One update of x_wb after an exploratory step.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateRecord {
    /// The step whose data were used.
    pub step: String,
    /// The estimator.
    pub estimator: EstimatorKind,
    /// x_wb after the update.
    pub x_wb: Pose,
    /// Standard deviation per updated DOF (m for translations, rad for rotations): the
    /// total, the root sum of squares of [`sigma_statistical`](Self::sigma_statistical)
    /// and [`sigma_systematic`](Self::sigma_systematic).
    pub sigma: Vec<(EstimatedDof, f64)>,
    /// The statistical part, from the data alone: the least-squares covariance widened for
    /// correlated residuals (plane-yaw), or the spread of the reading before the stop
    /// (contact-translation). It assumes the model (DH table, grasp) exact.
    pub sigma_statistical: Vec<(EstimatedDof, f64)>,
    /// The systematic part: the task's declared calibration and grasp ranges
    /// ([`Calibration`](crate::task::Calibration)) propagated to the DOF through the same
    /// estimate on the same sensed joints; 0 when the task declares none.
    pub sigma_systematic: Vec<(EstimatedDof, f64)>,
    /// Contact points used (world, m).
    pub contact_points: Vec<Vector3<f64>>,
    /// The sensed joints of the contact poses the update used, for the mesh estimator
    /// (every later mesh step fits them again with its own); empty for the others.
    pub contact_joints: Vec<Joints>,
    /// RMS residual of the fit (m), 0 for single-contact updates.
    pub rms_m: f64,
    /// The mean Eq. 22 force over the last 50 ms of the step (world, N; the force the arm
    /// exerts), `None` when no tick had one.
    pub stop_force_w: Option<Vector3<f64>>,
    /// Angle between that force and the push into the step's feature of B as this update
    /// places it (rad), `None` without a force or a plane.
    pub force_angle_rad: Option<f64>,
    /// How far A's touching point still moved into the assumed face over the last 0.2 s
    /// before a contact stop (sensed, along the face's inward normal, m): about zero when
    /// that face stopped A end-on, millimetres when A dragged on against something else
    /// while the arm fell behind its plan. `None` for estimators that read no single stop.
    pub stop_travel_m: Option<f64>,
    /// Wall time of the estimate (s: the fit, its sigmas and the systematic refits, after
    /// the step; never in the control loop). Not part of the results' identity.
    pub wall_s: f64,
}

impl UpdateRecord {
    /// The sigma of one DOF, if this update estimated it.
    #[must_use]
    pub fn sigma_of(&self, dof: EstimatedDof) -> Option<f64> {
        find(&self.sigma, dof)
    }

    /// The statistical part of the sigma of one DOF.
    #[must_use]
    pub fn sigma_statistical_of(&self, dof: EstimatedDof) -> Option<f64> {
        find(&self.sigma_statistical, dof)
    }

    /// The systematic part of the sigma of one DOF.
    #[must_use]
    pub fn sigma_systematic_of(&self, dof: EstimatedDof) -> Option<f64> {
        find(&self.sigma_systematic, dof)
    }
}

fn find(list: &[(EstimatedDof, f64)], dof: EstimatedDof) -> Option<f64> {
    list.iter().find(|(d, _)| *d == dof).map(|(_, s)| *s)
}

/// What happened in one step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step name.
    pub name: String,
    /// Kind.
    pub kind: StepKind,
    /// Robot time at the start (s).
    pub t_start: f64,
    /// Robot time at the end (s).
    pub t_end: f64,
    /// Control ticks run.
    pub samples: usize,
    /// Why the move ended.
    pub stop: StopReason,
    /// Largest Eq. 32 error while tracking (m).
    pub max_position_error: f64,
    /// Knots of the Cartesian path.
    pub knots: usize,
}
