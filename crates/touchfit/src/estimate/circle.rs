//! A circle edge of A (the rim of a cylinder) on a plane of B, by Levenberg-Marquardt
//! (dissertation 4.3.1): the discriminant cost (Eqs. 53-57) and the signed-distance cost of
//! the circle's extreme point (Eqs. 58-63).
//!
//! Per sampled pose, the circle has centre `q` and unit normal `n` in the world (from FK of
//! the sensed joints, `x_ea` and the edge's geometry in A's frame, [`circle_in_world`]) and
//! radius `R`. The unknown is the plane `w . x + 1 = 0` (Eq. 35's form).

use nalgebra::{DMatrix, DVector, Vector3};

use super::estimate::{check_finite, names, EstimateError};
use super::lm::{levenberg_marquardt, LmOptions};
use super::plane::PlaneFit;
use crate::math::Pose;

/// A circle edge at one sampled pose, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleSample {
    /// Centre `q` (m).
    pub centre: Vector3<f64>,
    /// Unit normal `n` of the circle's plane.
    pub normal: Vector3<f64>,
}

/// Which cost [`fit_circle_plane`] minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CircleCost {
    /// Eq. 56: the discriminant of Eq. 54 (zero when circle and plane touch), residual
    /// `mu / sqrt(2)` so that `|r|^2 / 2` is Eq. 56's `1/4 sum mu^2`.
    Discriminant,
    /// Eq. 62: the signed distance of the circle's extreme point (Eq. 61, scaled by `|w|`).
    SignedDistance,
}

/// The circle edge (centre `centre_a`, normal `normal_a` in A's frame) at each sampled
/// end-effector pose: `x_wa = x_we * x_ea`.
#[must_use]
pub fn circle_in_world(
    x_we: &[Pose],
    x_ea: &Pose,
    centre_a: &Vector3<f64>,
    normal_a: &Vector3<f64>,
) -> Vec<CircleSample> {
    let n_a = normal_a.normalize();
    x_we.iter()
        .map(|x| {
            let x_wa = x * x_ea;
            CircleSample {
                centre: x_wa.transform_point(&(*centre_a).into()).coords,
                normal: x_wa.rotation * n_a,
            }
        })
        .collect()
}

/// Two orthogonal vectors of length `radius` in the circle's plane (the `u`, `v` of Eq. 53).
fn circle_basis(n: &Vector3<f64>, radius: f64) -> (Vector3<f64>, Vector3<f64>) {
    let seed = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let v = n.cross(&seed).normalize();
    let u = n.cross(&v);
    (u * radius, v * radius)
}

/// Eq. 55's `mu` (the discriminant; zero at contact) and its gradient w.r.t. `w`.
#[must_use]
pub fn discriminant_residual(
    w: &Vector3<f64>,
    s: &CircleSample,
    radius: f64,
) -> (f64, Vector3<f64>) {
    let (u, v) = circle_basis(&s.normal, radius);
    let (k, l, m) = (w.dot(&v), w.dot(&s.centre), w.dot(&u));
    let mu = k * k + m * m - (1.0 + l) * (1.0 + l);
    (
        mu,
        v * (2.0 * k) + u * (2.0 * m) - s.centre * (2.0 * (1.0 + l)),
    )
}

/// Eq. 61's `D^ = w.q + 1 - R sqrt(|w|^2 - (n.w)^2)` (the signed distance of the extreme
/// point times `|w|`) and its gradient w.r.t. `w` (the bracket of Eq. 63).
#[must_use]
pub fn signed_distance_residual(
    w: &Vector3<f64>,
    s: &CircleSample,
    radius: f64,
) -> (f64, Vector3<f64>) {
    let nw = s.normal.dot(w);
    let root = (w.norm_squared() - nw * nw).max(0.0).sqrt();
    let d = w.dot(&s.centre) + 1.0 - radius * root;
    let g = if root > 0.0 {
        s.centre - (w - s.normal * nw) * (radius / root)
    } else {
        s.centre
    };
    (d, g)
}

/// Fits the plane `w` (Eq. 35's form) touched by a circle edge of `radius` at every sample,
/// starting from `w0` (the face of B under the current estimate), with the chosen cost.
///
/// The contact points must spread over the plane in two directions (a straight slide
/// with fixed orientation leaves the rotation about the slide undetermined, an error).
pub fn fit_circle_plane(
    samples: &[CircleSample],
    radius: f64,
    w0: &Vector3<f64>,
    cost: CircleCost,
    opts: &LmOptions,
) -> Result<PlaneFit, EstimateError> {
    if samples.len() < 3 {
        return Err(EstimateError::TooFewData {
            what: "circle samples",
            got: samples.len(),
            need: 3,
        });
    }
    check_finite("circle centre", samples.iter().map(|s| &s.centre))?;
    check_finite("circle normal", samples.iter().map(|s| &s.normal))?;
    if !(radius.is_finite() && radius > 0.0) {
        return Err(EstimateError::Invalid(format!(
            "circle radius {radius} must be positive"
        )));
    }
    if !w0.iter().all(|x| x.is_finite()) || w0.norm() == 0.0 {
        return Err(EstimateError::Invalid(
            "initial plane coefficients must be finite and non-zero".into(),
        ));
    }
    let samples: Vec<CircleSample> = samples
        .iter()
        .map(|s| CircleSample {
            centre: s.centre,
            normal: s.normal.normalize(),
        })
        .collect();
    let eval = |x: &DVector<f64>, i: usize| -> (f64, Vector3<f64>) {
        let w = Vector3::new(x[0], x[1], x[2]);
        match cost {
            CircleCost::Discriminant => {
                let (mu, g) = discriminant_residual(&w, &samples[i], radius);
                (mu / 2f64.sqrt(), g / 2f64.sqrt())
            }
            CircleCost::SignedDistance => signed_distance_residual(&w, &samples[i], radius),
        }
    };
    let n = samples.len();
    let residual = |x: &DVector<f64>| DVector::from_iterator(n, (0..n).map(|i| eval(x, i).0));
    let jacobian = |x: &DVector<f64>| {
        let mut j = DMatrix::zeros(n, 3);
        for i in 0..n {
            let g = eval(x, i).1;
            j.row_mut(i).copy_from(&g.transpose());
        }
        j
    };
    let mut estimate = levenberg_marquardt(
        DVector::from_column_slice(w0.as_slice()),
        names(&["a", "b", "c"]),
        residual,
        jacobian,
        opts,
    )?;
    estimate.method = match cost {
        CircleCost::Discriminant => "levenberg-marquardt (discriminant, Eq. 56)",
        CircleCost::SignedDistance => "levenberg-marquardt (signed distance, Eq. 62)",
    }
    .into();
    let w = Vector3::new(estimate.params[0], estimate.params[1], estimate.params[2]);
    Ok(PlaneFit { w, estimate })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// The true plane m.x = d (m unit) and circle samples touching it: the cylinder of
    /// radius `r` tilted 15 deg from the plane normal, turning about it while the contact
    /// point moves 8 cm with a 3 cm sideways wave. Centre noise `sigma` (m).
    fn rolling_rim(
        m: &Vector3<f64>,
        d: f64,
        r: f64,
        n: usize,
        sigma: f64,
        seed: u64,
    ) -> Vec<CircleSample> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, sigma).unwrap();
        let t1 = m.cross(&Vector3::x()).normalize();
        let t2 = m.cross(&t1);
        (0..n)
            .map(|i| {
                let s = i as f64 / (n - 1) as f64;
                let spin = 1.2 * s;
                let tilt: f64 = 0.26;
                // Circle normal: tilted from m by `tilt`, azimuth `spin`.
                let nrm = m * tilt.cos() + (t1 * spin.cos() + t2 * spin.sin()) * tilt.sin();
                let contact = m * d + t1 * (0.08 * s - 0.04) + t2 * (0.015 * (8.0 * s).sin());
                // Extreme point towards -m: p = q + R u^, u^ = -(m - n (n.m)) / |...|.
                let u = -(m - nrm * nrm.dot(m)).normalize();
                let q = contact - u * r;
                CircleSample {
                    centre: q + Vector3::new(
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                        noise.sample(&mut rng),
                    ),
                    normal: nrm,
                }
            })
            .collect()
    }

    #[test]
    fn residual_gradients_match_fd_and_eqs_57_63() {
        let w = Vector3::new(0.3, -0.4, 2.1);
        let s = CircleSample {
            centre: Vector3::new(0.4, 0.1, -0.45),
            normal: Vector3::new(0.1, 0.2, 0.97).normalize(),
        };
        let r = 0.03;
        for f in [discriminant_residual, signed_distance_residual] {
            let g = f(&w, &s, r).1;
            for i in 0..3 {
                let (mut a, mut b) = (w, w);
                a[i] += 1e-7;
                b[i] -= 1e-7;
                let fd = (f(&a, &s, r).0 - f(&b, &s, r).0) / 2e-7;
                assert!(
                    (fd - g[i]).abs() < 1e-6 * (1.0 + g[i].abs()),
                    "{i}: {fd} vs {}",
                    g[i]
                );
            }
        }
        // Eq. 57 as printed: dE/da = mu (alpha a + beta b + gamma c - q_x), E = mu^2/4.
        let (u, v) = circle_basis(&s.normal, r);
        let q = s.centre;
        let (mu, g) = discriminant_residual(&w, &s, r);
        let big = u * u.transpose() + v * v.transpose() - q * q.transpose();
        let eq57 = (big * w - q) * mu;
        assert!((eq57 - g * (mu / 2.0)).norm() < 1e-12);
        // Eq. 63 as printed: dE/da = (q_x + R (n_x n.w - a)/sqrt(.)) D^, E = D^2/2.
        let (dh, g) = signed_distance_residual(&w, &s, r);
        let n = s.normal;
        let root = (w.norm_squared() - n.dot(&w).powi(2)).sqrt();
        let eq63 = (q + (n * n.dot(&w) - w) * (r / root)) * dh;
        assert!((eq63 - g * dh).norm() < 1e-12);
        // Eq. 61 is |w| times the distance of the farthest point (Eqs. 58-60).
        let u58 = -w + n * n.dot(&w);
        let p = q + u58 * (r / u58.norm());
        assert!((dh / w.norm() - (w.dot(&p) + 1.0) / w.norm()).abs() < 1e-12);
    }

    #[test]
    fn both_costs_recover_the_plane_within_sigma_and_sigma_matches_spread() {
        let m = Vector3::new(0.03, -0.02, 1.0).normalize();
        let d = -0.2;
        let w_true = -m / d;
        let w0 = -(m + Vector3::new(0.01, 0.02, 0.0)).normalize() / (d - 0.005);
        for cost in [CircleCost::SignedDistance, CircleCost::Discriminant] {
            let seeds = 20;
            let mut errs = Vec::new();
            let mut sig = Vector3::<f64>::zeros();
            for seed in 0..seeds {
                let samples = rolling_rim(&m, d, 0.03, 2000, 20e-6, 50 + seed);
                let fit =
                    fit_circle_plane(&samples, 0.03, &w0, cost, &LmOptions::default()).unwrap();
                assert!(fit.estimate.converged, "{cost:?}");
                let s = fit.estimate.sigma();
                for i in 0..3 {
                    assert!(
                        (fit.w[i] - w_true[i]).abs() < 4.0 * s[i],
                        "{cost:?} seed {seed} {i}"
                    );
                    sig[i] += s[i] / seeds as f64;
                }
                errs.push(fit.w - w_true);
            }
            for i in 0..3 {
                let spread = (errs.iter().map(|e| e[i] * e[i]).sum::<f64>() / seeds as f64).sqrt();
                let ratio = sig[i] / spread;
                assert!((0.5..2.0).contains(&ratio), "{cost:?} coef {i}: {ratio}");
            }
        }
    }

    #[test]
    fn straight_slide_with_fixed_orientation_is_undetermined() {
        let m = Vector3::z();
        let d = -0.2;
        let nrm = Vector3::new(0.2, 0.0, 1.0).normalize();
        let samples: Vec<CircleSample> = (0..200)
            .map(|i| {
                let u = -(m - nrm * nrm.dot(&m)).normalize();
                let contact = Vector3::new(0.4 + 0.0004 * i as f64, 0.1, d);
                CircleSample {
                    centre: contact - u * 0.03,
                    normal: nrm,
                }
            })
            .collect();
        let w0 = -m / d;
        let e = fit_circle_plane(
            &samples,
            0.03,
            &w0,
            CircleCost::SignedDistance,
            &LmOptions::default(),
        );
        assert!(
            matches!(e, Err(EstimateError::Undetermined { .. })),
            "{e:?}"
        );
        assert!(fit_circle_plane(
            &samples,
            -1.0,
            &w0,
            CircleCost::SignedDistance,
            &LmOptions::default()
        )
        .is_err());
    }
}
