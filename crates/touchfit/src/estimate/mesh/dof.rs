//! The mesh fit's parameters: which of the 12 pose DOFs are free, and the poses they give.

use nalgebra::{DVector, Translation3, UnitQuaternion, Vector3};

use crate::estimate::EstimateError;
use crate::math::Pose;

/// One of the 12 pose parameters a mesh fit may free (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PoseDof {
    /// B translation along world x.
    BTx,
    /// B translation along world y.
    BTy,
    /// B translation along world z.
    BTz,
    /// B rotation about world x (through B's origin).
    BRx,
    /// B rotation about world y.
    BRy,
    /// B rotation about world z.
    BRz,
    /// A translation along E's x (the grasp `x_ea`).
    ATx,
    /// A translation along E's y.
    ATy,
    /// A translation along E's z.
    ATz,
    /// A rotation about E's x (through A's origin).
    ARx,
    /// A rotation about E's y.
    ARy,
    /// A rotation about E's z.
    ARz,
}

impl PoseDof {
    /// All twelve, in order.
    pub const ALL: [PoseDof; 12] = [
        PoseDof::BTx,
        PoseDof::BTy,
        PoseDof::BTz,
        PoseDof::BRx,
        PoseDof::BRy,
        PoseDof::BRz,
        PoseDof::ATx,
        PoseDof::ATy,
        PoseDof::ATz,
        PoseDof::ARx,
        PoseDof::ARy,
        PoseDof::ARz,
    ];

    /// The name used in estimates and files: "b.tx" ... "a.rz".
    #[must_use]
    pub fn name(self) -> &'static str {
        [
            "b.tx", "b.ty", "b.tz", "b.rx", "b.ry", "b.rz", "a.tx", "a.ty", "a.tz", "a.rx", "a.ry",
            "a.rz",
        ][self.index()]
    }

    /// Parses "b.tx" ... "a.rz".
    pub fn parse(s: &str) -> Result<PoseDof, EstimateError> {
        PoseDof::ALL
            .iter()
            .copied()
            .find(|d| d.name() == s)
            .ok_or_else(|| {
                EstimateError::Invalid(format!(
                    "unknown DOF {s:?} (expected b.tx, b.ty, b.tz, b.rx, b.ry, b.rz or the same with a.)"
                ))
            })
    }

    /// Position in [`PoseDof::ALL`] (the order of [`full_params`]).
    pub(crate) fn index(self) -> usize {
        PoseDof::ALL.iter().position(|d| *d == self).unwrap_or(0)
    }

    /// The unit axis of the DOF: world axes for B's, E's for A's.
    #[must_use]
    pub fn axis(self) -> nalgebra::Vector3<f64> {
        let mut v = nalgebra::Vector3::zeros();
        v[self.index() % 3] = 1.0;
        v
    }

    /// Whether this is a rotation (radians) rather than a translation (metres).
    #[must_use]
    pub fn is_rotation(self) -> bool {
        matches!(self.index() % 6, 3..=5)
    }
}

/// All twelve corrections (in the order of [`PoseDof::ALL`]) for the free DOFs' `params`,
/// zero where not free.
pub(crate) fn full_params(free: &[PoseDof], params: &DVector<f64>) -> [f64; 12] {
    let mut v = [0.0; 12];
    for (k, d) in free.iter().enumerate() {
        v[d.index()] = params[k];
    }
    v
}

/// The poses `(x_wb, x_ea)` for parameter corrections `params` of the free DOFs `free`.
#[must_use]
pub fn poses_from_params(
    x_wb0: &Pose,
    x_ea0: &Pose,
    free: &[PoseDof],
    params: &DVector<f64>,
) -> (Pose, Pose) {
    let v = full_params(free, params);
    let apply = |x0: &Pose, o: usize| {
        let dt = Vector3::new(v[o], v[o + 1], v[o + 2]);
        let dr = UnitQuaternion::from_scaled_axis(Vector3::new(v[o + 3], v[o + 4], v[o + 5]));
        Pose::from_parts(
            Translation3::from(x0.translation.vector + dt),
            dr * x0.rotation,
        )
    };
    (apply(x_wb0, 0), apply(x_ea0, 6))
}
