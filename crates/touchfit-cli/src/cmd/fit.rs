//! `touchfit fit DATA.json`: offline pose estimation from logged contact data (Chapter 4).
//!
//! The schema is documented in docs/estimate.md; samples are in tasks/fits/.

use anyhow::{bail, Context, Result};
use clap::Args;
use nalgebra::{DVector, Vector3};
use serde::Deserialize;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use touchfit::{
    estimate::{
        circle_in_world, contact_points, fit_circle_plane, fit_line_plane, fit_meshes, fit_plane,
        fit_plane_orthogonal, fit_plane_plane, fit_surface, update_from_plane_fit,
        update_from_plane_fit_free, Bounds, CircleCost, CylinderSurface, DirectSearchMethod,
        EllipsoidSurface, Estimate, FacePlane, ImplicitSurface, LmOptions, MeshCost,
        MeshFitOptions, MeshSolver, PlaneFit, PoseDof, SphereSurface,
    },
    geometry::MtdMethod,
    math::{pose_from_row_major, pose_to_row_major, Pose},
};

/// Arguments of `touchfit fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The fit description and data (JSON; see docs/estimate.md).
    pub data: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A face in a part's frame: outward normal and a point on it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FaceSpec {
    normal: [f64; 3],
    point: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
enum SurfaceSpec {
    Sphere { radius: f64 },
    Cylinder { radius: f64 },
    Ellipsoid { radii: [f64; 3] },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CircleSpec {
    centre: [f64; 3],
    normal: [f64; 3],
    radius: f64,
}

/// The input file (docs/estimate.md). Which fields are needed depends on `kind`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FitFile {
    kind: String,
    /// Free text, ignored.
    #[serde(default)]
    #[allow(dead_code)]
    comment: Option<String>,
    /// The truth of synthetic data (for tests and readers), ignored by the fit.
    #[serde(default)]
    #[allow(dead_code)]
    truth: Option<Value>,
    #[serde(default)]
    points: Option<Vec<[f64; 3]>>,
    #[serde(default)]
    poses: Option<Vec<Vec<f64>>>,
    #[serde(default)]
    x_ea: Option<Vec<f64>>,
    #[serde(default)]
    contact_point_a: Option<[f64; 3]>,
    #[serde(default)]
    constraint_normals: Option<Vec<[f64; 3]>>,
    #[serde(default)]
    weight: Option<f64>,
    #[serde(default)]
    line: Option<[f64; 3]>,
    #[serde(default)]
    face_a: Option<FaceSpec>,
    #[serde(default)]
    face_b: Option<FaceSpec>,
    #[serde(default)]
    x_wb: Option<Vec<f64>>,
    #[serde(default)]
    update_axis: Option<[f64; 3]>,
    #[serde(default)]
    contact_point: Option<[f64; 3]>,
    #[serde(default)]
    surface: Option<SurfaceSpec>,
    #[serde(default)]
    axis_b: Option<[f64; 3]>,
    #[serde(default)]
    circle: Option<CircleSpec>,
    #[serde(default)]
    cost: Option<String>,
    #[serde(default)]
    initial_plane: Option<[f64; 3]>,
    #[serde(default)]
    mesh_a: Option<PathBuf>,
    #[serde(default)]
    mesh_b: Option<PathBuf>,
    #[serde(default)]
    free: Option<Vec<String>>,
    #[serde(default)]
    method: Option<String>,
    #[serde(default)]
    bounds: Option<BoundsSpec>,
    #[serde(default)]
    mtd: Option<String>,
    #[serde(default)]
    step: Option<Vec<f64>>,
    #[serde(default)]
    mesh_cost: Option<String>,
    #[serde(default)]
    coarse_poses: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsSpec {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn pose(m: &[f64], what: &str) -> Result<Pose> {
    pose_from_row_major(m, 1e-6).with_context(|| what.to_string())
}

fn need<'a, T>(v: &'a Option<T>, field: &str, kind: &str) -> Result<&'a T> {
    v.as_ref()
        .with_context(|| format!("kind {kind:?} needs the field {field:?}"))
}

fn poses(f: &FitFile) -> Result<Vec<Pose>> {
    let list = need(&f.poses, "poses", &f.kind)?;
    list.iter()
        .enumerate()
        .map(|(i, m)| pose(m, &format!("poses[{i}]")))
        .collect()
}

/// The contact points: given directly, or from poses x_we, x_ea and the vertex of A.
fn points(f: &FitFile) -> Result<Vec<Vector3<f64>>> {
    if let Some(p) = &f.points {
        return Ok(p.iter().map(v3).collect());
    }
    if f.poses.is_none() {
        bail!(
            "kind {:?} needs \"points\" or \"poses\" with \"x_ea\" and \"contact_point_a\"",
            f.kind
        );
    }
    let x_we = poses(f)?;
    let x_ea = pose(need(&f.x_ea, "x_ea", &f.kind)?, "x_ea")?;
    let p_a = v3(need(&f.contact_point_a, "contact_point_a", &f.kind)?);
    Ok(contact_points(&x_we, &x_ea, &p_a))
}

fn face(spec: &FaceSpec, what: &str) -> Result<FacePlane> {
    FacePlane::from_point(&v3(&spec.normal), &v3(&spec.point)).with_context(|| what.to_string())
}

/// Result of a fit, ready to print.
#[derive(Debug)]
pub struct FitOutput {
    kind: String,
    estimate: Estimate,
    plane: Option<Vector3<f64>>,
    x_wb: Option<Pose>,
    x_ea: Option<Pose>,
    notes: Vec<String>,
}

impl FitOutput {
    fn to_json(&self) -> Value {
        let e = &self.estimate;
        let n = e.params.len();
        let cov: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| e.covariance[(i, j)]).collect())
            .collect();
        let mut v = json!({
            "kind": self.kind,
            "method": e.method,
            "names": e.names,
            "params": e.params.as_slice(),
            "sigma": e.sigma().as_slice(),
            "covariance": cov,
            "rms": e.rms,
            "residuals": e.residuals,
            "converged": e.converged,
            "iterations": e.iterations,
            "notes": self.notes,
        });
        if let Some(w) = self.plane {
            v["plane"] = json!([w.x, w.y, w.z]);
        }
        if let Some(x) = &self.x_wb {
            v["x_wb"] = json!(pose_to_row_major(x).to_vec());
        }
        if let Some(x) = &self.x_ea {
            v["x_ea"] = json!(pose_to_row_major(x).to_vec());
        }
        v
    }

    fn print_text(&self) {
        let e = &self.estimate;
        println!(
            "{} fit ({}): {} residuals, rms {:.3e}, {} iterations, {}",
            self.kind,
            e.method,
            e.residuals,
            e.rms,
            e.iterations,
            if e.converged {
                "converged"
            } else {
                "NOT converged"
            }
        );
        let s = e.sigma();
        for (i, name) in e.names.iter().enumerate() {
            println!("  {name:<6} {:>16.9}  +- {:.3e}", e.params[i], s[i]);
        }
        if let Some(w) = self.plane {
            println!(
                "plane a x + b y + c z + 1 = 0: [{:.9}, {:.9}, {:.9}]",
                w.x, w.y, w.z
            );
        }
        for (name, x) in [("x_wb", &self.x_wb), ("x_ea", &self.x_ea)] {
            if let Some(x) = x {
                let m = pose_to_row_major(x);
                println!("{name} (row-major):");
                for r in 0..4 {
                    println!(
                        "  {:>10.6} {:>10.6} {:>10.6} {:>10.6}",
                        m[4 * r],
                        m[4 * r + 1],
                        m[4 * r + 2],
                        m[4 * r + 3]
                    );
                }
            }
        }
        for n in &self.notes {
            println!("note: {n}");
        }
    }
}

/// The x_wb update after a plane fit (4.4), if the file gives x_wb and face_b.
fn plane_update(
    f: &FitFile,
    fit: &PlaneFit,
    pts: &[Vector3<f64>],
    notes: &mut Vec<String>,
) -> Result<Option<Pose>> {
    let (Some(x_wb), Some(face_b)) = (&f.x_wb, &f.face_b) else {
        return Ok(None);
    };
    let x_wb = pose(x_wb, "x_wb")?;
    let face = face(face_b, "face_b")?;
    let contact = match (&f.contact_point, pts.last()) {
        (Some(p), _) => v3(p),
        (None, Some(p)) => *p,
        (None, None) => bail!("no contact point for the update of x_wb"),
    };
    let axis = f.update_axis.map(|a| v3(&a)).or_else(|| {
        f.constraint_normals
            .as_ref()
            .and_then(|c| c.first())
            .map(v3)
    });
    Ok(Some(match axis {
        Some(axis) => {
            let (x, angle, sigma) = update_from_plane_fit(&x_wb, &face, fit, &axis, &contact)?;
            notes.push(format!(
                "x_wb rotated by {:.6} deg +- {:.2e} deg about ({:.3}, {:.3}, {:.3}) through the contact point, then translated onto the face",
                angle.to_degrees(),
                sigma.to_degrees(),
                axis.x,
                axis.y,
                axis.z
            ));
            x
        }
        None => {
            notes.push("x_wb turned by the smallest rotation onto the fitted normal, then translated onto the face".into());
            update_from_plane_fit_free(&x_wb, &face, fit, &contact)?
        }
    }))
}

/// Runs the fit that `value` describes; relative file names resolve against `base`.
pub fn fit_value(value: Value, base: &Path) -> Result<FitOutput> {
    let f: FitFile = serde_json::from_value(value).context("malformed fit file")?;
    match f.kind.as_str() {
        "plane" => plane_fit(&f),
        "line-plane" => line_plane_fit(&f),
        "plane-plane" => plane_plane_fit(&f),
        "surface" => surface_fit(&f),
        "circle-plane" => circle_plane_fit(&f),
        "mesh" => mesh_fit(&f, base),
        other => bail!(
            "unknown kind {other:?} (expected plane, line-plane, plane-plane, surface, circle-plane or mesh)"
        ),
    }
}

/// A plane through contact points (Eqs. 35-37), optionally orthogonal to given normals (Eq. 41/64).
fn plane_fit(f: &FitFile) -> Result<FitOutput> {
    let kind = "plane";
    let mut notes = Vec::new();
    let pts = points(f)?;
    let fit = match &f.constraint_normals {
        Some(c) if !c.is_empty() => {
            let c: Vec<Vector3<f64>> = c.iter().map(v3).collect();
            fit_plane_orthogonal(&pts, &c, f.weight)?
        }
        _ => fit_plane(&pts)?,
    };
    let x_wb = plane_update(f, &fit, &pts, &mut notes)?;
    Ok(FitOutput {
        kind: kind.into(),
        plane: Some(fit.w),
        estimate: fit.estimate,
        x_wb,
        x_ea: None,
        notes,
    })
}

/// A plane through contact points containing a given line direction.
fn line_plane_fit(f: &FitFile) -> Result<FitOutput> {
    let kind = "line-plane";
    let mut notes = Vec::new();
    let pts = points(f)?;
    let l = v3(need(&f.line, "line", kind)?);
    let fit = fit_line_plane(&pts, &l, f.weight)?;
    let x_wb = plane_update(f, &fit, &pts, &mut notes)?;
    Ok(FitOutput {
        kind: kind.into(),
        plane: Some(fit.w),
        estimate: fit.estimate,
        x_wb,
        x_ea: None,
        notes,
    })
}

/// A face of A sliding on a plane of B, from the end-effector poses.
fn plane_plane_fit(f: &FitFile) -> Result<FitOutput> {
    let kind = "plane-plane";
    let mut notes = Vec::new();
    let x_we = poses(f)?;
    let x_ea = pose(need(&f.x_ea, "x_ea", kind)?, "x_ea")?;
    let fa = need(&f.face_a, "face_a", kind)?;
    let fit = fit_plane_plane(&x_we, &x_ea, &v3(&fa.normal), &v3(&fa.point))?;
    let pts = contact_points(&x_we, &x_ea, &v3(&fa.point));
    let x_wb = plane_update(f, &fit, &pts, &mut notes)?;
    Ok(FitOutput {
        kind: kind.into(),
        plane: Some(fit.w),
        estimate: fit.estimate,
        x_wb,
        x_ea: None,
        notes,
    })
}

/// A point on a sphere, cylinder or ellipsoid of B (Levenberg-Marquardt).
fn surface_fit(f: &FitFile) -> Result<FitOutput> {
    let kind = "surface";
    let pts = points(f)?;
    let x_wb = pose(need(&f.x_wb, "x_wb", kind)?, "x_wb")?;
    let axis = v3(need(&f.axis_b, "axis_b", kind)?);
    let s: Box<dyn ImplicitSurface> = match need(&f.surface, "surface", kind)? {
        SurfaceSpec::Sphere { radius } => Box::new(SphereSurface { radius: *radius }),
        SurfaceSpec::Cylinder { radius } => Box::new(CylinderSurface { radius: *radius }),
        SurfaceSpec::Ellipsoid { radii } => Box::new(EllipsoidSurface { radii: v3(radii) }),
    };
    let fit = fit_surface(&pts, s.as_ref(), &x_wb, &axis, &LmOptions::default())?;
    Ok(FitOutput {
        kind: kind.into(),
        plane: None,
        estimate: fit.estimate,
        x_wb: Some(fit.x_wb),
        x_ea: None,
        notes: Vec::new(),
    })
}

/// A circular edge of A on a plane of B (Levenberg-Marquardt).
fn circle_plane_fit(f: &FitFile) -> Result<FitOutput> {
    let kind = "circle-plane";
    let mut notes = Vec::new();
    let x_we = poses(f)?;
    let x_ea = pose(need(&f.x_ea, "x_ea", kind)?, "x_ea")?;
    let c = need(&f.circle, "circle", kind)?;
    let samples = circle_in_world(&x_we, &x_ea, &v3(&c.centre), &v3(&c.normal));
    let cost = match f.cost.as_deref().unwrap_or("signed-distance") {
        "signed-distance" => CircleCost::SignedDistance,
        "discriminant" => CircleCost::Discriminant,
        other => bail!("unknown cost {other:?} (expected \"signed-distance\" or \"discriminant\")"),
    };
    // Initial plane: given, or B's face under the initial x_wb.
    let w0 = match (&f.initial_plane, &f.x_wb, &f.face_b) {
        (Some(w), _, _) => v3(w),
        (None, Some(x), Some(fb)) => {
            let x = pose(x, "x_wb")?;
            let fc = face(fb, "face_b")?;
            let n = x.rotation * fc.normal;
            let d = n.dot(&x.translation.vector) + fc.offset;
            if d.abs() < 1e-9 {
                bail!("face_b passes through the world origin; Eq. 35 cannot express it");
            }
            -n / d
        }
        _ => bail!("kind \"circle-plane\" needs \"initial_plane\" or \"x_wb\" with \"face_b\""),
    };
    let fit = fit_circle_plane(&samples, c.radius, &w0, cost, &LmOptions::default())?;
    // The extreme points of the circle are the contact points for the update.
    let pts: Vec<Vector3<f64>> = samples
        .iter()
        .map(|s| {
            let n = fit.w.normalize();
            let u = -(n - s.normal * s.normal.dot(&n));
            s.centre + u.normalize() * c.radius
        })
        .collect();
    let x_wb = plane_update(f, &fit, &pts, &mut notes)?;
    Ok(FitOutput {
        kind: kind.into(),
        plane: Some(fit.w),
        estimate: fit.estimate,
        x_wb,
        x_ea: None,
        notes,
    })
}

fn mesh_fit(f: &FitFile, base: &Path) -> Result<FitOutput> {
    let kind = "mesh";
    let resolve = |p: &PathBuf| {
        if p.is_absolute() {
            p.clone()
        } else {
            base.join(p)
        }
    };
    let mesh_a = touchfit::geometry::read_mesh(resolve(need(&f.mesh_a, "mesh_a", kind)?))?;
    let mesh_b = touchfit::geometry::read_mesh(resolve(need(&f.mesh_b, "mesh_b", kind)?))?;
    let x_we = poses(f)?;
    let x_ea = pose(need(&f.x_ea, "x_ea", kind)?, "x_ea")?;
    let x_wb = pose(need(&f.x_wb, "x_wb", kind)?, "x_wb")?;
    let free: Vec<PoseDof> = need(&f.free, "free", kind)?
        .iter()
        .map(|s| PoseDof::parse(s))
        .collect::<Result<_, _>>()?;
    let (solver, method) = match f.method.as_deref().unwrap_or("gauss-newton") {
        "gauss-newton" => (MeshSolver::GaussNewton, DirectSearchMethod::NelderMead),
        "nelder-mead" => (MeshSolver::DirectSearch, DirectSearchMethod::NelderMead),
        "hooke-jeeves" => (MeshSolver::DirectSearch, DirectSearchMethod::HookeJeeves),
        other => bail!(
            "unknown method {other:?} (expected \"gauss-newton\", \"nelder-mead\" or \"hooke-jeeves\")"
        ),
    };
    let mtd = match f.mtd.as_deref().unwrap_or("fast") {
        "fast" => MtdMethod::Fast,
        "exact" => MtdMethod::Exact,
        other => bail!("unknown mtd {other:?} (expected \"fast\" or \"exact\")"),
    };
    let cost = match f.mesh_cost.as_deref().unwrap_or("mean-abs") {
        "mean-abs" => MeshCost::MeanAbs,
        "mean-square" => MeshCost::MeanSquare,
        other => bail!("unknown mesh_cost {other:?} (expected \"mean-abs\" or \"mean-square\")"),
    };
    let n = free.len();
    let vec_n = |v: &Vec<f64>, what: &str| -> Result<DVector<f64>> {
        if v.len() != n {
            bail!("{what} has {} entries for {n} free DOFs", v.len());
        }
        Ok(DVector::from_column_slice(v))
    };
    let bounds = match &f.bounds {
        Some(b) => Some(Bounds {
            lower: vec_n(&b.lower, "bounds.lower")?,
            upper: vec_n(&b.upper, "bounds.upper")?,
        }),
        None => None,
    };
    let step = match &f.step {
        Some(s) => Some(vec_n(s, "step")?),
        None => None,
    };
    let opts = MeshFitOptions {
        solver,
        method,
        cost,
        bounds,
        step,
        coarse_poses: f.coarse_poses,
        ..Default::default()
    };
    let fit = fit_meshes(&x_we, &x_ea, &x_wb, &free, &mesh_a, &mesh_b, mtd, &opts)?;
    let notes = vec![format!(
        "{} evaluations (passes over the poses) of {} poses; mean |MTD| {:.3e} m at the optimum",
        fit.evaluations,
        x_we.len(),
        fit.cost
    )];
    Ok(FitOutput {
        kind: kind.into(),
        estimate: fit.estimate,
        plane: None,
        x_wb: Some(fit.x_wb),
        x_ea: Some(fit.x_ea),
        notes,
    })
}

/// Runs the command.
pub fn run(a: &FitArgs) -> Result<()> {
    let text = crate::args::read_input_text(&a.data)?;
    let value: Value = serde_json::from_str(&text)
        .with_context(|| format!("{} is not valid JSON", a.data.display()))?;
    let base = a.data.parent().map(Path::to_path_buf).unwrap_or_default();
    let out = fit_value(value, &base).with_context(|| format!("fitting {}", a.data.display()))?;
    if a.json {
        println!("{}", out.to_json());
    } else {
        out.print_text();
    }
    Ok(())
}
