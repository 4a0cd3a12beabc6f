//! Cartesian paths of tool-plate poses x_we (dissertation 3.2): knots given directly or
//! built from task-level primitives, with a maximum linear and angular step between knots.
//!
//! Poses are interpolated with linear position and slerp rotation, so that translation and
//! rotation stay synchronised along a segment (the property 3.2.3 keeps when it rescales
//! time).

use super::{pose_is_finite, positive, PathError};
use crate::math::{rotation_angle_between, Pose};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// Largest step between consecutive knots. Small steps keep consecutive IK solutions close
/// (the locality 3.2.1 relies on) and the joint-space interpolation of Eq. 26 close to the
/// Cartesian segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// Largest translation between knots (m).
    pub linear: f64,
    /// Largest rotation between knots (rad).
    pub angular: f64,
}

impl Default for StepLimits {
    /// 5 mm and 0.02 rad (about 1.1 deg): 17 knots over the 8 cm exploratory slide.
    fn default() -> Self {
        StepLimits {
            linear: 0.005,
            angular: 0.02,
        }
    }
}

impl StepLimits {
    fn validated(&self) -> Result<StepLimits, PathError> {
        positive("step linear limit", self.linear)?;
        positive("step angular limit", self.angular)?;
        Ok(*self)
    }
}

/// The pose a fraction `s` (0 = `a`, 1 = `b`) of the way from `a` to `b`: linear in
/// position, slerp in rotation (the shorter way round).
#[must_use]
pub fn interpolate_pose(a: &Pose, b: &Pose, s: f64) -> Pose {
    let p = a.translation.vector.lerp(&b.translation.vector, s);
    // slerp fails only for antipodal quaternions (a half turn apart); there any great
    // circle is shortest, so fall back to the normalised lerp.
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-12)
        .unwrap_or_else(|| a.rotation.nlerp(&b.rotation, s));
    Isometry3::from_parts(Translation3::from(p), r)
}

/// Number of equal segments the step from `a` to `b` needs so that none exceeds `limits`
/// (at least 1).
#[must_use]
pub fn segment_count(a: &Pose, b: &Pose, limits: &StepLimits) -> usize {
    let dp = (b.translation.vector - a.translation.vector).norm();
    let phi = rotation_angle_between(
        a.rotation.to_rotation_matrix().matrix(),
        b.rotation.to_rotation_matrix().matrix(),
    );
    // The tiny relative slack keeps an exact multiple of the step from gaining a segment
    // through rounding.
    let n = (dp / limits.linear).max(phi / limits.angular) * (1.0 - 1e-12);
    (n.ceil() as usize).max(1)
}

/// A path of tool-plate poses `x_we`, first knot first; the last knot is the goal T_G.
#[derive(Debug, Clone, PartialEq)]
pub struct CartesianPath {
    knots: Vec<Pose>,
}

impl CartesianPath {
    /// A path through the given knots (at least one, all finite).
    pub fn from_knots(knots: Vec<Pose>) -> Result<CartesianPath, PathError> {
        if knots.is_empty() {
            return Err(PathError::TooFewKnots { found: 0, min: 1 });
        }
        if let Some(k) = knots.iter().position(|x| !pose_is_finite(x)) {
            return Err(PathError::NonFiniteKnot { knot: k });
        }
        Ok(CartesianPath { knots })
    }

    /// Translation of the tool plate by `delta_w` (world frame), orientation held: the
    /// exploratory slide of 3.2 and 4.5. Moving the held part rigidly by `delta_w` moves the
    /// tool plate by the same vector.
    pub fn straight(
        start: &Pose,
        delta_w: &Vector3<f64>,
        limits: &StepLimits,
    ) -> Result<CartesianPath, PathError> {
        let end = Isometry3::from_parts(
            Translation3::from(start.translation.vector + delta_w),
            start.rotation,
        );
        Self::from_knots(vec![*start, end])?.densified(limits)
    }

    /// Slide by `distance` (m) along `direction_w` projected onto the plane with normal
    /// `normal_w`, orientation held: a compliant move keeping a face contact.
    pub fn slide_on_plane(
        start: &Pose,
        normal_w: &Vector3<f64>,
        direction_w: &Vector3<f64>,
        distance: f64,
        limits: &StepLimits,
    ) -> Result<CartesianPath, PathError> {
        let n = Unit::try_new(*normal_w, 1e-12).ok_or(PathError::Degenerate {
            what: "slide plane normal",
        })?;
        let d = direction_w - n.into_inner() * n.dot(direction_w);
        let d = Unit::try_new(d, 1e-9 * direction_w.norm().max(1e-300)).ok_or(
            PathError::Degenerate {
                what: "slide direction (parallel to the plane normal)",
            },
        )?;
        if !distance.is_finite() {
            return Err(PathError::BadParameter {
                name: "slide distance",
                value: distance,
            });
        }
        Self::straight(start, &(d.into_inner() * distance), limits)
    }

    /// Rotation of the tool plate by `angle` (rad) about the world axis `axis_w` through the
    /// world point `point_w` (e.g. about an edge of the held part in contact): every knot is
    /// `Rot(point, axis, s * angle) * start`.
    pub fn rotate_about_axis(
        start: &Pose,
        point_w: &Vector3<f64>,
        axis_w: &Vector3<f64>,
        angle: f64,
        limits: &StepLimits,
    ) -> Result<CartesianPath, PathError> {
        let limits = limits.validated()?;
        let axis = Unit::try_new(*axis_w, 1e-12).ok_or(PathError::Degenerate {
            what: "rotation axis",
        })?;
        if !angle.is_finite() || !point_w.iter().all(|v| v.is_finite()) {
            return Err(PathError::BadParameter {
                name: "rotation angle or point",
                value: angle,
            });
        }
        let radius = {
            let r = start.translation.vector - point_w;
            (r - axis.into_inner() * axis.dot(&r)).norm()
        };
        // The tool plate moves on an arc of length radius * angle: bound both steps.
        let n_ang = (angle.abs() / limits.angular * (1.0 - 1e-12)).ceil();
        let n_lin = (radius * angle.abs() / limits.linear * (1.0 - 1e-12)).ceil();
        let n = (n_ang.max(n_lin) as usize).max(1);
        let knots = (0..=n)
            .map(|k| {
                let a = angle * k as f64 / n as f64;
                let rot = UnitQuaternion::from_axis_angle(&axis, a);
                // x' = T(p) R T(-p) x
                let about = Isometry3::from_parts(Translation3::from(*point_w), rot)
                    * Isometry3::from_parts(
                        Translation3::from(-point_w),
                        UnitQuaternion::identity(),
                    );
                about * start
            })
            .collect();
        Self::from_knots(knots)
    }

    /// The same path with knots inserted (by [`interpolate_pose`]) so that no step exceeds
    /// `limits`. Existing knots are kept exactly.
    pub fn densified(&self, limits: &StepLimits) -> Result<CartesianPath, PathError> {
        let limits = limits.validated()?;
        let mut out = Vec::with_capacity(self.knots.len());
        out.push(self.knots[0]);
        for w in self.knots.windows(2) {
            let n = segment_count(&w[0], &w[1], &limits);
            for k in 1..n {
                out.push(interpolate_pose(&w[0], &w[1], k as f64 / n as f64));
            }
            out.push(w[1]);
        }
        Ok(CartesianPath { knots: out })
    }

    /// This path followed by `next`; `next`'s first knot is dropped when it repeats this
    /// path's last knot (within 1e-12 m and rad).
    #[must_use]
    pub fn then(mut self, next: &CartesianPath) -> CartesianPath {
        let last = self.knots[self.knots.len() - 1];
        let first = next.knots[0];
        let same = (last.translation.vector - first.translation.vector).norm() < 1e-12
            && last.rotation.angle_to(&first.rotation) < 1e-12;
        let skip = usize::from(same);
        self.knots.extend_from_slice(&next.knots[skip..]);
        self
    }

    /// The knots, first to goal.
    #[must_use]
    pub fn knots(&self) -> &[Pose] {
        &self.knots
    }

    /// Number of knots.
    #[must_use]
    pub fn len(&self) -> usize {
        self.knots.len()
    }

    /// Always false: a path has at least one knot.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.knots.is_empty()
    }

    /// The goal knot T_G (the last).
    #[must_use]
    pub fn goal(&self) -> &Pose {
        &self.knots[self.knots.len() - 1]
    }

    /// Largest translation and rotation between consecutive knots (m, rad).
    #[must_use]
    pub fn max_steps(&self) -> (f64, f64) {
        self.knots.windows(2).fold((0.0, 0.0), |(l, a), w| {
            let dp = (w[1].translation.vector - w[0].translation.vector).norm();
            let phi = w[0].rotation.angle_to(&w[1].rotation);
            (l.max(dp), a.max(phi))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pose_from_translation_axis_angle;

    fn start() -> Pose {
        pose_from_translation_axis_angle(&Vector3::new(0.5, 0.1, 0.2), &Vector3::new(0.0, 3.0, 0.4))
    }

    #[test]
    fn straight_slide_has_equal_steps_within_limits() {
        let lim = StepLimits::default();
        let p = CartesianPath::straight(&start(), &Vector3::new(0.08, 0.0, 0.0), &lim).unwrap();
        // 8 cm in 5 mm steps: exactly 16 segments.
        assert_eq!(p.len(), 17);
        let (l, a) = p.max_steps();
        assert!((l - 0.005).abs() < 1e-12 && a < 1e-12, "{l} {a}");
        let d = p.goal().translation.vector - start().translation.vector;
        assert!((d - Vector3::new(0.08, 0.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn slide_projects_the_direction_onto_the_plane() {
        let lim = StepLimits::default();
        let n = Vector3::new(0.0, 0.0, 1.0);
        let p =
            CartesianPath::slide_on_plane(&start(), &n, &Vector3::new(1.0, 1.0, 3.0), 0.05, &lim)
                .unwrap();
        let d = p.goal().translation.vector - start().translation.vector;
        assert!(d.z.abs() < 1e-15 && (d.norm() - 0.05).abs() < 1e-12);
        assert!((d.x - d.y).abs() < 1e-15);
        assert_eq!(
            CartesianPath::slide_on_plane(&start(), &n, &n, 0.05, &lim),
            Err(PathError::Degenerate {
                what: "slide direction (parallel to the plane normal)"
            })
        );
    }

    #[test]
    fn rotation_keeps_the_distance_to_the_axis_and_bounds_both_steps() {
        let lim = StepLimits {
            linear: 0.004,
            angular: 0.05,
        };
        let c = Vector3::new(0.5, 0.0, 0.0);
        let axis = Vector3::new(0.0, 1.0, 1.0);
        let p = CartesianPath::rotate_about_axis(&start(), &c, &axis, 0.7, &lim).unwrap();
        let (l, a) = p.max_steps();
        assert!(l <= 0.004 + 1e-12 && a <= 0.05 + 1e-12, "{l} {a}");
        let u = axis.normalize();
        let r0 = start().translation.vector - c;
        let rad0 = (r0 - u * u.dot(&r0)).norm();
        for x in p.knots() {
            let r = x.translation.vector - c;
            assert!(((r - u * u.dot(&r)).norm() - rad0).abs() < 1e-12);
            // The component along the axis is invariant.
            assert!((u.dot(&r) - u.dot(&r0)).abs() < 1e-12);
        }
        // The goal is rotated by exactly 0.7 rad relative to the start.
        assert!((p.goal().rotation.angle_to(&start().rotation) - 0.7).abs() < 1e-12);
    }

    #[test]
    fn densify_keeps_knots_and_interpolation_is_synchronised() {
        let a = start();
        let b = pose_from_translation_axis_angle(
            &Vector3::new(0.55, 0.1, 0.25),
            &Vector3::new(0.3, 2.8, 0.4),
        );
        let lim = StepLimits {
            linear: 0.01,
            angular: 0.03,
        };
        let p = CartesianPath::from_knots(vec![a, b])
            .unwrap()
            .densified(&lim)
            .unwrap();
        assert_eq!(p.knots()[0], a);
        assert_eq!(*p.goal(), b);
        let n = segment_count(&a, &b, &lim);
        assert_eq!(p.len(), n + 1);
        // Each interpolated knot is the same fraction of the way in position and in angle.
        let dp = (b.translation.vector - a.translation.vector).norm();
        let phi = a.rotation.angle_to(&b.rotation);
        for (k, x) in p.knots().iter().enumerate() {
            let s = k as f64 / n as f64;
            assert!(((x.translation.vector - a.translation.vector).norm() - s * dp).abs() < 1e-12);
            assert!((a.rotation.angle_to(&x.rotation) - s * phi).abs() < 1e-9);
        }
        let (l, g) = p.max_steps();
        assert!(l <= 0.01 + 1e-12 && g <= 0.03 + 1e-12);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            CartesianPath::from_knots(vec![]),
            Err(PathError::TooFewKnots { found: 0, min: 1 })
        );
        let mut bad = start();
        bad.translation.vector.x = f64::NAN;
        assert_eq!(
            CartesianPath::from_knots(vec![start(), bad]),
            Err(PathError::NonFiniteKnot { knot: 1 })
        );
        let lim = StepLimits {
            linear: 0.0,
            angular: 0.1,
        };
        assert!(matches!(
            CartesianPath::straight(&start(), &Vector3::x(), &lim),
            Err(PathError::BadParameter { .. })
        ));
        let two = CartesianPath::from_knots(vec![start()]).unwrap().then(
            &CartesianPath::from_knots(vec![start(), bad])
                .unwrap_or_else(|_| CartesianPath::from_knots(vec![start()]).unwrap()),
        );
        // The repeated knot is dropped.
        assert_eq!(two.len(), 1);
    }
}
