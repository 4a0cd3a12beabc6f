//! Convex-mesh pose fit (dissertation 4.3.2, Fig. 18): the average MTD between A (at
//! `x_we(t) * x_ea`) and B (at `x_wb`) over all sampled poses, minimised by Nelder-Mead or
//! Hooke-Jeeves over a chosen subset of the 12 pose parameters of `x_wb` and `x_ea`.
//!
//! The distance is a closure `(x_wa, x_wb) -> signed distance` (positive apart, negative
//! overlapping, as the MTD of 2.4), so that any MTD (exact or fast, between meshes or
//! features) plugs in. The cost over the poses is evaluated in parallel (rayon).
//!
//! # Parameters
//! Each free DOF is a correction of the initial pose: `b.tx, b.ty, b.tz` translate B in
//! world axes, `b.rx, b.ry, b.rz` rotate B about world-parallel axes through B's origin
//! (`x_wb = (t0 + dt, Rot(dr) R0)`); `a.*` do the same for `x_ea` in E's axes through A's
//! origin. Rotation parameters compose as one rotation vector.
//!
//! # Uncertainty
//! A direct search has no Jacobian. At the optimum the fit takes the per-pose signed
//! distances `d_i` as residuals and their Jacobian `J` by central finite differences
//! (steps [`MeshFitOptions::fd_step_m`], [`MeshFitOptions::fd_step_rad`]) and reports
//! `s^2 (J^T J)^-1` with `s^2 = sum d_i^2 / (k - n)`: the covariance a least-squares fit
//! of the same residuals would have. With the mean-absolute cost of Fig. 18 (an L1 fit)
//! the true spread is up to ~1.25x larger for Gaussian noise (the L1 efficiency), which
//! the tests allow for; [`MeshCost::MeanSquare`] matches the model exactly.

use nalgebra::{DMatrix, DVector, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use super::direct_search::{
    hooke_jeeves, nelder_mead, Bounds, DirectSearchOptions, DirectSearchReport,
};
use super::estimate::{least_squares_covariance, Estimate, EstimateError};
use crate::geometry::{mtd_exact, ConvexMesh, MtdFast, MtdMethod};
use crate::math::Pose;

/// One of the 12 pose parameters a mesh fit may free (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PoseDof {
    /// B translation along world x.
    BTx,
    /// B translation along world y.
    BTy,
    /// B translation along world z.
    BTz,
    /// B rotation about world x (through B's origin).
    BRx,
    /// B rotation about world y.
    BRy,
    /// B rotation about world z.
    BRz,
    /// A translation along E's x (the grasp `x_ea`).
    ATx,
    /// A translation along E's y.
    ATy,
    /// A translation along E's z.
    ATz,
    /// A rotation about E's x (through A's origin).
    ARx,
    /// A rotation about E's y.
    ARy,
    /// A rotation about E's z.
    ARz,
}

impl PoseDof {
    /// All twelve, in order.
    pub const ALL: [PoseDof; 12] = [
        PoseDof::BTx,
        PoseDof::BTy,
        PoseDof::BTz,
        PoseDof::BRx,
        PoseDof::BRy,
        PoseDof::BRz,
        PoseDof::ATx,
        PoseDof::ATy,
        PoseDof::ATz,
        PoseDof::ARx,
        PoseDof::ARy,
        PoseDof::ARz,
    ];

    /// The name used in estimates and files: "b.tx" ... "a.rz".
    #[must_use]
    pub fn name(self) -> &'static str {
        [
            "b.tx", "b.ty", "b.tz", "b.rx", "b.ry", "b.rz", "a.tx", "a.ty", "a.tz", "a.rx", "a.ry",
            "a.rz",
        ][self.index()]
    }

    /// Parses "b.tx" ... "a.rz".
    pub fn parse(s: &str) -> Result<PoseDof, EstimateError> {
        PoseDof::ALL
            .iter()
            .copied()
            .find(|d| d.name() == s)
            .ok_or_else(|| {
                EstimateError::Invalid(format!(
                    "unknown DOF {s:?} (expected b.tx, b.ty, b.tz, b.rx, b.ry, b.rz or the same with a.)"
                ))
            })
    }

    fn index(self) -> usize {
        PoseDof::ALL.iter().position(|d| *d == self).unwrap_or(0)
    }

    /// Whether this is a rotation (radians) rather than a translation (metres).
    #[must_use]
    pub fn is_rotation(self) -> bool {
        matches!(self.index() % 6, 3..=5)
    }
}

/// The poses `(x_wb, x_ea)` for parameter corrections `params` of the free DOFs `free`.
#[must_use]
pub fn poses_from_params(
    x_wb0: &Pose,
    x_ea0: &Pose,
    free: &[PoseDof],
    params: &DVector<f64>,
) -> (Pose, Pose) {
    let mut v = [0.0; 12];
    for (k, d) in free.iter().enumerate() {
        v[d.index()] = params[k];
    }
    let apply = |x0: &Pose, o: usize| {
        let dt = Vector3::new(v[o], v[o + 1], v[o + 2]);
        let dr = UnitQuaternion::from_scaled_axis(Vector3::new(v[o + 3], v[o + 4], v[o + 5]));
        Pose::from_parts(
            Translation3::from(x0.translation.vector + dt),
            dr * x0.rotation,
        )
    };
    (apply(x_wb0, 0), apply(x_ea0, 6))
}

/// Which cost over the per-pose signed distances `d_i` the mesh fit minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshCost {
    /// Fig. 18: the mean of `MTD+ = |d_i|`.
    MeanAbs,
    /// The mean of `d_i^2`: smooth at the optimum and consistent with the covariance.
    MeanSquare,
}

/// The direct search used by [`fit_mesh`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectSearchMethod {
    /// Nelder-Mead simplex [55].
    NelderMead,
    /// Hooke-Jeeves pattern search [27].
    HookeJeeves,
}

/// Options of [`fit_mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFitOptions {
    /// The minimiser.
    pub method: DirectSearchMethod,
    /// The cost.
    pub cost: MeshCost,
    /// Bounds on the corrections, one per free DOF (from the physical model, 4.3.2), or
    /// `None` for unbounded.
    pub bounds: Option<Bounds>,
    /// Initial step per free DOF; `None` takes 5 mm and 0.02 rad (about the initial error
    /// the dissertation's experiments started with divided by four).
    pub step: Option<DVector<f64>>,
    /// Stopping rules.
    pub search: DirectSearchOptions,
    /// Coarse-to-fine: if `Some(k)` with `k` less than the number of poses, the direct
    /// search runs on `k` evenly strided poses only, and its optimum is then polished on
    /// all poses by at most [`MeshFitOptions::polish_iterations`] Gauss-Newton steps on the
    /// per-pose signed distances (finite-difference Jacobian, steps halved until the sum
    /// of squares decreases, bounds respected). The result is then the least-squares
    /// optimum of the signed MTDs, i.e. that of [`MeshCost::MeanSquare`]. Most of a
    /// direct search's evaluations are spent far from the optimum, where a subset tells
    /// the way as well as the full set; this cuts the full-set evaluations from ~800 to
    /// ~40 for 6 DOFs.
    pub coarse_poses: Option<usize>,
    /// Gauss-Newton steps of the polish after a coarse search (default 3).
    pub polish_iterations: usize,
    /// `x_tolerance` of the coarse search (fraction of the initial step; default 1e-3, i.e.
    /// 5 um and 2e-5 rad): the polish takes it from there, so the subset search need not
    /// resolve what only the full set can.
    pub coarse_tolerance: f64,
    /// Finite-difference step for the covariance, translations (m). 1e-5 m: above the
    /// rounding of a distance of ~0.5 m (1e-16 relative) by far, below the 1e-4 m scale on
    /// which the closest features of ~200-vertex meshes change.
    pub fd_step_m: f64,
    /// Finite-difference step for the covariance, rotations (rad).
    pub fd_step_rad: f64,
}

impl Default for MeshFitOptions {
    fn default() -> Self {
        MeshFitOptions {
            method: DirectSearchMethod::NelderMead,
            cost: MeshCost::MeanAbs,
            bounds: None,
            step: None,
            search: DirectSearchOptions::default(),
            coarse_poses: None,
            polish_iterations: 3,
            coarse_tolerance: 1e-3,
            fd_step_m: 1e-5,
            fd_step_rad: 1e-4,
        }
    }
}

/// Result of [`fit_mesh`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFit {
    /// Fitted pose of B.
    pub x_wb: Pose,
    /// Fitted grasp.
    pub x_ea: Pose,
    /// The corrections of the free DOFs (names "b.tx" ...), their covariance (see the
    /// module docs), `rms` of the per-pose signed distances (m).
    pub estimate: Estimate,
    /// The cost at the optimum (m for MeanAbs, m^2 for MeanSquare).
    pub cost: f64,
    /// Cost evaluations of the direct search (over the subset when coarse) plus evaluations
    /// of the per-pose distances over all poses (polish and covariance Jacobian).
    pub evaluations: usize,
}

/// Per-pose signed distances for the given poses, in parallel.
pub fn signed_distances<D>(x_we: &[Pose], x_ea: &Pose, x_wb: &Pose, distance: &D) -> Vec<f64>
where
    D: Fn(&Pose, &Pose) -> f64 + Sync,
{
    x_we.par_iter()
        .map(|x| distance(&(x * x_ea), x_wb))
        .collect()
}

/// The cost of Fig. 18 (or the mean square) for the given poses, in parallel.
pub fn mesh_cost<D>(x_we: &[Pose], x_ea: &Pose, x_wb: &Pose, distance: &D, cost: MeshCost) -> f64
where
    D: Fn(&Pose, &Pose) -> f64 + Sync,
{
    if x_we.is_empty() {
        return f64::INFINITY; // Fig. 18, line 17
    }
    let sum: f64 = x_we
        .par_iter()
        .map(|x| {
            let d = distance(&(x * x_ea), x_wb);
            match cost {
                MeshCost::MeanAbs => d.abs(),
                MeshCost::MeanSquare => d * d,
            }
        })
        .sum();
    sum / x_we.len() as f64
}

/// Fits the free DOFs of `x_wb` and `x_ea` to the sampled end-effector poses `x_we` of an
/// exploratory move in contact (4.3.2), from the initial `x_wb0`, `x_ea0`.
///
/// The stages: the direct search of Fig. 18 (over an evenly spaced subset of the poses when
/// `opts.coarse_poses` asks for one), then Gauss-Newton polishing on all poses after a
/// coarse search, then the covariance from the Jacobian of the per-pose distances.
///
/// Errors: no poses, fewer poses than free DOFs, a DOF the data do not determine (e.g.
/// translating B along the face that A slid on), bad bounds or steps.
pub fn fit_mesh<D>(
    x_we: &[Pose],
    x_ea0: &Pose,
    x_wb0: &Pose,
    free: &[PoseDof],
    distance: D,
    opts: &MeshFitOptions,
) -> Result<MeshFit, EstimateError>
where
    D: Fn(&Pose, &Pose) -> f64 + Sync,
{
    check_fit_inputs(x_we, free)?;
    let fit = MeshProblem {
        x_we,
        x_ea0,
        x_wb0,
        free,
        distance: &distance,
        opts,
    };
    let n = free.len();
    let step = opts.step.clone().unwrap_or_else(|| {
        // 5 mm along a translation, 0.02 rad about a rotation.
        DVector::from_iterator(
            n,
            free.iter()
                .map(|d| if d.is_rotation() { 0.02 } else { 0.005 }),
        )
    });
    let x0 = DVector::zeros(n);
    let coarse = opts.coarse_poses.filter(|&k| k > n && k < x_we.len());
    let mut report = match coarse {
        Some(k) => {
            let subset: Vec<Pose> = (0..k).map(|i| x_we[i * x_we.len() / k]).collect();
            let coarse_opts = DirectSearchOptions {
                x_tolerance: opts.coarse_tolerance.max(opts.search.x_tolerance),
                // The simplex size alone decides: the cost spread of a subset says little.
                f_tolerance: f64::INFINITY,
                ..opts.search
            };
            fit.search(&subset, &x0, &step, &coarse_opts)?
        }
        None => fit.search(x_we, &x0, &step, &opts.search)?,
    };
    let mut r = fit.residuals(&report.x);
    let mut jac = fit.jacobian(&report.x);
    let mut full_evaluations = 1 + 2 * n;
    let polished = report.x.len() == n && coarse.is_some();
    if polished {
        full_evaluations += fit.polish(&mut report, &mut r, &mut jac);
    }
    report.evaluations += full_evaluations;
    if let Some(i) = r.iter().position(|v| !v.is_finite()) {
        return Err(EstimateError::Solver {
            method: "mesh fit",
            reason: format!("the distance at pose {i} is not finite at the optimum"),
        });
    }
    let names: Vec<String> = free.iter().map(|d| d.name().to_string()).collect();
    let (covariance, rms) = least_squares_covariance(&jac, &r, &names)?;
    let (x_wb, x_ea) = poses_from_params(x_wb0, x_ea0, free, &report.x);
    Ok(MeshFit {
        x_wb,
        x_ea,
        estimate: Estimate {
            names,
            params: report.x,
            covariance,
            rms,
            residuals: x_we.len(),
            iterations: report.iterations,
            converged: report.converged,
            method: method_name(opts.method, polished).into(),
        },
        cost: report.f,
        evaluations: report.evaluations,
    })
}

/// The estimate's method: the search, and the polish when there was one.
fn method_name(method: DirectSearchMethod, polished: bool) -> &'static str {
    match (method, polished) {
        (DirectSearchMethod::NelderMead, false) => "nelder-mead",
        (DirectSearchMethod::HookeJeeves, false) => "hooke-jeeves",
        (DirectSearchMethod::NelderMead, true) => "nelder-mead (subset) + gauss-newton (all poses)",
        (DirectSearchMethod::HookeJeeves, true) => {
            "hooke-jeeves (subset) + gauss-newton (all poses)"
        }
    }
}

/// The free DOFs (some, none twice) and the poses (more than DOFs, finite) of a mesh fit.
fn check_fit_inputs(x_we: &[Pose], free: &[PoseDof]) -> Result<(), EstimateError> {
    let n = free.len();
    if n == 0 {
        return Err(EstimateError::Invalid("no free DOFs".into()));
    }
    for (i, d) in free.iter().enumerate() {
        if free[..i].contains(d) {
            return Err(EstimateError::Invalid(format!(
                "DOF {} is listed twice",
                d.name()
            )));
        }
    }
    if x_we.len() <= n {
        return Err(EstimateError::TooFewData {
            what: "end-effector poses",
            got: x_we.len(),
            need: n + 1,
        });
    }
    for (index, x) in x_we.iter().enumerate() {
        if !x.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(EstimateError::NonFinite {
                what: "end-effector pose",
                index,
            });
        }
    }
    Ok(())
}

/// One mesh fit's data and settings: the cost, the per-pose distances and their Jacobian as
/// functions of the free DOFs' corrections `p`.
struct MeshProblem<'a, D> {
    x_we: &'a [Pose],
    x_ea0: &'a Pose,
    x_wb0: &'a Pose,
    free: &'a [PoseDof],
    distance: &'a D,
    opts: &'a MeshFitOptions,
}

impl<D> MeshProblem<'_, D>
where
    D: Fn(&Pose, &Pose) -> f64 + Sync,
{
    /// The direct search of Fig. 18 over `poses` from `x0`.
    fn search(
        &self,
        poses: &[Pose],
        x0: &DVector<f64>,
        step: &DVector<f64>,
        sopts: &DirectSearchOptions,
    ) -> Result<DirectSearchReport, EstimateError> {
        let f = |p: &DVector<f64>| {
            let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, p);
            mesh_cost(poses, &x_ea, &x_wb, self.distance, self.opts.cost)
        };
        let bounds = self.opts.bounds.as_ref();
        match self.opts.method {
            DirectSearchMethod::NelderMead => nelder_mead(f, x0, step, bounds, sopts),
            DirectSearchMethod::HookeJeeves => hooke_jeeves(f, x0, step, bounds, sopts),
        }
    }

    /// Per-pose signed distances over all poses at `p`.
    fn residuals(&self, p: &DVector<f64>) -> DVector<f64> {
        let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, p);
        DVector::from_vec(signed_distances(self.x_we, &x_ea, &x_wb, self.distance))
    }

    /// The residuals' central-difference Jacobian at `p`.
    fn jacobian(&self, p: &DVector<f64>) -> DMatrix<f64> {
        let mut jac = DMatrix::zeros(self.x_we.len(), self.free.len());
        for (k, d) in self.free.iter().enumerate() {
            let h = if d.is_rotation() {
                self.opts.fd_step_rad
            } else {
                self.opts.fd_step_m
            };
            let mut xp = p.clone();
            let mut xm = p.clone();
            xp[k] += h;
            xm[k] -= h;
            let col = (self.residuals(&xp) - self.residuals(&xm)) / (2.0 * h);
            jac.set_column(k, &col);
        }
        jac
    }

    /// Gauss-Newton on all poses from a coarse search's optimum, with step halving; updates
    /// the report (point, iterations, cost over all poses), the residuals and the Jacobian
    /// there, and returns the evaluations of the per-pose distances it spent.
    fn polish(
        &self,
        report: &mut DirectSearchReport,
        r: &mut DVector<f64>,
        jac: &mut DMatrix<f64>,
    ) -> usize {
        let n = self.free.len();
        let mut evaluations = 0;
        for _ in 0..self.opts.polish_iterations {
            // Gauss-Newton step J dx = -r by SVD (rank is checked later for the covariance).
            let Ok(dx) = jac.clone().svd(true, true).solve(&(-&*r), 1e-12) else {
                break;
            };
            let ss = r.norm_squared();
            let mut t = 1.0;
            let mut improved = false;
            for _ in 0..5 {
                let mut x = &report.x + &dx * t;
                if let Some(b) = &self.opts.bounds {
                    b.clamp(&mut x);
                }
                let rn = self.residuals(&x);
                evaluations += 1;
                if rn.iter().all(|v| v.is_finite()) && rn.norm_squared() < ss {
                    report.x = x;
                    *r = rn;
                    improved = true;
                    break;
                }
                t *= 0.5;
            }
            if !improved {
                break;
            }
            *jac = self.jacobian(&report.x);
            evaluations += 2 * n;
            report.iterations += 1;
            if (&dx * t).amax() < 1e-9 {
                break;
            }
        }
        let (x_wb, x_ea) = poses_from_params(self.x_wb0, self.x_ea0, self.free, &report.x);
        report.f = mesh_cost(self.x_we, &x_ea, &x_wb, self.distance, self.opts.cost);
        evaluations
    }
}

/// [`fit_mesh`] with the signed MTD between two convex meshes (Fig. 18, Fig. 19) as the
/// distance: `MtdMethod::Fast` (GJK/EPA, polished; prepared once for all calls) or
/// `MtdMethod::Exact` (the Minkowski-difference hull, slow; the reference). An MTD that
/// fails counts as NaN, i.e. an infinitely bad candidate.
pub fn fit_meshes(
    x_we: &[Pose],
    x_ea0: &Pose,
    x_wb0: &Pose,
    free: &[PoseDof],
    mesh_a: &ConvexMesh,
    mesh_b: &ConvexMesh,
    mtd: MtdMethod,
    opts: &MeshFitOptions,
) -> Result<MeshFit, EstimateError> {
    match mtd {
        MtdMethod::Fast => {
            let fast = MtdFast::new(mesh_a, mesh_b);
            fit_mesh(
                x_we,
                x_ea0,
                x_wb0,
                free,
                |a: &Pose, b: &Pose| fast.mtd(a, b).map_or(f64::NAN, |r| r.mtd.distance),
                opts,
            )
        }
        MtdMethod::Exact => fit_mesh(
            x_we,
            x_ea0,
            x_wb0,
            free,
            |a: &Pose, b: &Pose| mtd_exact(mesh_a, a, mesh_b, b).map_or(f64::NAN, |m| m.distance),
            opts,
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pose_from_translation_axis_angle as pose;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// Signed distance of a ball (radius 1 cm at A's origin) from B's top face z_b = 0
    /// (B occupies z_b < 0): a stand-in for the MTD with a known answer.
    fn ball_on_top(x_wa: &Pose, x_wb: &Pose) -> f64 {
        let c = x_wb.inverse_transform_point(&x_wa.translation.vector.into());
        c.z - 0.01
    }

    /// Poses over a zigzag 8 cm slide of the ball on the true top face, with end-effector
    /// noise of 10 um / 1e-5 rad (what 1e-5 rad of joint noise gives at ~1 m reach).
    fn slide(x_wb: &Pose, x_ea: &Pose, k: usize, seed: u64) -> Vec<Pose> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let nt = Normal::new(0.0, 10e-6).unwrap();
        let nr = Normal::new(0.0, 1e-5).unwrap();
        (0..k)
            .map(|i| {
                let s = i as f64 / (k - 1) as f64;
                let c_b = Vector3::new(-0.04 + 0.08 * s, 0.02 * (10.0 * s).sin(), 0.01);
                let x_wa = Pose::from_parts(
                    Translation3::from(x_wb.transform_point(&c_b.into()).coords),
                    UnitQuaternion::from_scaled_axis(Vector3::new(0.1 * s, 0.0, 0.5)),
                );
                let noise = pose(
                    &Vector3::new(
                        nt.sample(&mut rng),
                        nt.sample(&mut rng),
                        nt.sample(&mut rng),
                    ),
                    &Vector3::new(
                        nr.sample(&mut rng),
                        nr.sample(&mut rng),
                        nr.sample(&mut rng),
                    ),
                );
                noise * x_wa * x_ea.inverse()
            })
            .collect()
    }

    #[test]
    fn params_map_to_poses() {
        let x_wb0 = pose(&Vector3::new(0.4, 0.0, -0.01), &Vector3::new(1.0, 0.0, 0.0));
        let x_ea0 = pose(&Vector3::new(0.0, 0.0, 0.1), &Vector3::zeros());
        let free = [PoseDof::BTz, PoseDof::BRz, PoseDof::ATx];
        let (b, a) = poses_from_params(
            &x_wb0,
            &x_ea0,
            &free,
            &DVector::from_vec(vec![0.01, 0.1, 0.002]),
        );
        assert!((b.translation.vector - Vector3::new(0.4, 0.0, 0.0)).norm() < 1e-15);
        let expect = UnitQuaternion::from_scaled_axis(Vector3::z() * 0.1) * x_wb0.rotation;
        assert!(b.rotation.angle_to(&expect) < 1e-15);
        assert!((a.translation.vector - Vector3::new(0.002, 0.0, 0.1)).norm() < 1e-15);
        assert_eq!(PoseDof::parse("a.ry").unwrap(), PoseDof::ARy);
        assert!(PoseDof::parse("c.tx").is_err());
    }

    #[test]
    fn ball_on_face_recovers_height_and_tilt_within_sigma() {
        let x_wb_true = pose(
            &Vector3::new(0.45, 0.1, 0.02),
            &Vector3::new(0.01, -0.02, 0.3),
        );
        let x_ea = pose(&Vector3::new(0.0, 0.0, 0.12), &Vector3::zeros());
        // Initial estimate 3 mm low and 1 deg off in tilt.
        let x_wb0 = pose(
            &Vector3::new(0.0, 0.0, -0.003),
            &Vector3::new(0.015, 0.01, 0.0),
        ) * x_wb_true;
        let free = [PoseDof::BTz, PoseDof::BRx, PoseDof::BRy];
        for (method, cost, seeds) in [
            (DirectSearchMethod::NelderMead, MeshCost::MeanAbs, 12u64),
            (DirectSearchMethod::HookeJeeves, MeshCost::MeanSquare, 12u64),
        ] {
            let opts = MeshFitOptions {
                method,
                cost,
                ..Default::default()
            };
            let mut errs = Vec::new();
            let mut sig = DVector::zeros(3);
            for seed in 0..seeds {
                let poses = slide(&x_wb_true, &x_ea, 2000, seed);
                let fit = fit_mesh(&poses, &x_ea, &x_wb0, &free, ball_on_top, &opts).unwrap();
                assert!(fit.estimate.converged, "{method:?}");
                // Truth for these parameters: the true top face height and tilt. Compare the
                // plane of the face (normal, offset) rather than the pose (B's spin about the
                // normal and its slide along the face are not observable).
                let n_fit = fit.x_wb.rotation * Vector3::z();
                let n_true = x_wb_true.rotation * Vector3::z();
                let s = fit.estimate.sigma();
                let dz = n_true.dot(&(fit.x_wb.translation.vector - x_wb_true.translation.vector));
                let tilt = n_true.cross(&n_fit);
                let err = DVector::from_vec(vec![dz, tilt.x, tilt.y]);
                for k in 0..3 {
                    assert!(
                        err[k].abs() < 4.0 * s[k],
                        "{method:?} seed {seed} {k}: {} vs {}",
                        err[k],
                        s[k]
                    );
                }
                sig += s / seeds as f64;
                errs.push(err);
            }
            for k in 0..3 {
                let spread = (errs.iter().map(|e| e[k] * e[k]).sum::<f64>() / seeds as f64).sqrt();
                let ratio = sig[k] / spread;
                assert!(
                    (0.5..2.0).contains(&ratio),
                    "{method:?} {k}: sigma/spread {ratio}"
                );
            }
        }
    }

    #[test]
    fn unobservable_dof_is_named() {
        let x_wb = pose(&Vector3::new(0.45, 0.1, 0.02), &Vector3::zeros());
        let x_ea = Pose::identity();
        let poses = slide(&x_wb, &x_ea, 300, 1);
        let e = fit_mesh(
            &poses,
            &x_ea,
            &x_wb,
            &[PoseDof::BTz, PoseDof::BTx],
            ball_on_top,
            &Default::default(),
        )
        .unwrap_err();
        assert!(
            matches!(e, EstimateError::Undetermined { ref dof, .. } if dof == "b.tx"),
            "{e:?}"
        );
        assert!(fit_mesh(
            &poses[..1],
            &x_ea,
            &x_wb,
            &[PoseDof::BTz],
            ball_on_top,
            &Default::default()
        )
        .is_err());
        assert!(fit_mesh(
            &poses,
            &x_ea,
            &x_wb,
            &[PoseDof::BTz, PoseDof::BTz],
            ball_on_top,
            &Default::default()
        )
        .is_err());
    }

    #[test]
    fn bounds_rule_out_the_mirror_minimum() {
        // A distance blind to inside and outside, like MTD+ (4.3.2): the ball touches the
        // face at z_b = +0.01 (truth) and, spuriously, at z_b = -0.01 (B 2 cm higher, the
        // ball inside it).
        let x_wb = pose(&Vector3::new(0.45, 0.1, 0.02), &Vector3::zeros());
        let x_ea = Pose::identity();
        let poses = slide(&x_wb, &x_ea, 500, 2);
        let dist = |a: &Pose, b: &Pose| {
            let c = b.inverse_transform_point(&a.translation.vector.into());
            c.z.abs() - 0.01
        };
        // Start 11 mm high, just past the ridge between the two minima.
        let x_wb0 = pose(&Vector3::new(0.0, 0.0, 0.011), &Vector3::zeros()) * x_wb;
        let free = [PoseDof::BTz];
        let unbounded = fit_mesh(&poses, &x_ea, &x_wb0, &free, dist, &Default::default()).unwrap();
        assert!(
            (unbounded.x_wb.translation.z - 0.04).abs() < 1e-4,
            "{}",
            unbounded.x_wb.translation.z
        );
        // The physical model: the ball rests on B, so B is not higher than where the move
        // started in contact; bound the correction of b.tz above by 0.
        let opts = MeshFitOptions {
            bounds: Some(Bounds {
                lower: DVector::from_element(1, -0.03),
                upper: DVector::from_element(1, 0.0),
            }),
            ..Default::default()
        };
        let bounded = fit_mesh(&poses, &x_ea, &x_wb0, &free, dist, &opts).unwrap();
        assert!(
            (bounded.x_wb.translation.z - 0.02).abs() < 1e-4,
            "{}",
            bounded.x_wb.translation.z
        );
        // Initial guess outside its bounds is an error, not a silent clamp.
        let bad = MeshFitOptions {
            bounds: Some(Bounds {
                lower: DVector::from_element(1, -0.03),
                upper: DVector::from_element(1, -0.001),
            }),
            ..Default::default()
        };
        assert!(fit_mesh(&poses, &x_ea, &x_wb0, &free, dist, &bad).is_err());
    }

    #[test]
    fn real_meshes_all_six_dofs_within_sigma() {
        // Three slides of a faceted cylinder (24 vertices) on a box, 300 poses; fast MTD.
        let sc = crate::estimate::synthetic::mesh_slides(300, 12, 10e-6, 1e-5, 9).unwrap();
        let x_wb0 = pose(
            &Vector3::new(0.003, -0.002, 0.002),
            &Vector3::new(0.01, -0.01, 0.02),
        ) * sc.x_wb;
        let free = [
            PoseDof::BTx,
            PoseDof::BTy,
            PoseDof::BTz,
            PoseDof::BRx,
            PoseDof::BRy,
            PoseDof::BRz,
        ];
        let opts = MeshFitOptions {
            bounds: Some(Bounds {
                lower: DVector::from_vec(vec![-0.02, -0.02, -0.02, -0.1, -0.1, -0.1]),
                upper: DVector::from_vec(vec![0.02, 0.02, 0.02, 0.1, 0.1, 0.1]),
            }),
            coarse_poses: Some(100),
            ..Default::default()
        };
        let fit = fit_meshes(
            &sc.x_we,
            &sc.x_ea,
            &x_wb0,
            &free,
            &sc.mesh_a,
            &sc.mesh_b,
            MtdMethod::Fast,
            &opts,
        )
        .unwrap();
        assert!(fit.estimate.converged);
        let dt = sc.x_wb.translation.vector - x_wb0.translation.vector;
        let dr = (sc.x_wb.rotation * x_wb0.rotation.inverse()).scaled_axis();
        let truth = [dt.x, dt.y, dt.z, dr.x, dr.y, dr.z];
        let s = fit.estimate.sigma();
        for k in 0..6 {
            let e = fit.estimate.params[k] - truth[k];
            assert!(
                e.abs() < 4.0 * s[k],
                "{}: error {e:e}, sigma {:e}",
                free[k].name(),
                s[k]
            );
            // Micrometres and tens of microradians: the data are informative.
            assert!(
                s[k] < if k < 3 { 1e-5 } else { 1e-3 },
                "{}: sigma {:e}",
                free[k].name(),
                s[k]
            );
        }
        // Only the top face: the position in the table plane and the spin are undetermined.
        let top: Vec<Pose> = sc.x_we[..100].to_vec();
        let e = fit_meshes(
            &top,
            &sc.x_ea,
            &x_wb0,
            &free,
            &sc.mesh_a,
            &sc.mesh_b,
            MtdMethod::Fast,
            &opts,
        )
        .unwrap_err();
        assert!(matches!(e, EstimateError::Undetermined { .. }), "{e:?}");
    }
}
