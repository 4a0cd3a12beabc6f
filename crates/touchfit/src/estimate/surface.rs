//! Point on a parametric (implicit) surface, by Levenberg-Marquardt over the rotation angle
//! about a known axis and the offset (dissertation 4.2.4, Eqs. 43-52).
//!
//! A vertex of A, fixed in A's frame, slides on a surface `S(x) = 0` of B (x in B's frame).
//! Eq. 43 transforms the world contact points by an unknown rotation `R(r, phi)` and offset
//! `q` into the surface frame. To keep the parameters small and well conditioned the
//! transform is written as a correction of the current estimate: with
//! `p0 = x_wb0^-1 * p_w` (the point in B's frame according to the current estimate),
//! `S~ = S(R(r, phi) p0 + q)` (Eq. 44), so `phi = 0, q = 0` is the current estimate and the
//! updated pose is `x_bw = Trans(q) Rot(r, phi) x_bw0`.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use super::estimate::{check_finite, names, Estimate, EstimateError};
use super::lm::{levenberg_marquardt, LmOptions};
use crate::math::{rotation_about_axis, Pose};

/// An implicit surface `S(x) = 0` in its own frame, with its gradient (Eq. 50 needs it).
pub trait ImplicitSurface: Sync {
    /// `S(x)`; zero on the surface. Ideally (but not necessarily) the signed distance.
    fn value(&self, x: &Vector3<f64>) -> f64;
    /// `dS/dx` at `x`.
    fn gradient(&self, x: &Vector3<f64>) -> Vector3<f64>;
    /// Checks the surface's parameters (radii positive and finite); [`fit_surface`] calls
    /// it first, so that a negative radius is an error rather than a fit to a surface
    /// that does not exist.
    fn check(&self) -> Result<(), EstimateError> {
        Ok(())
    }
}

/// A radius that must be positive and finite.
fn positive_radius(what: &str, r: f64) -> Result<(), EstimateError> {
    if r.is_finite() && r > 0.0 {
        Ok(())
    } else {
        Err(EstimateError::Invalid(format!(
            "{what} must be a positive number (m), found {r}"
        )))
    }
}

/// A sphere of `radius` about the frame origin; `S` is the signed distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereSurface {
    /// Radius (m).
    pub radius: f64,
}

impl ImplicitSurface for SphereSurface {
    fn value(&self, x: &Vector3<f64>) -> f64 {
        x.norm() - self.radius
    }
    fn gradient(&self, x: &Vector3<f64>) -> Vector3<f64> {
        x / x.norm()
    }
    fn check(&self) -> Result<(), EstimateError> {
        positive_radius("sphere radius", self.radius)
    }
}

/// An infinite circular cylinder of `radius` about the frame's z axis; `S` is the signed
/// distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderSurface {
    /// Radius (m).
    pub radius: f64,
}

impl ImplicitSurface for CylinderSurface {
    fn value(&self, x: &Vector3<f64>) -> f64 {
        x.xy().norm() - self.radius
    }
    fn gradient(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let r = x.xy().norm();
        Vector3::new(x.x / r, x.y / r, 0.0)
    }
    fn check(&self) -> Result<(), EstimateError> {
        positive_radius("cylinder radius", self.radius)
    }
}

/// An ellipsoid with semi-axes `radii` along the frame axes. `S = (sum (x_i/r_i)^2 - 1) *
/// r_min / 2`, the algebraic form scaled so that it is close to the distance (exact on
/// a sphere) near the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipsoidSurface {
    /// Semi-axes (m).
    pub radii: Vector3<f64>,
}

impl ImplicitSurface for EllipsoidSurface {
    fn value(&self, x: &Vector3<f64>) -> f64 {
        let s = x.component_div(&self.radii).norm_squared();
        (s - 1.0) * self.radii.min() * 0.5
    }
    fn gradient(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let r2 = self.radii.component_mul(&self.radii);
        x.component_div(&r2) * self.radii.min()
    }
    fn check(&self) -> Result<(), EstimateError> {
        for (k, r) in self.radii.iter().enumerate() {
            positive_radius(&format!("ellipsoid radii[{k}]"), *r)?;
        }
        Ok(())
    }
}

/// Eq. 52: `dR(r, phi)/dphi` for a unit axis `r` (equal to `[r]x R(r, phi)`).
#[must_use]
pub fn rotation_derivative(r: &Vector3<f64>, phi: f64) -> Matrix3<f64> {
    let (s, c) = phi.sin_cos();
    let (r1, r2, r3) = (r.x, r.y, r.z);
    Matrix3::new(
        r1 * r1 * s - s,
        r1 * r2 * s - r3 * c,
        r1 * r3 * s + r2 * c,
        r1 * r2 * s + r3 * c,
        r2 * r2 * s - s,
        r2 * r3 * s - r1 * c,
        r1 * r3 * s - r2 * c,
        r2 * r3 * s + r1 * c,
        r3 * r3 * s - s,
    )
}

/// Result of [`fit_surface`]: the updated pose of B and the estimate of
/// (`phi` about the axis in rad, `qx`, `qy`, `qz` in m, in B's frame).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceFit {
    /// Updated pose of B.
    pub x_wb: Pose,
    /// Parameters `phi`, `qx`, `qy`, `qz` and their covariance.
    pub estimate: Estimate,
}

/// Fits the pose of B so that the world contact points `points_w` lie on `surface`
/// (Eqs. 43-51), rotating about the unit `axis_b` (in B's frame, through B's origin) and
/// translating. Starts from the current estimate `x_wb0`; needs a Jacobian of full rank at
/// the start, otherwise the undetermined DOF is named (a sphere cannot tell `phi`).
pub fn fit_surface(
    points_w: &[Vector3<f64>],
    surface: &dyn ImplicitSurface,
    x_wb0: &Pose,
    axis_b: &Vector3<f64>,
    opts: &LmOptions,
) -> Result<SurfaceFit, EstimateError> {
    surface.check()?;
    if points_w.len() < 4 {
        return Err(EstimateError::TooFewData {
            what: "contact points",
            got: points_w.len(),
            need: 4,
        });
    }
    check_finite("contact point", points_w)?;
    let r = axis_b
        .try_normalize(1e-12)
        .ok_or_else(|| EstimateError::Invalid("rotation axis has zero length".into()))?;
    let x_bw0 = x_wb0.inverse();
    let p0: Vec<Vector3<f64>> = points_w
        .iter()
        .map(|p| x_bw0.transform_point(&(*p).into()).coords)
        .collect();
    let transform = |x: &DVector<f64>, p: &Vector3<f64>| -> Vector3<f64> {
        rotation_about_axis(&r, x[0]) * p + Vector3::new(x[1], x[2], x[3])
    };
    let residual = |x: &DVector<f64>| -> DVector<f64> {
        DVector::from_iterator(p0.len(), p0.iter().map(|p| surface.value(&transform(x, p))))
    };
    let jacobian = |x: &DVector<f64>| -> DMatrix<f64> {
        let dr = rotation_derivative(&r, x[0]);
        let mut j = DMatrix::zeros(p0.len(), 4);
        for (i, p) in p0.iter().enumerate() {
            let g = surface.gradient(&transform(x, p));
            // Eq. 51 for phi, Eq. 50 for q.
            j[(i, 0)] = g.dot(&(dr * p));
            j[(i, 1)] = g.x;
            j[(i, 2)] = g.y;
            j[(i, 3)] = g.z;
        }
        j
    };
    let estimate = levenberg_marquardt(
        DVector::zeros(4),
        names(&["phi", "qx", "qy", "qz"]),
        residual,
        jacobian,
        opts,
    )?;
    let x = &estimate.params;
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(
        &Unit::new_unchecked(r),
        x[0],
    ));
    let corr = Pose::from_parts(Translation3::new(x[1], x[2], x[3]), rot);
    let x_wb = (corr * x_bw0).inverse();
    Ok(SurfaceFit { x_wb, estimate })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pose_from_translation_axis_angle as pose;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn eq52_matches_finite_differences() {
        let r = Vector3::new(0.3, -0.5, 0.8).normalize();
        for &phi in &[0.0, 0.4, -2.0] {
            let h = 1e-6;
            let fd = (rotation_about_axis(&r, phi + h).into_inner()
                - rotation_about_axis(&r, phi - h).into_inner())
                / (2.0 * h);
            assert!((rotation_derivative(&r, phi) - fd).norm() < 1e-9);
            let cross = r.cross_matrix() * rotation_about_axis(&r, phi).into_inner();
            assert!((rotation_derivative(&r, phi) - cross).norm() < 1e-12);
        }
    }

    #[test]
    fn surface_gradients_match_finite_differences() {
        let surfaces: [&dyn ImplicitSurface; 3] = [
            &SphereSurface { radius: 0.1 },
            &CylinderSurface { radius: 0.05 },
            &EllipsoidSurface {
                radii: Vector3::new(0.1, 0.15, 0.2),
            },
        ];
        let x = Vector3::new(0.03, -0.07, 0.11);
        for s in surfaces {
            let h = 1e-7;
            for i in 0..3 {
                let mut a = x;
                let mut b = x;
                a[i] += h;
                b[i] -= h;
                let fd = (s.value(&a) - s.value(&b)) / (2.0 * h);
                assert!((s.gradient(&x)[i] - fd).abs() < 1e-7);
            }
        }
    }

    /// Points on the ellipsoid of B along a wavy 8 cm path, in the world, with noise.
    fn ellipsoid_slide(
        x_wb: &Pose,
        e: &EllipsoidSurface,
        n: usize,
        sigma: f64,
        seed: u64,
    ) -> Vec<Vector3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, sigma).unwrap();
        (0..n)
            .map(|i| {
                let s = i as f64 / (n - 1) as f64;
                // Longitude sweeps ~8 cm on the 0.15 m axis, latitude waves +-1.5 cm.
                let lon = 0.6 + 0.55 * s;
                let lat = 0.3 + 0.1 * (s * 9.0).sin();
                let p_b = Vector3::new(
                    e.radii.x * lat.cos() * lon.cos(),
                    e.radii.y * lat.cos() * lon.sin(),
                    e.radii.z * lat.sin(),
                );
                x_wb.transform_point(&p_b.into()).coords
                    + Vector3::new(
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                    )
            })
            .collect()
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        // Through the public fit: perturb and compare numerically at the initial guess.
        let e = EllipsoidSurface {
            radii: Vector3::new(0.1, 0.15, 0.2),
        };
        let r = Vector3::new(0.2, 0.1, 1.0).normalize();
        let p0 = Vector3::new(0.05, 0.09, 0.1);
        let x = [0.1, 0.01, -0.02, 0.005];
        let f = |x: &[f64; 4]| {
            e.value(&(rotation_about_axis(&r, x[0]) * p0 + Vector3::new(x[1], x[2], x[3])))
        };
        let g = e.gradient(&(rotation_about_axis(&r, x[0]) * p0 + Vector3::new(x[1], x[2], x[3])));
        let analytic = [g.dot(&(rotation_derivative(&r, x[0]) * p0)), g.x, g.y, g.z];
        for k in 0..4 {
            let (mut a, mut b) = (x, x);
            a[k] += 1e-7;
            b[k] -= 1e-7;
            assert!(
                ((f(&a) - f(&b)) / 2e-7 - analytic[k]).abs() < 1e-7,
                "param {k}"
            );
        }
    }

    #[test]
    fn ellipsoid_pose_recovered_within_sigma_and_sigma_matches_spread() {
        let e = EllipsoidSurface {
            radii: Vector3::new(0.1, 0.15, 0.2),
        };
        let x_wb_true = pose(&Vector3::new(0.5, 0.1, 0.05), &Vector3::new(0.0, 0.0, 0.3));
        // The current estimate is off by 0.04 rad about B's z and 4 mm.
        let axis_b = Vector3::z();
        let x_wb0 = x_wb_true * pose(&Vector3::new(0.004, -0.003, 0.002), &(axis_b * 0.04));
        let seeds = 24;
        let mut errs = Vec::new();
        let mut sig = DVector::zeros(4);
        for seed in 0..seeds {
            let pts = ellipsoid_slide(&x_wb_true, &e, 2000, 20e-6, seed);
            let fit = fit_surface(&pts, &e, &x_wb0, &axis_b, &LmOptions::default()).unwrap();
            assert!(fit.estimate.converged);
            // Truth in the same parameters: x_bw_true = corr * x_bw0.
            let corr = x_wb_true.inverse() * x_wb0;
            let truth = [
                corr.rotation.scaled_axis().dot(&axis_b),
                corr.translation.vector.x,
                corr.translation.vector.y,
                corr.translation.vector.z,
            ];
            let s = fit.estimate.sigma();
            let err: Vec<f64> = (0..4).map(|k| fit.estimate.params[k] - truth[k]).collect();
            for k in 0..4 {
                assert!(
                    err[k].abs() < 4.0 * s[k],
                    "seed {seed} param {k}: {} vs {}",
                    err[k],
                    s[k]
                );
            }
            sig += s / seeds as f64;
            errs.push(err);
            let dt = (fit.x_wb.translation.vector - x_wb_true.translation.vector).norm();
            assert!(dt < 1e-3, "{dt}");
        }
        for k in 0..4 {
            let spread = (errs.iter().map(|e| e[k] * e[k]).sum::<f64>() / seeds as f64).sqrt();
            let ratio = sig[k] / spread;
            assert!(
                (0.5..2.0).contains(&ratio),
                "param {k}: sigma/spread {ratio}"
            );
        }
    }

    #[test]
    fn sphere_cannot_tell_the_rotation() {
        let s = SphereSurface { radius: 0.1 };
        let x_wb = pose(&Vector3::new(0.5, 0.0, 0.0), &Vector3::zeros());
        let pts: Vec<_> = (0..100)
            .map(|i| {
                let a = i as f64 * 0.01;
                let lat: f64 = 0.5;
                Vector3::new(
                    0.5 + 0.1 * lat.cos() * a.cos(),
                    0.1 * lat.cos() * a.sin(),
                    0.1 * lat.sin(),
                )
            })
            .collect();
        match fit_surface(&pts, &s, &x_wb, &Vector3::z(), &LmOptions::default()) {
            Err(EstimateError::Undetermined { dof, .. }) => assert!(dof.contains("phi"), "{dof}"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            fit_surface(&pts[..3], &s, &x_wb, &Vector3::z(), &LmOptions::default()),
            Err(EstimateError::TooFewData { .. })
        ));
    }
}
