//! Letting go of the held part: the hand opens and A becomes a free rigid body with its own
//! mass and inertia, moving on with the velocity the tool plate gave it. What happens to it
//! afterwards is the simulator's physics alone (the physical seat test of the honest-plant
//! issue: A must come to rest in the groove by itself).

use super::SimRobot;
use crate::convert::{pose_to_g, vec_from_g, vec_to_g};
use crate::error::SimError;
use ::nalgebra::Vector3;
use rapier3d_f64::prelude::*;
use touchfit::math::DOF;

impl SimRobot {
    /// Releases the held part A: its collider leaves link 7 for a new dynamic body at its
    /// current pose, with the velocity of link 7 at that place, the part's mass (the plant's
    /// true mass) at its (true) centre of mass and the inertia of its shape; link 7 loses the
    /// part's mass. From then on [`SimRobot::truth`] reports A's free pose and its contacts
    /// with the arm's links (as [`crate::Obstacle::Held`]).
    ///
    /// Errors when nothing is held, when A was released already, or when A is massless (a
    /// free body needs a mass: give the held part one).
    pub fn release_held(&mut self) -> Result<(), SimError> {
        let refuse = |reason: &str| SimError::BadSetting {
            name: "held".into(),
            value: 0.0,
            reason: reason.into(),
        };
        let (Some((ch, x_ea)), Some(info)) = (self.held, self.release) else {
            return Err(refuse("nothing is held: there is no part to release"));
        };
        if self.released.is_some() {
            return Err(refuse("the held part was released already"));
        }
        if !(info.mass > 0.0 && info.mass.is_finite()) {
            return Err(SimError::BadSetting {
                name: "held.mass".into(),
                value: info.mass,
                reason: "must be positive for the part to be released as a free body".into(),
            });
        }
        // Link 7's velocity is rapier's body velocity, which lags after steps by the chain.
        self.unpark();
        let link7 = self.bodies[DOF];
        let (x_w7, v7, w7) = {
            let b = &self.world.bodies[link7];
            (*b.position(), b.linvel(), b.angvel())
        };
        let x_e_a = pose_to_g(&x_ea);
        let x_wa = x_w7 * x_e_a;
        // The shape's own placement in A's frame (a cylinder is turned onto z).
        let local = {
            let c = &self.world.colliders[ch];
            let in_link = c
                .position_wrt_parent()
                .copied()
                .unwrap_or(rapier3d_f64::math::Pose::IDENTITY);
            x_e_a.inverse() * in_link
        };
        let shape_props = self.world.colliders[ch].shape().mass_properties(1.0);
        let mut props = shape_props.transform_by(&local);
        props.set_mass(info.mass, true);
        props.local_com += vec_to_g(&info.com_a);
        // Velocity of link 7 at A's centre of mass.
        let com_w = x_wa * props.local_com;
        let v = v7 + w7.cross(com_w - x_w7.translation);
        let body = RigidBodyBuilder::dynamic()
            .pose(x_wa)
            .linvel(v)
            .angvel(w7)
            .additional_mass_properties(props)
            .can_sleep(false)
            .soft_ccd_prediction(info.soft_ccd_prediction)
            .build();
        let bh = self.world.bodies.insert(body);
        self.world
            .colliders
            .set_parent(ch, Some(bh), &mut self.world.bodies);
        if let Some(c) = self.world.colliders.get_mut(ch) {
            c.set_position_wrt_parent(local);
        }
        self.world.bodies[link7].set_additional_mass_properties(info.link7_bare, true);
        self.released = Some(bh);
        Ok(())
    }

    /// Whether the held part has been released.
    #[must_use]
    pub fn held_released(&self) -> bool {
        self.released.is_some()
    }

    /// The released part's linear velocity at its centre of mass (m/s) and its angular
    /// velocity (rad/s), in the world; `None` before a release. Truth: for scoring only.
    #[must_use]
    pub fn released_velocity(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.released.map(|b| {
            let body = &self.world.bodies[b];
            (vec_from_g(body.linvel()), vec_from_g(body.angvel()))
        })
    }
}
