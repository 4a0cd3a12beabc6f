//! A thin wrapper over the `levenberg-marquardt` crate (Eqs. 45-49): residual and Jacobian
//! closures in, an [`Estimate`] with `s^2 (J^T J)^-1` from the final Jacobian out.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};

use super::estimate::{least_squares_covariance, Estimate, EstimateError};

/// Options of the Levenberg-Marquardt fits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmOptions {
    /// Relative tolerance on the cost and the step (the crate's `ftol`/`xtol`); 1e-12 is
    /// well below the 1e-5 relative precision that 20 um noise over 8 cm allows.
    pub tolerance: f64,
    /// Budget: at most `patience * (n + 1)` residual evaluations (n parameters).
    pub patience: usize,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            tolerance: 1e-12,
            patience: 100,
        }
    }
}

struct Problem<R, J> {
    x: DVector<f64>,
    residual: R,
    jacobian: J,
}

impl<R, J> LeastSquaresProblem<f64, Dyn, Dyn> for Problem<R, J>
where
    R: Fn(&DVector<f64>) -> DVector<f64>,
    J: Fn(&DVector<f64>) -> DMatrix<f64>,
{
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = (self.residual)(&self.x);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let j = (self.jacobian)(&self.x);
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Minimises `|r(x)|^2 / 2` from `x0`. The rank of the Jacobian is checked at the start
/// (so that an undetermined DOF is an error, not a wandering solver) and at the end (for
/// the covariance). `iterations` of the estimate counts residual evaluations.
pub(crate) fn levenberg_marquardt<R, J>(
    x0: DVector<f64>,
    names: Vec<String>,
    residual: R,
    jacobian: J,
    opts: &LmOptions,
) -> Result<Estimate, EstimateError>
where
    R: Fn(&DVector<f64>) -> DVector<f64>,
    J: Fn(&DVector<f64>) -> DMatrix<f64>,
{
    let j0 = jacobian(&x0);
    if !j0.iter().all(|v| v.is_finite()) || !residual(&x0).iter().all(|v| v.is_finite()) {
        return Err(EstimateError::Solver {
            method: "levenberg-marquardt",
            reason: "residuals or Jacobian are not finite at the initial guess".into(),
        });
    }
    super::estimate::inverse_normal_matrix(&j0, &names)?;
    let problem = Problem {
        x: x0,
        residual,
        jacobian,
    };
    let (p, report) = LevenbergMarquardt::new()
        .with_ftol(opts.tolerance)
        .with_xtol(opts.tolerance)
        .with_patience(opts.patience)
        .minimize(problem);
    if matches!(
        report.termination,
        levenberg_marquardt::TerminationReason::Numerical(_)
            | levenberg_marquardt::TerminationReason::User(_)
    ) {
        return Err(EstimateError::Solver {
            method: "levenberg-marquardt",
            reason: format!("{:?}", report.termination),
        });
    }
    let r = (p.residual)(&p.x);
    let j = (p.jacobian)(&p.x);
    let (covariance, rms) = least_squares_covariance(&j, &r, &names)?;
    Ok(Estimate {
        names,
        params: p.x,
        covariance,
        rms,
        residuals: r.len(),
        iterations: report.number_of_evaluations,
        converged: report.termination.was_successful(),
        method: "levenberg-marquardt".into(),
    })
}
