//! The update of B's pose after an estimate (dissertation 4.4; Eq. 65 -> Eq. 66 -> Eq. 67).
//!
//! After a fit, only some DOFs of B are known better. The model must stay consistent with
//! what was observed: A and B were in contact at the observed point `p`. So a rotation of B
//! (about the constraint normal, e.g. the table's) is followed by a translation that puts
//! `p` back on the face of B it touched: the translation from the closest point of the face
//! to `p` (4.4). A guarded move that stops on first contact fixes one translational DOF: B
//! moves along the approach direction until its face passes through the contact (Eq. 66).
//!
//! The dissertation does not say through which point the rotation axis passes. touchfit
//! rotates about the axis through the contact point `p` itself: then the rotation alone
//! keeps the model's contact at `p`, and the translation only removes whatever distance
//! the model had there before. With that reading Eq. 67 follows from Eq. 66 to the printed
//! digits for a contact point 10.0 cm along B's x (the face) and 11.7 cm along B's -z (the
//! slot direction) from B's origin; see the test `eq66_to_eq67`.

use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};

use super::estimate::EstimateError;
use super::plane::PlaneFit;
use crate::math::Pose;

/// A face plane of B in B's frame: the points `x_b` with `normal . x_b = offset` (unit
/// normal pointing out of B).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacePlane {
    /// Outward unit normal in B's frame.
    pub normal: Vector3<f64>,
    /// Offset (m): `normal . x_b = offset` on the face.
    pub offset: f64,
}

impl FacePlane {
    /// A face from its outward normal (any length) and a point on it, in B's frame.
    pub fn from_point(
        normal: &Vector3<f64>,
        point_b: &Vector3<f64>,
    ) -> Result<Self, EstimateError> {
        if !normal.iter().chain(point_b.iter()).all(|v| v.is_finite()) {
            return Err(EstimateError::Invalid(format!(
                "face normal {:?} and point {:?} must be finite",
                normal.as_slice(),
                point_b.as_slice()
            )));
        }
        // Normalise before squaring: |[1e308, 0, 0]|^2 overflows, and dividing by the
        // infinite norm gave a zero normal (and a fitted turn of 0 deg). Vectors of
        // ordinary length are normalised directly, bit for bit as before.
        let len = normal.norm();
        let scaled = if len.is_finite() && len > 1e-150 {
            *normal
        } else {
            normal / normal.amax()
        };
        let n = scaled
            .try_normalize(1e-12)
            .ok_or_else(|| EstimateError::Invalid("face normal has zero length".into()))?;
        let offset = n.dot(point_b);
        if !offset.is_finite() {
            return Err(EstimateError::Invalid(format!(
                "face point {:?} is too far out to compute with",
                point_b.as_slice()
            )));
        }
        Ok(FacePlane { normal: n, offset })
    }

    /// Signed distance (m) of the world point `p_w` from the face when B is at `x_wb`
    /// (positive outside).
    #[must_use]
    pub fn signed_distance(&self, x_wb: &Pose, p_w: &Vector3<f64>) -> f64 {
        let p_b = x_wb.inverse_transform_point(&(*p_w).into());
        self.normal.dot(&p_b.coords) - self.offset
    }
}

/// Rotates B by `angle` about the world axis `axis_w` through the contact point `contact_w`
/// and then translates it along the face's (new) normal so that `contact_w` lies on `face`
/// (4.4, Eq. 66 -> Eq. 67).
pub fn rotate_in_contact(
    x_wb: &Pose,
    axis_w: &Vector3<f64>,
    angle: f64,
    contact_w: &Vector3<f64>,
    face: &FacePlane,
) -> Result<Pose, EstimateError> {
    let axis = Unit::try_new(*axis_w, 1e-12)
        .ok_or_else(|| EstimateError::Invalid("rotation axis has zero length".into()))?;
    if !angle.is_finite() || !contact_w.iter().all(|v| v.is_finite()) {
        return Err(EstimateError::Invalid(
            "angle and contact point must be finite".into(),
        ));
    }
    let q = UnitQuaternion::from_axis_angle(&axis, angle);
    // x' = T(p) Rot T(-p) x: the pivot stays where it is.
    let pivot = Translation3::from(*contact_w);
    let rotated = pivot * Pose::from_parts(Translation3::identity(), q) * pivot.inverse() * x_wb;
    Ok(translate_onto_face(&rotated, contact_w, face))
}

/// Translates B along its face normal (world) so that `contact_w` lies on `face`: the
/// translation from the face's closest point to `contact_w` (4.4).
#[must_use]
pub fn translate_onto_face(x_wb: &Pose, contact_w: &Vector3<f64>, face: &FacePlane) -> Pose {
    let d = face.signed_distance(x_wb, contact_w);
    let n_w = x_wb.rotation * face.normal;
    Pose::from_parts(
        Translation3::from(x_wb.translation.vector + n_w * d),
        x_wb.rotation,
    )
}

/// One-DOF translational update from a guarded move that stopped at the first contact
/// (Eq. 65 -> Eq. 66): B moves along the unit world direction `direction_w` until `face`
/// passes through the observed contact point. The direction is typically the approach
/// direction of the move or a B axis; it must not lie in the face (then contact tells
/// nothing about that DOF).
pub fn translate_along_to_contact(
    x_wb: &Pose,
    direction_w: &Vector3<f64>,
    contact_w: &Vector3<f64>,
    face: &FacePlane,
) -> Result<Pose, EstimateError> {
    let dir = direction_w
        .try_normalize(1e-12)
        .ok_or_else(|| EstimateError::Invalid("update direction has zero length".into()))?;
    let n_w = x_wb.rotation * face.normal;
    let c = n_w.dot(&dir);
    if c.abs() < 1e-6 {
        return Err(EstimateError::Undetermined {
            dof: "translation along the update direction (it lies in the contact face)".into(),
            relative_singular_value: c.abs(),
        });
    }
    // Moving B by s*dir changes the face's signed distance of p by -s (n.dir).
    let s = face.signed_distance(x_wb, contact_w) / c;
    Ok(Pose::from_parts(
        Translation3::from(x_wb.translation.vector + dir * s),
        x_wb.rotation,
    ))
}

/// Applies a plane fit of the face that A slid on: the rotation about `axis_w` that turns
/// the model's face normal into the fitted one ([`PlaneFit::angle_about`]), pivoting at
/// `contact_w` and translating as in [`rotate_in_contact`]. Returns the new pose with the
/// angle and its standard deviation.
pub fn update_from_plane_fit(
    x_wb: &Pose,
    face: &FacePlane,
    fit: &PlaneFit,
    axis_w: &Vector3<f64>,
    contact_w: &Vector3<f64>,
) -> Result<(Pose, f64, f64), EstimateError> {
    let n_model = x_wb.rotation * face.normal;
    let (angle, sigma) = fit.angle_about(axis_w, &n_model)?;
    Ok((
        rotate_in_contact(x_wb, axis_w, angle, contact_w, face)?,
        angle,
        sigma,
    ))
}

/// Applies an unconstrained plane fit: the smallest rotation turning the model's face
/// normal into the fitted normal, pivoting at `contact_w`, then the translation that puts
/// `contact_w` on the face.
pub fn update_from_plane_fit_free(
    x_wb: &Pose,
    face: &FacePlane,
    fit: &PlaneFit,
    contact_w: &Vector3<f64>,
) -> Result<Pose, EstimateError> {
    let n_model = x_wb.rotation * face.normal;
    let n_fit = fit.normal_toward(&n_model);
    let q =
        UnitQuaternion::rotation_between(&n_model, &n_fit).unwrap_or_else(UnitQuaternion::identity);
    match q.axis() {
        Some(axis) => rotate_in_contact(x_wb, &axis, q.angle(), contact_w, face),
        None => Ok(translate_onto_face(x_wb, contact_w, face)),
    }
}

#[cfg(test)]
mod tests {
    /// Issue 18: a normal of [1e308, 0, 0] overflowed to a zero normal (a 0 deg turn).
    #[test]
    fn huge_and_tiny_face_normals_are_normalised() {
        let p = Vector3::new(0.1, 0.0, 0.0);
        let unit = FacePlane::from_point(&Vector3::x(), &p).unwrap();
        for n in [
            Vector3::new(1e308, 0.0, 0.0),
            Vector3::new(1e-310, 0.0, 0.0),
        ] {
            let f = FacePlane::from_point(&n, &p).unwrap();
            assert_eq!(f.normal, unit.normal);
            assert_eq!(f.offset, unit.offset);
        }
        assert!(FacePlane::from_point(&Vector3::new(f64::NAN, 0.0, 0.0), &p).is_err());
        assert!(FacePlane::from_point(&Vector3::zeros(), &p).is_err());
    }

    use super::*;
    use crate::estimate::plane::fit_plane_orthogonal;
    use crate::math::pose_from_row_major;
    use nalgebra::Matrix2;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn eq(n: u32) -> Pose {
        let m: &[f64] = match n {
            65 => &[
                1.0, 0.0, 0.0, 0.4, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -0.01, 0.0, 0.0, 0.0, 1.0,
            ],
            66 => &[
                1.0, 0.0, 0.0, 0.4084, 0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -0.01, 0.0, 0.0, 0.0,
                1.0,
            ],
            // Eq. 67 as printed has 4 digits; its rotation is orthonormal to ~1e-4.
            _ => &[
                0.9963, 0.0, -0.0863, 0.3987, -0.0863, 0.0, -0.9963, 0.0091, 0.0, 1.0, 0.0, -0.01,
                0.0, 0.0, 0.0, 1.0,
            ],
        };
        pose_from_row_major(m, 1e-3).unwrap()
    }

    #[test]
    fn eq65_to_eq66_guarded_move_along_x() {
        // B's face with outward normal B x at 10 cm (the face the cylinder first touched,
        // approaching along world -x). The model predicted contact at world x = 0.5; the
        // guarded move stopped 8.4 mm further.
        let face = FacePlane {
            normal: Vector3::x(),
            offset: 0.1,
        };
        let contact = Vector3::new(0.5084, 0.05, 0.02);
        let x = translate_along_to_contact(&eq(65), &Vector3::x(), &contact, &face).unwrap();
        assert!((x.to_homogeneous() - eq(66).to_homogeneous()).amax() < 1e-12);
        assert!(face.signed_distance(&x, &contact).abs() < 1e-15);
        // Along B's y (the table normal) a contact on the x face tells nothing.
        assert!(matches!(
            translate_along_to_contact(&eq(65), &Vector3::z(), &contact, &face),
            Err(EstimateError::Undetermined { .. })
        ));
    }

    #[test]
    fn eq66_to_eq67() {
        let x66 = eq(66);
        let x67 = eq(67);
        let axis = Vector3::z(); // the table normal (B's y axis, ERRATA)
                                 // The rotation of Eq. 67 relative to Eq. 66, about world z.
        let theta = (x67.rotation * x66.rotation.inverse()).scaled_axis().z;
        assert!((theta - (-0.0863f64).atan2(0.9963)).abs() < 1e-3);
        // The contact point the dissertation does not print: with the rotation pivoting at
        // p and p on the model face, t67 = p + Rz (t66 - p), i.e. (I - Rz)(p - t66) = t67 - t66.
        let (s, c) = theta.sin_cos();
        let i_minus_r = Matrix2::new(1.0 - c, s, -s, 1.0 - c);
        let dt = (x67.translation.vector - x66.translation.vector).xy();
        let pxy = x66.translation.vector.xy() + i_minus_r.try_inverse().unwrap() * dt;
        let p_last = Vector3::new(pxy.x, pxy.y, 0.02);
        let p_b = x66.inverse_transform_point(&p_last.into());
        // 10.0 cm along B's x (the face), 11.7 cm along B's -z (the slot direction).
        assert!(
            (p_b.x - 0.1004).abs() < 5e-4 && (p_b.z + 0.1167).abs() < 5e-4,
            "{p_b:?}"
        );
        let face = FacePlane {
            normal: Vector3::x(),
            offset: p_b.x,
        };
        // The slide: 2,000 points over the last 8 cm before p on the true face (normal = B
        // x axis of Eq. 67), 20 um noise; the plane fit with the table-normal constraint
        // (Eq. 64) estimates the angle, the update turns Eq. 66 into Eq. 67.
        let n_true = x67.rotation * Vector3::x();
        let along = x67.rotation * Vector3::z();
        let mut rng = ChaCha8Rng::seed_from_u64(67);
        let noise = Normal::new(0.0, 20e-6).unwrap();
        let pts: Vec<Vector3<f64>> = (0..2000)
            .map(|i| {
                let s = i as f64 / 1999.0;
                p_last
                    + along * (0.08 * (1.0 - s))
                    + Vector3::new(
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                    )
            })
            .collect();
        let fit = fit_plane_orthogonal(&pts, &[axis], None).unwrap();
        assert!(fit.normal_toward(&n_true).dot(&n_true) > 1.0 - 1e-8);
        let (x, angle, sigma) = update_from_plane_fit(&x66, &face, &fit, &axis, &p_last).unwrap();
        assert!(
            (angle - theta).abs() < 4.0 * sigma,
            "{angle} vs {theta} (sigma {sigma})"
        );
        // Eq. 67 to its printed 4 digits.
        let diff = (x.to_homogeneous() - x67.to_homogeneous()).amax();
        assert!(diff < 1.5e-4, "{diff}\n{}", x.to_homogeneous());
        // And the model is in contact at p after the update.
        assert!(face.signed_distance(&x, &p_last).abs() < 1e-12);
    }

    #[test]
    fn rotation_pivots_at_the_contact_and_restores_contact() {
        let x = eq(66);
        let face = FacePlane::from_point(&Vector3::x(), &Vector3::new(0.1, 0.0, 0.0)).unwrap();
        // A contact point 2 mm outside the model face.
        let p = x
            .transform_point(&nalgebra::Point3::new(0.102, 0.01, -0.05))
            .coords;
        let y = rotate_in_contact(&x, &Vector3::z(), 0.1, &p, &face).unwrap();
        assert!(face.signed_distance(&y, &p).abs() < 1e-15);
        let expect_rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1) * x.rotation;
        assert!(y.rotation.angle_to(&expect_rot) < 1e-14);
        // Only the translation along the new normal beyond the pivoted rotation: 2 mm.
        let pivoted = Translation3::from(p)
            * Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1),
            )
            * Translation3::from(-p)
            * x;
        let moved = y.translation.vector - pivoted.translation.vector;
        assert!((moved.norm() - 0.002).abs() < 1e-12);
        assert!(rotate_in_contact(&x, &Vector3::zeros(), 0.1, &p, &face).is_err());
    }
}
