//! Linear least-squares plane fits (dissertation 4.2.1-4.2.3).
//!
//! A plane is written as in Eq. 35, `a x + b y + c z + 1 = 0`, with `w = (a, b, c)`: one
//! coefficient is fixed at 1 so that the fit is linear. This cannot represent a plane through
//! the world origin (the WAM's shoulder), which no contact face ever is; such data give a huge
//! `|w|` and are reported as an error. The fits solve `P w = -1` (Eq. 36-37), with extra rows
//! for orthogonality constraints (Eq. 41, Eq. 42, Eq. 64), by SVD of the stacked matrix
//! rather than through the normal equations (ERRATA: squaring the condition number loses
//! half the digits).

use nalgebra::{DMatrix, DVector, Unit, Vector3};

use super::estimate::{check_finite, least_squares_covariance, names, Estimate, EstimateError};
use crate::math::Pose;

/// Relative singular value under which the stacked system counts as rank deficient.
const SPREAD_TOLERANCE: f64 = 1e-9;

/// Sideways spread of the points, relative to their length, under which they count as
/// collinear: 1e-6 is 80 nm over an 8 cm slide, above the rounding of logged coordinates
/// (1e-9 m in the sample files) and far below any real sideways travel.
const COLLINEAR_TOLERANCE: f64 = 1e-6;

/// A fitted plane `w . x + 1 = 0` with its estimate (parameters `a`, `b`, `c` = `w`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneFit {
    /// The plane coefficients `w = (a, b, c)` of Eq. 35 (units 1/m).
    pub w: Vector3<f64>,
    /// Parameters `a`, `b`, `c`, their covariance, RMS of the algebraic residual `1 + w.p`.
    pub estimate: Estimate,
}

impl PlaneFit {
    /// Unit normal of the plane, oriented to have a non-negative dot product with `toward`
    /// (the sign of `w` carries no meaning, the model face normal does).
    #[must_use]
    pub fn normal_toward(&self, toward: &Vector3<f64>) -> Unit<Vector3<f64>> {
        let n = self.w / self.w.norm();
        Unit::new_unchecked(if n.dot(toward) < 0.0 { -n } else { n })
    }

    /// Signed distance (m) of `p` from the plane, positive on the side `w` points to.
    #[must_use]
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        (self.w.dot(p) + 1.0) / self.w.norm()
    }

    /// The point of the plane closest to `p`.
    #[must_use]
    pub fn project(&self, p: &Vector3<f64>) -> Vector3<f64> {
        p - self.w * ((self.w.dot(p) + 1.0) / self.w.norm_squared())
    }

    /// Signed angle (rad) about `axis` from `reference` to the fitted normal, both projected
    /// onto the plane orthogonal to `axis`, and its standard deviation by linear propagation
    /// of the covariance of `w`. This is the rotation of B about the table normal that the
    /// slide along a face of B estimates (4.5, Eq. 64 -> Eq. 67).
    pub fn angle_about(
        &self,
        axis: &Vector3<f64>,
        reference: &Vector3<f64>,
    ) -> Result<(f64, f64), EstimateError> {
        let k = axis
            .try_normalize(1e-12)
            .ok_or_else(|| EstimateError::Invalid("rotation axis has zero length".into()))?;
        let angle_of = |w: &Vector3<f64>| -> Option<f64> {
            let n = if w.dot(reference) < 0.0 { -w } else { *w };
            let np = n - k * k.dot(&n);
            let rp = reference - k * k.dot(reference);
            if np.norm() < 1e-12 * n.norm() || rp.norm() < 1e-12 * reference.norm() {
                return None;
            }
            Some(k.dot(&rp.cross(&np)).atan2(rp.dot(&np)))
        };
        let a = angle_of(&self.w).ok_or_else(|| {
            EstimateError::Invalid(
                "the plane normal or the reference is parallel to the axis".into(),
            )
        })?;
        // Central differences for the gradient of the angle w.r.t. w.
        let h = 1e-7 * self.w.norm();
        let mut g = Vector3::zeros();
        for i in 0..3 {
            let mut wp = self.w;
            let mut wm = self.w;
            wp[i] += h;
            wm[i] -= h;
            let (ap, am) = (angle_of(&wp).unwrap_or(a), angle_of(&wm).unwrap_or(a));
            g[i] = crate::math::wrap_angle(ap - am) / (2.0 * h);
        }
        let c = cov3(&self.estimate.covariance);
        Ok((a, (g.transpose() * c * g)[(0, 0)].max(0.0).sqrt()))
    }

    /// Standard deviation (m) of the plane's position along its normal at the point `p`
    /// (the signed distance of `p` from the plane), by linear propagation.
    #[must_use]
    pub fn offset_sigma_at(&self, p: &Vector3<f64>) -> f64 {
        // d(w) = (w.p + 1)/|w|; grad = p/|w| - (w.p+1) w / |w|^3.
        let nw = self.w.norm();
        let g = p / nw - self.w * ((self.w.dot(p) + 1.0) / (nw * nw * nw));
        let c = cov3(&self.estimate.covariance);
        (g.transpose() * c * g)[(0, 0)].max(0.0).sqrt()
    }
}

fn cov3(c: &DMatrix<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::from_fn(|i, j| c[(i, j)])
}

/// Contact points in the world, `p_w = x_we * x_ea * p_a`, for a contact point `p_a` fixed
/// in A's frame (a vertex of A; 4.1, Eq. 33) and end-effector poses from FK of the sensed
/// joints.
#[must_use]
pub fn contact_points(x_we: &[Pose], x_ea: &Pose, p_a: &Vector3<f64>) -> Vec<Vector3<f64>> {
    x_we.iter()
        .map(|x| (x * x_ea).transform_point(&(*p_a).into()).coords)
        .collect()
}

/// Point-to-plane fit, Eqs. 35-37: the least-squares `w` with `P w = -1`.
///
/// Needs at least 3 points spanning a plane. Collinear or coincident points are an
/// [`EstimateError::Undetermined`] naming the free rotation of the normal.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// // Points on z = 0.5, i.e. -2 z + 1 = 0.
/// let pts: Vec<_> = (0..20)
///     .map(|i| Vector3::new(0.01 * i as f64, 0.02 * (i % 5) as f64, 0.5))
///     .collect();
/// let fit = touchfit::estimate::fit_plane(&pts).unwrap();
/// assert!((fit.w - Vector3::new(0.0, 0.0, -2.0)).norm() < 1e-9);
/// ```
pub fn fit_plane(points: &[Vector3<f64>]) -> Result<PlaneFit, EstimateError> {
    check_points(points, 3)?;
    check_spread(points, 2)?;
    solve(points, &[], "svd")
}

/// Point-to-plane fit with orthogonality constraints, Eqs. 38-41 and Eq. 64: for each unit
/// direction `n` in `constraints` the row `lambda n` is appended to `P` with right-hand side
/// 0, so that the fitted normal is (softly) orthogonal to `n`, e.g. to the table normal when
/// B stands on the table. `weight = None` takes the dissertation's `lambda = sqrt(k)`.
///
/// The points may be collinear (a straight slide) as long as the constraints make the
/// system full rank.
pub fn fit_plane_orthogonal(
    points: &[Vector3<f64>],
    constraints: &[Vector3<f64>],
    weight: Option<f64>,
) -> Result<PlaneFit, EstimateError> {
    check_points(points, 2)?;
    check_finite("constraint direction", constraints)?;
    check_spread(points, 1)?;
    let lambda = weight.unwrap_or((points.len() as f64).sqrt());
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(EstimateError::Invalid(format!(
            "constraint weight {lambda} must be positive"
        )));
    }
    let mut rows = Vec::with_capacity(constraints.len());
    for (i, n) in constraints.iter().enumerate() {
        let u = n.try_normalize(1e-12).ok_or_else(|| {
            EstimateError::Invalid(format!("constraint direction {i} has zero length"))
        })?;
        rows.push(u * lambda);
    }
    solve(points, &rows, "svd")
}

/// Line-to-plane fit, Eq. 42 (ERRATA: the term is `l l^T`, one row `lambda l` appended as in
/// Eq. 41): a straight edge of A with world direction `l` lies in the face, so the normal
/// is orthogonal to `l`, and the contact points may all lie on one line.
pub fn fit_line_plane(
    points: &[Vector3<f64>],
    l: &Vector3<f64>,
    weight: Option<f64>,
) -> Result<PlaneFit, EstimateError> {
    fit_plane_orthogonal(points, std::slice::from_ref(l), weight)
}

/// Plane-to-plane contact, 4.2.3: a face of A (unit normal `normal_a` and a point `point_a`
/// on it, both in A's frame) lies flat on a face of B, so B's face is A's face with the
/// normal reversed. With `x_ea` known, each sampled `x_wa = x_we * x_ea` gives the face;
/// the estimate averages the per-pose coefficients `w_i`, and its covariance is the sample
/// covariance divided by the number of poses (the standard error of the mean).
pub fn fit_plane_plane(
    x_we: &[Pose],
    x_ea: &Pose,
    normal_a: &Vector3<f64>,
    point_a: &Vector3<f64>,
) -> Result<PlaneFit, EstimateError> {
    let k = x_we.len();
    if k < 2 {
        return Err(EstimateError::TooFewData {
            what: "end-effector poses",
            got: k,
            need: 2,
        });
    }
    let n_a = normal_a
        .try_normalize(1e-12)
        .ok_or_else(|| EstimateError::Invalid("face normal of A has zero length".into()))?;
    let mut ws = Vec::with_capacity(k);
    for (i, x) in x_we.iter().enumerate() {
        if !x.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(EstimateError::NonFinite {
                what: "end-effector pose",
                index: i,
            });
        }
        let x_wa = x * x_ea;
        // B's face normal is -n (either sign gives the same plane; keep -n for clarity).
        let n = -(x_wa.rotation * n_a);
        let o = x_wa.transform_point(&(*point_a).into()).coords;
        let d = n.dot(&o); // plane n.x = d  <=>  w.x + 1 = 0 with w = -n/d
        if d.abs() < 1e-9 {
            return Err(EstimateError::Invalid(format!(
                "the face at pose {i} passes through the world origin; Eq. 35 cannot express it"
            )));
        }
        ws.push(-n / d);
    }
    let mean = ws.iter().sum::<Vector3<f64>>() / k as f64;
    let mut cov = nalgebra::Matrix3::zeros();
    let mut resid = DVector::zeros(k);
    for (i, w) in ws.iter().enumerate() {
        let d = w - mean;
        cov += d * d.transpose();
        // Residual: offset of this pose's face point from the mean plane (m).
        resid[i] = d.norm() / mean.norm_squared();
    }
    cov /= (k - 1) as f64 * k as f64;
    let rms = (resid.norm_squared() / k as f64).sqrt();
    Ok(PlaneFit {
        w: mean,
        estimate: Estimate {
            names: names(&["a", "b", "c"]),
            params: DVector::from_column_slice(mean.as_slice()),
            covariance: DMatrix::from_fn(3, 3, |i, j| cov[(i, j)]),
            rms,
            residuals: k,
            iterations: 1,
            converged: true,
            method: "mean".into(),
        },
    })
}

fn check_points(points: &[Vector3<f64>], need: usize) -> Result<(), EstimateError> {
    if points.len() < need {
        return Err(EstimateError::TooFewData {
            what: "contact points",
            got: points.len(),
            need,
        });
    }
    check_finite("contact point", points)
}

/// Requires the centred points to span at least `dims` dimensions.
fn check_spread(points: &[Vector3<f64>], dims: usize) -> Result<(), EstimateError> {
    let k = points.len() as f64;
    let c = points.iter().sum::<Vector3<f64>>() / k;
    let mut s = nalgebra::Matrix3::zeros();
    for p in points {
        let d = p - c;
        s += d * d.transpose();
    }
    let mut ev = s.symmetric_eigenvalues().map(|x| x.max(0.0).sqrt());
    ev.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    if ev[0] == 0.0 {
        return Err(EstimateError::Undetermined {
            dof: "the plane (all contact points coincide)".into(),
            relative_singular_value: 0.0,
        });
    }
    if dims >= 2 && ev[1] / ev[0] < COLLINEAR_TOLERANCE {
        return Err(EstimateError::Undetermined {
            dof: "the rotation of the plane normal about the line of the contact points \
                  (collinear points; add an orthogonality constraint, Eq. 41)"
                .into(),
            relative_singular_value: ev[1] / ev[0],
        });
    }
    Ok(())
}

/// Solves `[P; C] w = [-1; 0]` by SVD and fills in the estimate.
fn solve(
    points: &[Vector3<f64>],
    constraint_rows: &[Vector3<f64>],
    method: &str,
) -> Result<PlaneFit, EstimateError> {
    let k = points.len();
    let m = k + constraint_rows.len();
    let a = DMatrix::from_fn(m, 3, |i, j| {
        if i < k {
            points[i][j]
        } else {
            constraint_rows[i - k][j]
        }
    });
    let b = DVector::from_fn(m, |i, _| if i < k { -1.0 } else { 0.0 });
    let svd = a.clone().svd(true, true);
    let sv = &svd.singular_values;
    let (imin, smin) = sv.argmin();
    if smin / sv.max() < SPREAD_TOLERANCE {
        let v = svd.v_t.as_ref().map(|v| v.row(imin).transpose());
        let dir = v.map_or("?".to_string(), |v| {
            format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2])
        });
        return Err(EstimateError::Undetermined {
            dof: format!(
                "the plane normal's component along {dir} (the constraint does not fix it)"
            ),
            relative_singular_value: smin / sv.max(),
        });
    }
    let w = svd.solve(&b, 0.0).map_err(|e| EstimateError::Solver {
        method: "svd",
        reason: e.to_string(),
    })?;
    let w = Vector3::new(w[0], w[1], w[2]);
    if !w.iter().all(|x| x.is_finite()) || w.norm() > 1e9 {
        return Err(EstimateError::Invalid(
            "the fitted plane passes (almost) through the world origin, which Eq. 35 cannot express"
                .into(),
        ));
    }
    let r = &a * DVector::from_column_slice(w.as_slice()) - &b;
    let n = names(&["a", "b", "c"]);
    let (covariance, _) = least_squares_covariance(&a, &r, &n)?;
    // Report the RMS of the point rows only (the constraint rows are not data).
    let rms = (r.rows(0, k).norm_squared() / k as f64).sqrt();
    Ok(PlaneFit {
        w,
        estimate: Estimate {
            names: n,
            params: DVector::from_column_slice(w.as_slice()),
            covariance,
            rms,
            residuals: k,
            iterations: 1,
            converged: true,
            method: method.into(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// A vertical face of B (normal in the table plane), `angle` about world z.
    fn face(angle: f64, dist: f64) -> (Vector3<f64>, f64) {
        (Vector3::new(angle.cos(), angle.sin(), 0.0), dist)
    }

    /// Points over an 8 cm slide along a plane n.x = d; `zigzag` adds 3 cm of sideways
    /// travel (so the points span the plane), noise `sigma` (m) in all three directions.
    fn slide(
        n: &Vector3<f64>,
        d: f64,
        count: usize,
        zigzag: bool,
        sigma: f64,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Vector3<f64>> {
        let t1 = n.cross(&Vector3::z()).normalize();
        let t2 = n.cross(&t1);
        let base = n * d + t2 * 0.05;
        let noise = Normal::new(0.0, sigma).unwrap();
        (0..count)
            .map(|i| {
                let s = i as f64 / (count - 1) as f64;
                let side = if zigzag {
                    0.015 * (s * 20.0).sin()
                } else {
                    0.0
                };
                base + t1 * (0.08 * s - 0.04)
                    + t2 * side
                    + Vector3::new(noise.sample(rng), noise.sample(rng), noise.sample(rng))
            })
            .collect()
    }

    #[test]
    fn plane_recovers_truth_within_its_sigma_and_sigma_matches_spread() {
        let (n, d) = face(0.3, 0.45);
        let n = (n + Vector3::new(0.0, 0.0, 0.2)).normalize();
        let w_true = -n / d;
        let seeds = 40;
        let mut errs = Vec::new();
        let mut sig = Vector3::<f64>::zeros();
        for seed in 0..seeds {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let pts = slide(&n, d, 2000, true, 20e-6, &mut rng);
            let fit = fit_plane(&pts).unwrap();
            let s = fit.estimate.sigma();
            for i in 0..3 {
                assert!(
                    (fit.w[i] - w_true[i]).abs() < 4.0 * s[i],
                    "seed {seed} coef {i}"
                );
                sig[i] += s[i] / seeds as f64;
            }
            errs.push(fit.w - w_true);
        }
        for i in 0..3 {
            let spread = (errs.iter().map(|e| e[i] * e[i]).sum::<f64>() / seeds as f64).sqrt();
            let ratio = sig[i] / spread;
            assert!(
                (0.5..2.0).contains(&ratio),
                "coef {i}: sigma/spread = {ratio}"
            );
        }
    }

    #[test]
    fn table_constrained_slide_recovers_the_angle() {
        // A straight (collinear) slide along a vertical face: only the constrained fit works.
        let (n, d) = face(-0.0864, 0.5);
        let seeds = 40;
        let mut errs = Vec::new();
        let mut mean_sigma = 0.0;
        for seed in 0..seeds {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
            let pts = slide(&n, d, 2000, false, 20e-6, &mut rng);
            let fit = fit_plane_orthogonal(&pts, &[Vector3::z()], None).unwrap();
            let (a, s) = fit.angle_about(&Vector3::z(), &Vector3::x()).unwrap();
            assert!(
                (a - -0.0864).abs() < 4.0 * s,
                "seed {seed}: {a} vs -0.0864, sigma {s}"
            );
            errs.push(a + 0.0864);
            mean_sigma += s / seeds as f64;
            // The offset of the plane at the slide's middle is known to micrometres.
            let t2 = n.cross(&n.cross(&Vector3::z()).normalize());
            let mid = n * d + t2 * 0.05;
            assert!(fit.signed_distance(&mid).abs() < 4.0 * fit.offset_sigma_at(&mid));
        }
        let spread = (errs.iter().map(|e| e * e).sum::<f64>() / seeds as f64).sqrt();
        let ratio = mean_sigma / spread;
        assert!((0.5..2.0).contains(&ratio), "sigma/spread = {ratio}");
        // 20 um over 8 cm: the angle is known to a few 1e-5 rad.
        assert!(mean_sigma < 1e-4 && mean_sigma > 1e-6, "{mean_sigma}");
    }

    #[test]
    fn line_plane_allows_a_straight_slide() {
        // A straight edge of A along world z lies in a vertical face: same geometry as above.
        let (n, d) = face(0.2, 0.4);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let pts = slide(&n, d, 1800, false, 20e-6, &mut rng);
        let fit = fit_line_plane(&pts, &Vector3::z(), None).unwrap();
        let nn = fit.normal_toward(&n);
        let s = fit.angle_about(&Vector3::z(), &n).unwrap();
        assert!(s.0.abs() < 4.0 * s.1, "{s:?}");
        assert!(nn.dot(&n) > 1.0 - 1e-6);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let (n, d) = face(0.2, 0.4);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let line = slide(&n, d, 100, false, 0.0, &mut rng);
        match fit_plane(&line) {
            Err(EstimateError::Undetermined { dof, .. }) => assert!(dof.contains("collinear")),
            other => panic!("{other:?}"),
        }
        // A constraint along the line itself does not fix the plane either.
        let along = n.cross(&Vector3::z());
        assert!(matches!(
            fit_plane_orthogonal(&line, &[along], None),
            Err(EstimateError::Undetermined { .. })
        ));
        assert!(matches!(
            fit_plane(&line[..2]),
            Err(EstimateError::TooFewData {
                got: 2,
                need: 3,
                ..
            })
        ));
        let mut bad = line.clone();
        bad[5].x = f64::NAN;
        assert!(matches!(
            fit_plane_orthogonal(&bad, &[Vector3::z()], None),
            Err(EstimateError::NonFinite { index: 5, .. })
        ));
        let same = vec![Vector3::new(0.1, 0.2, 0.3); 10];
        assert!(matches!(
            fit_plane_orthogonal(&same, &[Vector3::z()], None),
            Err(EstimateError::Undetermined { .. })
        ));
    }

    #[test]
    fn plane_plane_averages_the_face_of_a() {
        use crate::math::pose_from_translation_axis_angle as pose;
        // A's face z_a = 0 with normal -z_a (its bottom), lying on a tilted table of B.
        let table_n = Vector3::new(0.02, -0.01, 1.0).normalize();
        let d = -0.1; // table_n . x = d
        let r_tab = nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &table_n).unwrap();
        let x_ea = pose(&Vector3::new(0.0, 0.0, 0.1), &Vector3::new(0.1, 0.0, 0.0));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let noise = Normal::new(0.0, 1e-5).unwrap();
        let x_we: Vec<Pose> = (0..500)
            .map(|i| {
                let s = i as f64 / 499.0;
                // x_wa: on the table, slid 8 cm and turned; small orientation noise.
                let spin = nalgebra::UnitQuaternion::from_axis_angle(
                    &Vector3::z_axis(),
                    0.3 * s + noise.sample(&mut rng),
                );
                let tilt = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(
                    noise.sample(&mut rng),
                    noise.sample(&mut rng),
                    0.0,
                ));
                let rot = r_tab * tilt * spin;
                let p = table_n * d
                    + r_tab * Vector3::new(0.4 + 0.08 * s, 0.1, 0.0)
                    + table_n * noise.sample(&mut rng);
                Pose::from_parts(p.into(), rot) * x_ea.inverse()
            })
            .collect();
        let fit = fit_plane_plane(&x_we, &x_ea, &-Vector3::z(), &Vector3::zeros()).unwrap();
        let w_true = -table_n / d;
        let s = fit.estimate.sigma();
        for i in 0..3 {
            assert!((fit.w[i] - w_true[i]).abs() < 4.0 * s[i] + 1e-12, "{i}");
        }
        assert!(fit.normal_toward(&Vector3::z()).dot(&table_n) > 1.0 - 1e-8);
        assert!(fit_plane_plane(&x_we[..1], &x_ea, &Vector3::z(), &Vector3::zeros()).is_err());
    }
}
