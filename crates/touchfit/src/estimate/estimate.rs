//! The result of every fit, its covariance, and the one error enum of the estimation area.
//!
//! Every estimator of Chapter 4 returns an [`Estimate`]: the fitted parameters with their
//! names, the RMS residual, the iteration count, whether the solver converged, and a
//! covariance so that callers can report a standard deviation per DOF. For least-squares
//! fits the covariance is the classical `s^2 (J^T J)^-1` at the solution, `J` the Jacobian
//! of the residuals w.r.t. the parameters and `s^2 = sum r_i^2 / (m - n)` the residual
//! variance (m residuals, n parameters); it is exact for linear problems with independent,
//! equal-variance noise and first-order for the non-linear ones.

use nalgebra::{DMatrix, DVector};

/// Errors of the estimation area (fits of Chapter 4 and the update of 4.4).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    /// Fewer data than the fit needs.
    #[error("{what}: {got} given, at least {need} needed")]
    TooFewData {
        /// Which input (points, poses, ...).
        what: &'static str,
        /// How many were given.
        got: usize,
        /// How many the fit needs.
        need: usize,
    },
    /// A NaN or infinity in the input.
    #[error("{what} {index} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the offending item.
        index: usize,
    },
    /// The data do not determine a DOF (collinear points, a move too short, a symmetric
    /// feature): the Jacobian is rank deficient in the direction of `dof`.
    #[error(
        "the data do not determine {dof} (relative singular value {relative_singular_value:.2e}; \
         collinear points, a too short move, or a symmetric feature?)"
    )]
    Undetermined {
        /// The parameter (or combination) that is not determined.
        dof: String,
        /// Smallest singular value of the column-normalised Jacobian over the largest.
        relative_singular_value: f64,
    },
    /// An input that is malformed for this fit (wrong length, zero axis, ...).
    #[error("invalid input: {0}")]
    Invalid(String),
    /// The solver failed numerically (not merely "did not converge", which is reported in
    /// [`Estimate::converged`]).
    #[error("{method} failed: {reason}")]
    Solver {
        /// The solver.
        method: &'static str,
        /// What went wrong.
        reason: String,
    },
}

/// A fitted parameter vector with its uncertainty and the solver's report.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Parameter names, one per entry of `params` ("a", "phi", "b.tx", ...).
    pub names: Vec<String>,
    /// The fitted parameters (units per name: metres, radians, or plane coefficients 1/m).
    pub params: DVector<f64>,
    /// Covariance of `params` (n x n, same order). See the module docs for how it is made.
    pub covariance: DMatrix<f64>,
    /// Root-mean-square residual at the solution (units of the fit's residual: metres for
    /// distances, dimensionless for the algebraic plane residual `1 + w.p`).
    pub rms: f64,
    /// Number of residuals (data rows) that entered the fit.
    pub residuals: usize,
    /// Solver iterations (or function evaluations for the LM fits, see each fit).
    pub iterations: usize,
    /// Whether the solver met its convergence test (linear solves always converge).
    pub converged: bool,
    /// Which solver produced this ("svd", "levenberg-marquardt", "nelder-mead", ...).
    pub method: String,
}

impl Estimate {
    /// Whether the data determine the standard deviations: a least-squares fit with as many
    /// residuals as parameters (zero residual degrees of freedom, e.g. a plane through
    /// exactly 3 points) fits exactly and says nothing about the noise; its covariance is
    /// then NaN rather than a made-up number. Every other covariance is finite (the fits
    /// return an error otherwise).
    #[must_use]
    pub fn sigma_determined(&self) -> bool {
        self.covariance.iter().all(|v| v.is_finite())
    }

    /// Standard deviation per parameter: the square roots of the covariance diagonal; NaN
    /// when not [determined](Estimate::sigma_determined).
    #[must_use]
    pub fn sigma(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.params.len(),
            (0..self.params.len()).map(|i| std_dev(self.covariance[(i, i)])),
        )
    }

    /// Value and standard deviation of the parameter called `name`, if there is one.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<(f64, f64)> {
        let i = self.names.iter().position(|n| n == name)?;
        Some((self.params[i], std_dev(self.covariance[(i, i)])))
    }
}

/// The square root of a variance, rounding noise below zero clamped to 0 and NaN kept
/// (`f64::max` would turn an undetermined NaN variance into a sigma of 0).
fn std_dev(variance: f64) -> f64 {
    if variance.is_nan() {
        f64::NAN
    } else {
        variance.max(0.0).sqrt()
    }
}

/// Relative singular value below which a column-normalised Jacobian counts as rank
/// deficient. Column normalisation makes the test independent of units (metres vs
/// radians); 1e-9 is far above rounding (1e-16 relative) and far below anything a real
/// move produces (an 8 cm slide with 20 um noise gives ~1e-3).
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Checks that `jac` (m x n) has full column rank and returns `(J^T J)^-1` via the SVD of
/// the column-normalised `J` (never forming the normal equations: their condition number
/// is the square of J's).
///
/// On rank deficiency, the error names the parameter with the largest component in the
/// null direction, or the combination if two share it (`names` are the column names).
pub fn inverse_normal_matrix(
    jac: &DMatrix<f64>,
    names: &[String],
) -> Result<DMatrix<f64>, EstimateError> {
    let (m, n) = jac.shape();
    if m < n {
        return Err(EstimateError::TooFewData {
            what: "residuals",
            got: m,
            need: n,
        });
    }
    // Column scaling: J = Js D with D = diag(column norms).
    let mut scale = DVector::zeros(n);
    for j in 0..n {
        let c = jac.column(j).norm();
        if !c.is_finite() {
            return Err(EstimateError::Solver {
                method: "covariance",
                reason: format!("Jacobian column {} is not finite", names[j]),
            });
        }
        scale[j] = c;
    }
    // A column that is rounding noise next to the others (a sphere's rotation column is
    // ~1e-17) is a DOF the data do not see; normalising it would hide that.
    let cmax = scale.max();
    let unseen: Vec<usize> = (0..n)
        .filter(|&j| scale[j] <= RANK_TOLERANCE * cmax)
        .collect();
    if let Some(&j0) = unseen.first() {
        return Err(EstimateError::Undetermined {
            dof: name_list(unseen.iter().map(|&j| names[j].as_str())),
            relative_singular_value: scale[j0] / cmax.max(f64::MIN_POSITIVE),
        });
    }
    let mut js = jac.clone();
    for j in 0..n {
        let s = scale[j];
        js.column_mut(j).scale_mut(1.0 / s);
    }
    let svd = js.svd(false, true);
    let v_t = svd.v_t.ok_or_else(|| EstimateError::Solver {
        method: "covariance",
        reason: "SVD did not converge".into(),
    })?;
    let sv = &svd.singular_values;
    let smax = sv.max();
    let (imin, smin) = sv.argmin();
    let rel = if smax > 0.0 { smin / smax } else { 0.0 };
    if rel < RANK_TOLERANCE {
        // Every parameter that lies mostly in the null space is undetermined on its own;
        // with none such, the null direction is a combination.
        let null: Vec<usize> = (0..n)
            .filter(|&k| smax <= 0.0 || sv[k] / smax < RANK_TOLERANCE)
            .collect();
        let alone: Vec<&str> = (0..n)
            .filter(|&j| null.iter().map(|&k| v_t[(k, j)].powi(2)).sum::<f64>() > 0.75)
            .map(|j| names[j].as_str())
            .collect();
        let dof = if alone.is_empty() {
            let first = describe_direction(&v_t.row(imin).transpose(), names);
            match null.len() {
                0 | 1 => first,
                k => format!("{first} (and {} more directions)", k - 1),
            }
        } else {
            name_list(alone.into_iter())
        };
        return Err(EstimateError::Undetermined {
            dof,
            relative_singular_value: rel,
        });
    }
    // (Js^T Js)^-1 = V S^-2 V^T, then undo the scaling: (J^T J)^-1 = D^-1 (...) D^-1.
    let mut inv = DMatrix::zeros(n, n);
    for k in 0..n {
        let vk = v_t.row(k).transpose();
        inv += (&vk * vk.transpose()) / (sv[k] * sv[k]);
    }
    for i in 0..n {
        for j in 0..n {
            inv[(i, j)] /= scale[i] * scale[j];
        }
    }
    Ok(inv)
}

/// Names the parameter(s) dominating a (null) direction in parameter space.
/// Parameter names for a message: `a`, `a and b`, `a, b and c`.
fn name_list<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let v: Vec<&str> = names.collect();
    match v.as_slice() {
        [] => String::new(),
        [one] => (*one).to_string(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

fn describe_direction(v: &DVector<f64>, names: &[String]) -> String {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    let top = v[idx[0]].abs();
    let parts: Vec<&str> = idx
        .iter()
        .take_while(|&&i| v[i].abs() > 0.5 * top)
        .map(|&i| names[i].as_str())
        .collect();
    if parts.len() == 1 {
        parts[0].to_string()
    } else {
        format!("the combination of {}", parts.join(", "))
    }
}

/// `s^2 (J^T J)^-1` with `s^2 = |r|^2 / (m - n)`; also returns the RMS of `r`.
///
/// With `m == n` (no residual degrees of freedom) `s^2` is undetermined and the covariance
/// is NaN (see [`Estimate::sigma_determined`]); it used to divide by 1 instead and report
/// rounding noise (5e-12 m) as the fit's sigma. A covariance that overflows or is NaN for
/// any other reason is an error.
pub fn least_squares_covariance(
    jac: &DMatrix<f64>,
    residuals: &DVector<f64>,
    names: &[String],
) -> Result<(DMatrix<f64>, f64), EstimateError> {
    let (m, n) = jac.shape();
    let inv = inverse_normal_matrix(jac, names)?;
    let ss = residuals.norm_squared();
    let rms = (ss / residuals.len().max(1) as f64).sqrt();
    if m == n {
        return Ok((DMatrix::from_element(n, n, f64::NAN), rms));
    }
    let cov = inv * (ss / (m - n) as f64);
    if let Some(k) = cov.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::Solver {
            method: "covariance",
            reason: format!(
                "the covariance entry ({}, {}) is not finite (residual sum of squares {ss:e})",
                names.get(k % n).map_or("?", String::as_str),
                names.get(k / n).map_or("?", String::as_str)
            ),
        });
    }
    Ok((cov, rms))
}

/// Checks that every vector is finite.
pub(crate) fn check_finite<'a, I>(what: &'static str, items: I) -> Result<(), EstimateError>
where
    I: IntoIterator<Item = &'a nalgebra::Vector3<f64>>,
{
    for (index, p) in items.into_iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(EstimateError::NonFinite { what, index });
        }
    }
    Ok(())
}

/// Names as owned strings.
pub(crate) fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_matches_direct_inverse_on_full_rank() {
        let j = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 1.0, 1.0, 1.0, 2.0, 1.0, 3.0]);
        let inv = inverse_normal_matrix(&j, &names(&["c", "m"])).unwrap();
        let direct = (j.transpose() * &j).try_inverse().unwrap();
        assert!((inv - direct).norm() < 1e-12);
    }

    /// Issue 18: three residuals for three parameters fit exactly; the sigma is
    /// undetermined (NaN), not the rounding noise divided by one.
    #[test]
    fn zero_residual_dof_leaves_sigma_undetermined() {
        let j = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 1.0, 1.0, 1.0]);
        let r = DVector::from_row_slice(&[1e-12, -2e-12, 3e-13]);
        let (cov, rms) = least_squares_covariance(&j, &r, &names(&["a", "b", "c"])).unwrap();
        assert!(cov.iter().all(|v| v.is_nan()), "{cov}");
        assert!(rms > 0.0);
        let e = Estimate {
            names: names(&["a", "b", "c"]),
            params: DVector::zeros(3),
            covariance: cov,
            rms,
            residuals: 3,
            iterations: 1,
            converged: true,
            method: "svd".into(),
        };
        assert!(!e.sigma_determined());
        assert!(e.sigma().iter().all(|s| s.is_nan()), "{}", e.sigma());
        assert!(e.get("b").unwrap().1.is_nan());
        // One more residual: a finite covariance.
        let j4 = j.insert_row(3, 0.0);
        let mut j4 = j4;
        j4[(3, 0)] = 1.0;
        let r4 = DVector::from_row_slice(&[1e-3, -2e-3, 3e-4, 1e-3]);
        let (cov, _) = least_squares_covariance(&j4, &r4, &names(&["a", "b", "c"])).unwrap();
        assert!(cov.iter().all(|v| v.is_finite()));
        // Residuals that overflow when squared: an error, not an infinite sigma.
        let big = DVector::from_row_slice(&[1e200, 1e200, 1e200, 1e200]);
        let e = least_squares_covariance(&j4, &big, &names(&["a", "b", "c"])).unwrap_err();
        assert!(matches!(e, EstimateError::Solver { .. }), "{e}");
    }

    #[test]
    fn rank_deficiency_names_the_dof() {
        // Column "b" is twice column "a": the null direction mixes both.
        let j = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 2.0, 4.0, 1.0, 3.0, 6.0, 5.0]);
        let e = inverse_normal_matrix(&j, &names(&["a", "b", "c"])).unwrap_err();
        match e {
            EstimateError::Undetermined { dof, .. } => {
                assert!(dof.contains('a') && dof.contains('b'))
            }
            other => panic!("{other:?}"),
        }
        let z = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 0.0]);
        let e = inverse_normal_matrix(&z, &names(&["x", "y"])).unwrap_err();
        assert!(matches!(e, EstimateError::Undetermined { ref dof, .. } if dof == "y"));
    }
}
