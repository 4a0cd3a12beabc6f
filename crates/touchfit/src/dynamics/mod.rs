//! Rigid-body dynamics of the arm from its link inertias: recursive Newton-Euler inverse
//! dynamics `tau = M(q) qdd + C(q, qd) qd + G(q)`, the gravity model `G_hat(q)` of Eq. 17,
//! the mass matrix, energies and forward dynamics.
//!
//! Model and data apart, as in Pinocchio: [`ArmDynamics`] is the immutable model (DH rows,
//! link inertias with any payload merged, gravity, armature), built once from an
//! [`ArmModel`]; the algorithms are free functions of `(&ArmDynamics, state)` in
//! [`rnea`] ([`inverse_dynamics`], [`gravity_torques`], [`coriolis_torques`],
//! [`mass_matrix`], [`forward_dynamics`], [`potential_energy`], [`kinetic_energy`]). The
//! configuration-dependent data they share are the link frames at `q`, composed by the
//! one DH loop of the kinematics ([`crate::kinematics::dh_chain_frames`]).
//!
//! Everything is computed in the world (shoulder) frame: the link frames come from forward
//! kinematics and every velocity, acceleration, force and moment is a world vector. That
//! costs a few rotations per link more than the body-frame formulation but keeps the
//! recursion short and easy to check. Joint i turns link i about the z axis of DH frame
//! i - 1 (frame 0 = world); link i's inertial data is given in DH frame i (the model file's
//! convention, [`LinkInertia`]).

mod rnea;

use crate::math::{Joints, DOF};
use crate::model::{ArmModel, DhRow, LinkInertia};
use nalgebra::{Matrix3, SMatrix, Vector3};

pub use rnea::{
    com_positions, coriolis_torques, forward_dynamics, gravity_torques, gravity_torques_at,
    inverse_dynamics, kinetic_energy, mass_matrix, potential_energy, rnea,
};

/// A 7x7 joint-space matrix (the mass matrix).
pub type JointMatrix = SMatrix<f64, DOF, DOF>;

/// Standard gravity (m/s^2).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// A rigid payload held by the tool plate (the held part A), merged into link 7.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the tool-plate frame e (= DH frame 7), metres.
    pub com_e: Vector3<f64>,
    /// Inertia about its centre of mass, axes of frame e (kg m^2); zeros for a point mass.
    pub inertia_e: Matrix3<f64>,
}

impl Payload {
    /// A point mass at `com_e` in the tool-plate frame.
    #[must_use]
    pub fn point_mass(mass: f64, com_e: Vector3<f64>) -> Payload {
        Payload {
            mass,
            com_e,
            inertia_e: Matrix3::zeros(),
        }
    }
}

/// Inertia of a point mass `m` at offset `r` from a reference point (parallel-axis term).
fn point_inertia(m: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    m * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
}

/// Combines two bodies' inertial data (same frame) into one.
fn merge(a: &LinkInertia, b: &LinkInertia) -> LinkInertia {
    let mass = a.mass + b.mass;
    if mass <= 0.0 {
        return LinkInertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: a.inertia + b.inertia,
        };
    }
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    // Parallel-axis theorem: each body's inertia moved from its own com to the joint com.
    let inertia = a.inertia
        + point_inertia(a.mass, &(a.com - com))
        + b.inertia
        + point_inertia(b.mass, &(b.com - com));
    LinkInertia { mass, com, inertia }
}

/// The dynamic model of the arm: DH table, link inertias (with any payload merged into
/// link 7), the gravity vector and the armature. Immutable once built; the algorithms of
/// this module take it by reference.
///
/// This is data derived from an [`ArmModel`] and is `Copy`; a controller keeps one as its
/// gravity model `G_hat` (Eq. 17), which need not equal the plant's true dynamics.
///
/// # Example
/// ```
/// use touchfit::{dynamics::{gravity_torques, ArmDynamics}, model::ArmModel, math::Joints};
/// let wam = ArmModel::wam();
/// let dynamics = ArmDynamics::new(&wam);
/// // Joint 1 turns about the vertical: gravity never loads it.
/// let q = Joints::from([0.3, 1.0, -0.5, 1.2, 0.0, 0.4, 0.0]);
/// let g = gravity_torques(&dynamics, &q);
/// assert!(g[0].abs() < 1e-12);
/// // The shoulder (joint 2) holds the forward-leaning arm: tens of N m.
/// assert!(g[1].abs() > 10.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmDynamics {
    /// DH rows, joint 1 first.
    pub dh: [DhRow; DOF],
    /// Link inertial data in DH frame i, link 1 first (link 7 includes the payload, if any).
    pub links: [LinkInertia; DOF],
    /// Gravitational acceleration in the world (shoulder) frame (m/s^2); default
    /// (0, 0, -9.81): the WAM stands upright on a table.
    pub gravity: Vector3<f64>,
    /// Reflected rotor inertia of each joint's motor and gearing (kg m^2), added to the
    /// diagonal of the mass matrix ("armature" in MuJoCo's terms). Zero by default: the
    /// model file has only link inertias. It does not change gravity torques.
    pub armature: Joints,
}

impl ArmDynamics {
    /// The model's dynamics with standard gravity along world -z and no payload.
    #[must_use]
    pub fn new(model: &ArmModel) -> ArmDynamics {
        ArmDynamics {
            dh: model.dh,
            links: model.links,
            gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
            armature: Joints::zeros(),
        }
    }

    /// The same dynamics under another gravity vector (world frame, m/s^2); zero turns
    /// gravity off (the gravity model then contributes nothing).
    #[must_use]
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> ArmDynamics {
        self.gravity = gravity;
        self
    }

    /// The same dynamics with reflected rotor inertias `armature` (kg m^2 per joint).
    #[must_use]
    pub fn with_armature(mut self, armature: Joints) -> ArmDynamics {
        self.armature = armature;
        self
    }

    /// The same dynamics with `payload` rigidly attached to the tool plate (added to link 7).
    #[must_use]
    pub fn with_payload(mut self, payload: &Payload) -> ArmDynamics {
        let p = LinkInertia {
            mass: payload.mass,
            com: payload.com_e,
            inertia: payload.inertia_e,
        };
        self.links[DOF - 1] = merge(&self.links[DOF - 1], &p);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn payload_merge_preserves_mass_and_first_moment() {
        let d0 = ArmDynamics::new(&ArmModel::wam());
        let d1 = d0.with_payload(&Payload {
            mass: 0.8,
            com_e: Vector3::new(0.01, -0.02, 0.09),
            inertia_e: Matrix3::from_diagonal(&Vector3::new(2e-3, 2.5e-3, 1e-3)),
        });
        let l0 = d0.links[6];
        let l1 = d1.links[6];
        assert!((l1.mass - (l0.mass + 0.8)).abs() < 1e-15);
        let moment = l0.com * l0.mass + Vector3::new(0.01, -0.02, 0.09) * 0.8;
        assert!((l1.com * l1.mass - moment).norm() < 1e-15);
        // The other links are untouched.
        assert_eq!(d0.links[..6], d1.links[..6]);
    }
}
