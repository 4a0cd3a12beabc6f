//! Scoring an assembly from the simulator's truth: where A ended in B's true frame against
//! the task's goal.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use touchfit::math::Pose;
use touchfit::task::AssemblyGoal;

/// How A ended against the goal, from the true poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Seat {
    /// Within the goal's tolerances.
    #[serde(skip)]
    pub seated: bool,
    /// Distance of A's origin from the goal position (m).
    pub position_error_m: f64,
    /// Angle between A's axis (its z) and the goal's (deg).
    pub axis_error_deg: f64,
    /// A's origin minus the goal position, along B's axes (m).
    pub error_b: [f64; 3],
}

/// Scores the true pose of A (`x_wa`) against `goal` in the true frame of B (`x_wb`). A's
/// rotation about its own z axis is free (the goal compares axes only).
#[must_use]
pub fn seat(goal: &AssemblyGoal, x_wa: &Pose, x_wb: &Pose) -> Seat {
    let x_ba = x_wb.inverse() * x_wa;
    let d = x_ba.translation.vector - goal.x_ba.translation.vector;
    let za = x_ba.rotation * Vector3::z();
    let zg = goal.x_ba.rotation * Vector3::z();
    let ang = za.angle(&zg);
    Seat {
        seated: d.norm() <= goal.position_tolerance && ang <= goal.axis_tolerance,
        position_error_m: d.norm(),
        axis_error_deg: ang.to_degrees(),
        error_b: [d.x, d.y, d.z],
    }
}

/// Why a run that completed every step did not seat.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NotSeated {
    /// A is not in the slot: its axis is more than twice the goal's tolerance off, or its
    /// origin more than 1 cm off along B's y (the cradle's table normal: A stuck on a rim).
    Jammed {
        /// Axis error (deg).
        axis_error_deg: f64,
        /// Height above the seat along B's y (m).
        height_m: f64,
    },
    /// In the slot but outside the position tolerance.
    Short {
        /// Distance from the seat (m).
        distance_m: f64,
        /// How far short of the back wall, along B's z (m).
        short_m: f64,
    },
}

/// Height above the seat along B's y beyond which A counts as jammed (m).
pub const JAM_HEIGHT_M: f64 = 0.01;

impl NotSeated {
    /// Classifies an unseated result (`None` when it is seated). The rule is the cradle's: B's
    /// y is the table normal and z runs along the groove towards the back wall.
    #[must_use]
    pub fn of(goal: &AssemblyGoal, s: &Seat) -> Option<NotSeated> {
        if s.seated {
            return None;
        }
        Some(
            if s.axis_error_deg > 2.0 * goal.axis_tolerance.to_degrees()
                || s.error_b[1].abs() > JAM_HEIGHT_M
            {
                NotSeated::Jammed {
                    axis_error_deg: s.axis_error_deg,
                    height_m: s.error_b[1],
                }
            } else {
                NotSeated::Short {
                    distance_m: s.position_error_m,
                    short_m: -s.error_b[2],
                }
            },
        )
    }
}

impl std::fmt::Display for NotSeated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            NotSeated::Jammed {
                axis_error_deg,
                height_m,
            } => write!(
                f,
                "jammed: not in the slot (axis {axis_error_deg:.1} deg off, {:.1} mm above the seat)",
                height_m * 1e3
            ),
            NotSeated::Short {
                distance_m,
                short_m,
            } => write!(
                f,
                "not seated: {:.1} mm from the seat ({:.1} mm short of the back wall)",
                distance_m * 1e3,
                short_m * 1e3
            ),
        }
    }
}

/// Translation error in the table plane (m) and the magnitude of the rotation about the
/// table normal (deg) between two poses of B.
#[must_use]
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let d = b.translation.vector - a.translation.vector;
    let dr = b.rotation * a.rotation.inverse();
    let yaw = dr.scaled_axis().z;
    ((d.x * d.x + d.y * d.y).sqrt(), yaw.to_degrees().abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// The cradle's goal: A's origin 1 mm below B's top face, 11 cm along the groove, A's
    /// axis along -z of B; 4 mm and 2 deg.
    fn cradle_goal(position_tolerance: f64) -> AssemblyGoal {
        AssemblyGoal {
            x_ba: Pose::from_parts(
                Translation3::new(0.0, -0.001, 0.11),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI),
            ),
            position_tolerance,
            axis_tolerance: 2f64.to_radians(),
        }
    }

    fn x_wb() -> Pose {
        Pose::from_parts(
            Translation3::new(0.4, 0.05, -0.01),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        )
    }

    /// A at the goal moved by `d_b` (in B's frame) and pitched by `pitch` about B's x.
    fn x_wa(goal: &AssemblyGoal, d_b: Vector3<f64>, pitch: f64) -> Pose {
        let x_ba = Pose::from_parts(
            Translation3::from(goal.x_ba.translation.vector + d_b),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch) * goal.x_ba.rotation,
        );
        x_wb() * x_ba
    }

    #[test]
    fn at_the_goal_it_is_seated_and_errors_vanish() {
        let g = cradle_goal(0.004);
        let s = seat(&g, &x_wa(&g, Vector3::zeros(), 0.0), &x_wb());
        assert!(s.seated);
        assert!(s.position_error_m < 1e-12 && s.axis_error_deg < 1e-6);
        assert_eq!(NotSeated::of(&g, &s), None);
        // Rotation about A's own axis is free.
        let spun = x_wa(&g, Vector3::zeros(), 0.0)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0);
        assert!(seat(&g, &spun, &x_wb()).seated);
    }

    #[test]
    fn three_millimetres_above_the_floor_is_not_seated_at_two_millimetres_tolerance() {
        let g = cradle_goal(0.002);
        let s = seat(&g, &x_wa(&g, Vector3::new(0.0, 0.003, 0.0), 0.0), &x_wb());
        assert!(!s.seated);
        assert!((s.error_b[1] - 0.003).abs() < 1e-12, "{:?}", s.error_b);
        // Not jammed (under 1 cm high, axis fine): short of the seat.
        assert!(matches!(
            NotSeated::of(&g, &s),
            Some(NotSeated::Short { .. })
        ));
        // The cradle task's own tolerance is 4 mm: the same pose counts as seated there
        // (the physical seat test of the honest-plant issue replaces this criterion).
        let g4 = cradle_goal(0.004);
        assert!(seat(&g4, &x_wa(&g4, Vector3::new(0.0, 0.003, 0.0), 0.0), &x_wb()).seated);
    }

    #[test]
    fn pitched_three_degrees_is_not_seated() {
        let g = cradle_goal(0.004);
        let s = seat(&g, &x_wa(&g, Vector3::zeros(), 3f64.to_radians()), &x_wb());
        assert!(!s.seated);
        assert!(
            (s.axis_error_deg - 3.0).abs() < 1e-9,
            "{}",
            s.axis_error_deg
        );
        // Within twice the axis tolerance and low: short, not jammed.
        assert!(matches!(
            NotSeated::of(&g, &s),
            Some(NotSeated::Short { .. })
        ));
        let s5 = seat(&g, &x_wa(&g, Vector3::zeros(), 5f64.to_radians()), &x_wb());
        let j = NotSeated::of(&g, &s5).unwrap();
        assert!(matches!(j, NotSeated::Jammed { .. }));
        assert!(
            j.to_string()
                .starts_with("jammed: not in the slot (axis 5.0 deg off, "),
            "{j}"
        );
    }

    #[test]
    fn stuck_on_the_rim_is_jammed_and_short_of_the_wall_is_short() {
        let g = cradle_goal(0.004);
        let high = seat(&g, &x_wa(&g, Vector3::new(0.0, 0.027, 0.0), 0.0), &x_wb());
        assert_eq!(
            NotSeated::of(&g, &high).unwrap().to_string(),
            "jammed: not in the slot (axis 0.0 deg off, 27.0 mm above the seat)"
        );
        let short = seat(&g, &x_wa(&g, Vector3::new(0.0, 0.0, -0.005), 0.0), &x_wb());
        assert_eq!(
            NotSeated::of(&g, &short).unwrap().to_string(),
            "not seated: 5.0 mm from the seat (5.0 mm short of the back wall)"
        );
    }

    #[test]
    fn pose_error_in_the_table_plane() {
        let a = x_wb();
        let mut b = a;
        b.translation.vector += Vector3::new(0.03, 0.04, 0.5);
        b.rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.1) * b.rotation;
        let (m, deg) = pose_error(&a, &b);
        assert!((m - 0.05).abs() < 1e-12);
        assert!((deg - 0.1f64.to_degrees()).abs() < 1e-9);
    }
}
