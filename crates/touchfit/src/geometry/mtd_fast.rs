//! The fast signed MTD: parry's GJK when the meshes are apart, EPA when they overlap,
//! each polished to the exact value on the supporting features and checked; on failure
//! the exact construction of [`mtd_exact`] takes over and the fallback is counted.
//!
//! Why polish: GJK stops on a relative tolerance (about 1.5e-7) and EPA after 100
//! expansions, so their raw distances can be off by more than the 1e-9 m we promise. Their
//! direction, however, identifies the features in contact. Let `T = B - A` be the
//! configuration space obstacle (Eq. 24) and `u` the direction found. The vertices of A and
//! B that are extreme along `u` (within a tolerance) give a small set `R` of differences
//! with `conv(R) ⊆ T` containing the obstacle's nearest feature; the exact answer is then
//! computed on `R`:
//! - apart: the point `z` of `conv(R)` nearest the origin (the minimum over the triangles
//!   of `R`), certified by the support function: `min_{t in T} (z/|z|) . t = |z|` means no
//!   point of `T` is nearer (a separating plane at distance `|z|`);
//! - overlap: the depth is `min_w h_T(w)` over unit `w` (h the support function), attained
//!   at a facet normal of `T`; every facet plane of `conv(R)` facing `u` is a candidate
//!   and `h_T` is evaluated exactly on each. Each candidate is an upper bound, and the true
//!   facet is among them once `R` holds it.
//!
//! The tolerance is widened (1e-9, 1e-6, 1e-3 times the meshes' size) until the answer is
//! certified or `R` grows too large; then the exact method runs. An exactly touching pair
//! often makes EPA return a meaningless normal: then A is pulled back a micrometre, GJK's
//! separating direction there is certified at the original pose (see `touching`).

use super::error::GeometryError;
use super::glam::{gjk_epa, GjkEpa, GlamCloud};
use super::mesh::ConvexMesh;
use super::mtd_exact::{closest_on_segment, closest_on_triangle, mtd_exact, Mtd};
use crate::math::Pose;
use nalgebra::{Point3, Vector3};
use std::sync::atomic::{AtomicUsize, Ordering};

/// How an MTD was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MtdMethod {
    /// The Minkowski-difference hull (reference, slow).
    Exact,
    /// GJK/EPA with polishing (fast).
    Fast,
}

/// Why the fast path handed over to the exact one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum FallbackReason {
    /// GJK or EPA returned no usable contact.
    GjkEpaFailed,
    /// The polished answer could not be certified.
    Uncertified,
    /// The supporting features were too large to polish cheaply (many coplanar vertices).
    LargeFeature,
}

/// An MTD and how it was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MtdResult {
    /// The signed MTD.
    pub mtd: Mtd,
    /// The method asked for.
    pub method: MtdMethod,
    /// `Some` when the fast method fell back to the exact one.
    pub fallback: Option<FallbackReason>,
}

/// Counts of a [`MtdFast`]'s calls so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct MtdFastReport {
    /// Calls of [`MtdFast::mtd`].
    pub calls: usize,
    /// Calls that fell back to the exact method.
    pub fallbacks: usize,
}

/// Largest difference set `R` polished; bigger supporting features go to the exact
/// method.
const MAX_R: usize = 4096;

/// Up to this size `R` is searched over all its triples; above it (a vertex or a face
/// against a face of many vertices) over a fan of its outline seen along the direction.
const SMALL_R: usize = 12;

#[derive(Debug, Clone)]
struct Prepared {
    cloud: GlamCloud,
    verts: Vec<Point3<f64>>,
}

impl Prepared {
    fn new(m: &ConvexMesh) -> Prepared {
        Prepared {
            cloud: GlamCloud::new(m.vertices()),
            verts: m.vertices().to_vec(),
        }
    }

    /// Extreme value of `u . x` over the placed vertices (max if `max`, else min) and the
    /// world vertices within `tol` of it.
    fn support_set(
        &self,
        x: &Pose,
        u: &Vector3<f64>,
        tol: f64,
        max: bool,
    ) -> (f64, Vec<Vector3<f64>>) {
        let ul = x.rotation.inverse() * u;
        let off = u.dot(&x.translation.vector);
        let sgn = if max { 1.0 } else { -1.0 };
        let mut best = f64::NEG_INFINITY;
        for v in &self.verts {
            best = best.max(sgn * ul.dot(&v.coords));
        }
        let set = self
            .verts
            .iter()
            .filter(|v| sgn * ul.dot(&v.coords) >= best - tol)
            .map(|v| (x * v).coords)
            .collect();
        (sgn * best + off, set)
    }

    /// Extreme value only.
    fn support_value(&self, x: &Pose, u: &Vector3<f64>, max: bool) -> f64 {
        let ul = x.rotation.inverse() * u;
        let sgn = if max { 1.0 } else { -1.0 };
        let best = self
            .verts
            .iter()
            .map(|v| sgn * ul.dot(&v.coords))
            .fold(f64::NEG_INFINITY, f64::max);
        sgn * best + u.dot(&x.translation.vector)
    }
}

/// A pair of meshes prepared for many fast MTD queries at different poses (the
/// estimators' cost functions call it thousands of times per evaluation). Thread-safe:
/// `mtd` takes `&self`; the fallback counter is atomic.
///
/// # Example
/// ```
/// use nalgebra::{Translation3, Vector3};
/// use touchfit::{geometry::{ConvexMesh, MtdFast}, math::Pose};
/// let a = ConvexMesh::cuboid("a", &Vector3::repeat(0.5)).unwrap();
/// let b = ConvexMesh::cuboid("b", &Vector3::repeat(0.5)).unwrap();
/// let fast = MtdFast::new(&a, &b);
/// // Unit cubes 1.25 m apart centre to centre: a 0.25 m gap ...
/// let x_wb = Pose::from_parts(Translation3::new(1.25, 0.0, 0.0), Default::default());
/// let r = fast.mtd(&Pose::identity(), &x_wb).unwrap();
/// assert!((r.mtd.distance - 0.25).abs() < 1e-12);
/// // ... and 0.75 m apart: 0.25 m of overlap (negative).
/// let x_wb = Pose::from_parts(Translation3::new(0.75, 0.0, 0.0), Default::default());
/// assert!((fast.mtd(&Pose::identity(), &x_wb).unwrap().mtd.distance + 0.25).abs() < 1e-12);
/// assert_eq!(fast.report().calls, 2);
/// ```
#[derive(Debug)]
pub struct MtdFast {
    a: ConvexMesh,
    b: ConvexMesh,
    pa: Prepared,
    pb: Prepared,
    calls: AtomicUsize,
    fallbacks: AtomicUsize,
}

impl Clone for MtdFast {
    fn clone(&self) -> Self {
        MtdFast {
            a: self.a.clone(),
            b: self.b.clone(),
            pa: self.pa.clone(),
            pb: self.pb.clone(),
            calls: AtomicUsize::new(self.calls.load(Ordering::Relaxed)),
            fallbacks: AtomicUsize::new(self.fallbacks.load(Ordering::Relaxed)),
        }
    }
}

impl MtdFast {
    /// Prepares meshes A and B (copies them; the parry shapes are built once here).
    #[must_use]
    pub fn new(a: &ConvexMesh, b: &ConvexMesh) -> MtdFast {
        MtdFast {
            a: a.clone(),
            b: b.clone(),
            pa: Prepared::new(a),
            pb: Prepared::new(b),
            calls: AtomicUsize::new(0),
            fallbacks: AtomicUsize::new(0),
        }
    }

    /// Calls and fallbacks so far.
    #[must_use]
    pub fn report(&self) -> MtdFastReport {
        MtdFastReport {
            calls: self.calls.load(Ordering::Relaxed),
            fallbacks: self.fallbacks.load(Ordering::Relaxed),
        }
    }

    /// The signed MTD of A at `x_wa` and B at `x_wb`. Errors only if the exact fallback
    /// fails to build its hull.
    pub fn mtd(&self, x_wa: &Pose, x_wb: &Pose) -> Result<MtdResult, GeometryError> {
        self.a.check_placement(x_wa)?;
        self.b.check_placement(x_wb)?;
        self.calls.fetch_add(1, Ordering::Relaxed);
        let outcome = match gjk_epa(&self.pa.cloud, x_wa, &self.pb.cloud, x_wb) {
            GjkEpa::Apart { direction, .. } => self.polish_apart(x_wa, x_wb, &direction),
            GjkEpa::Overlap { normal, depth } => self
                .polish_overlap(x_wa, x_wb, &normal, depth)
                .or_else(|e| self.touching(x_wa, x_wb).ok_or(e)),
            GjkEpa::Failed(_) => self
                .touching(x_wa, x_wb)
                .ok_or(FallbackReason::GjkEpaFailed),
        };
        match outcome {
            Ok(mtd) => Ok(MtdResult {
                mtd,
                method: MtdMethod::Fast,
                fallback: None,
            }),
            Err(reason) => {
                self.fallbacks.fetch_add(1, Ordering::Relaxed);
                Ok(MtdResult {
                    mtd: mtd_exact(&self.a, x_wa, &self.b, x_wb)?,
                    method: MtdMethod::Fast,
                    fallback: Some(reason),
                })
            }
        }
    }

    fn scale(&self, x_wa: &Pose, x_wb: &Pose) -> f64 {
        self.a.size() + self.b.size() + (x_wa.translation.vector - x_wb.translation.vector).norm()
    }

    /// `min_{t in T} w . t` for `T = B - A`.
    fn min_along(&self, x_wa: &Pose, x_wb: &Pose, w: &Vector3<f64>) -> f64 {
        self.pb.support_value(x_wb, w, false) - self.pa.support_value(x_wa, w, true)
    }

    /// `h_T(w) = max_{t in T} w . t`.
    fn max_along(&self, x_wa: &Pose, x_wb: &Pose, w: &Vector3<f64>) -> f64 {
        self.pb.support_value(x_wb, w, true) - self.pa.support_value(x_wa, w, false)
    }

    fn polish_apart(
        &self,
        x_wa: &Pose,
        x_wb: &Pose,
        u0: &Vector3<f64>,
    ) -> Result<Mtd, FallbackReason> {
        let size = self.a.size() + self.b.size();
        let cert = 1e-11 * self.scale(x_wa, x_wb);
        let mut u = *u0;
        // Each level twice: a failed certificate still improves the direction (the
        // nearest point of conv(R) is nearer the truth than GJK's), as in a GJK step.
        for rel in [1e-9, 1e-9, 1e-6, 1e-6, 1e-3, 1e-3] {
            let tol = rel * size;
            // Nearest feature of T seen along -u: A's vertices extreme along +u, B's
            // along -u.
            let (_, sa) = self.pa.support_set(x_wa, &u, tol, true);
            let (_, sb) = self.pb.support_set(x_wb, &u, tol, false);
            if sa.len() * sb.len() > MAX_R {
                return Err(FallbackReason::LargeFeature);
            }
            let r: Vec<Vector3<f64>> = sb
                .iter()
                .flat_map(|y| sa.iter().map(move |x| y - x))
                .collect();
            let z = if r.len() <= SMALL_R {
                nearest_in_hull(&r)
            } else {
                nearest_in_fan(&r, &u)
            };
            let d = z.norm();
            if d <= cert {
                // The origin is (within rounding) on conv(R) ⊆ T: touching.
                return Ok(Mtd {
                    distance: d,
                    translation: z,
                    feature: None,
                });
            }
            let w = z / d;
            // The certificate's slack bounds the error of the answer: no point of T is
            // nearer than d - slack. It must absorb the rounding of w = z / |z|, which
            // grows as 1/|z| times the extent of the contact features (1e-17 / 1e-7 *
            // 0.2 m = 2e-11 m at a 100 nm gap), hence an absolute 1e-10 m.
            if self.min_along(x_wa, x_wb, &w) >= d - (cert + 1e-10) {
                return Ok(Mtd {
                    distance: d,
                    translation: z,
                    feature: None,
                });
            }
            u = w;
        }
        Err(FallbackReason::Uncertified)
    }

    /// A (near-)touching pair where EPA gave no usable normal: pull A back from B by a
    /// micrometre-scale step, let GJK find the separating direction there, and certify at
    /// the original pose that T lies behind that plane (`min_t w . t >= -slack`, so the
    /// origin is not inside T beyond the slack); then polish as for an apart pair.
    fn touching(&self, x_wa: &Pose, x_wb: &Pose) -> Option<Mtd> {
        let size = self.a.size() + self.b.size();
        let slack = 1e-11 * self.scale(x_wa, x_wb) + 1e-10;
        let ca = x_wa * centroid(&self.pa.verts);
        let cb = x_wb * centroid(&self.pb.verts);
        let away = (ca - cb).try_normalize(0.0).unwrap_or_else(Vector3::x);
        let nudged = nalgebra::Translation3::from(away * (1e-6 * size)) * x_wa;
        let GjkEpa::Apart { direction, .. } =
            gjk_epa(&self.pa.cloud, &nudged, &self.pb.cloud, x_wb)
        else {
            return None;
        };
        if self.min_along(x_wa, x_wb, &direction) < -slack {
            return None;
        }
        self.polish_apart(x_wa, x_wb, &direction).ok()
    }

    fn polish_overlap(
        &self,
        x_wa: &Pose,
        x_wb: &Pose,
        normal: &Vector3<f64>,
        depth_epa: f64,
    ) -> Result<Mtd, FallbackReason> {
        let size = self.a.size() + self.b.size();
        let cert = 1e-11 * self.scale(x_wa, x_wb);
        // Moving A out of B goes against A's outward normal; pick the sign whose support
        // value is the smaller (the other one spans the whole overlap region).
        let (h_neg, h_pos) = (
            self.max_along(x_wa, x_wb, &-normal),
            self.max_along(x_wa, x_wb, normal),
        );
        let u = if h_neg <= h_pos { -normal } else { *normal };
        let mut best_h = h_neg.min(h_pos);
        let mut best_w = u;
        let mut tried: Vec<Vector3<f64>> = vec![u];
        for rel in [1e-9, 1e-6, 1e-3] {
            let tol = rel * size;
            let dir = best_w;
            let (_, sb) = self.pb.support_set(x_wb, &dir, tol, true);
            let (_, sa) = self.pa.support_set(x_wa, &dir, tol, false);
            if sa.len() * sb.len() > MAX_R {
                break;
            }
            let r: Vec<Vector3<f64>> = sb
                .iter()
                .flat_map(|y| sa.iter().map(move |x| y - x))
                .collect();
            let candidates = if r.len() <= SMALL_R {
                supporting_normals(&r, &dir, tol.max(cert))
            } else {
                fan_normals(&r, &dir)
            };
            for w in candidates {
                if tried.iter().any(|c| (c - w).norm() < 1e-13) {
                    continue;
                }
                tried.push(w);
                let h = self.max_along(x_wa, x_wb, &w);
                if h < best_h {
                    best_h = h;
                    best_w = w;
                }
            }
        }
        // The origin must be inside T (h > 0 in every direction), and the polished depth
        // may only improve on EPA's by its own inaccuracy.
        // GJK put the origin in T, so a depth bound within rounding of zero is a touching
        // contact whatever EPA said; otherwise EPA's depth must agree to its accuracy.
        if best_h.is_nan()
            || best_h < -cert
            || (best_h > cert && (best_h - depth_epa).abs() > 1e-6 * size + 1e-3 * depth_epa.abs())
        {
            return Err(FallbackReason::Uncertified);
        }
        let d = best_h.max(0.0);
        Ok(Mtd {
            distance: -d,
            translation: best_w * d,
            feature: None,
        })
    }
}

/// Outline of `r` seen along `u` (2D convex hull of the projections, counter-clockwise),
/// as indices into `r`.
fn outline(r: &[Vector3<f64>], u: &Vector3<f64>) -> Vec<usize> {
    let e1 = u
        .cross(&if u.x.abs() < 0.6 {
            Vector3::x()
        } else {
            Vector3::y()
        })
        .normalize();
    let e2 = u.cross(&e1);
    let p: Vec<(f64, f64)> = r.iter().map(|q| (e1.dot(q), e2.dot(q))).collect();
    let mut idx: Vec<usize> = (0..r.len()).collect();
    idx.sort_by(|&a, &b| p[a].0.total_cmp(&p[b].0).then(p[a].1.total_cmp(&p[b].1)));
    let cross = |o: usize, a: usize, b: usize| {
        (p[a].0 - p[o].0) * (p[b].1 - p[o].1) - (p[a].1 - p[o].1) * (p[b].0 - p[o].0)
    };
    // Andrew's monotone chain.
    let mut hull: Vec<usize> = Vec::with_capacity(2 * idx.len());
    for pass in 0..2 {
        let start = hull.len();
        let it: Box<dyn Iterator<Item = &usize>> = if pass == 0 {
            Box::new(idx.iter())
        } else {
            Box::new(idx.iter().rev())
        };
        for &i in it {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], i) <= 0.0
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    hull
}

/// Nearest point to the origin over the fan triangles of `r`'s outline along `u`: each
/// triangle lies in conv(r), so this bounds the distance from above; the caller's
/// certificate decides whether it is the answer.
fn nearest_in_fan(r: &[Vector3<f64>], u: &Vector3<f64>) -> Vector3<f64> {
    let h = outline(r, u);
    match h.len() {
        0 => nearest_in_hull(&r[..r.len().min(SMALL_R)]),
        1 => r[h[0]],
        2 => closest_on_segment(&r[h[0]], &r[h[1]]),
        n => {
            let mut best = r[h[0]];
            let mut bd = f64::INFINITY;
            for k in 1..n - 1 {
                let z = closest_on_triangle(&r[h[0]], &r[h[k]], &r[h[k + 1]]);
                if z.norm_squared() < bd {
                    bd = z.norm_squared();
                    best = z;
                }
            }
            best
        }
    }
}

/// Candidate facet normals for a large `r`: the normals (facing `u`) of the three
/// largest fan triangles of its outline.
fn fan_normals(r: &[Vector3<f64>], u: &Vector3<f64>) -> Vec<Vector3<f64>> {
    let h = outline(r, u);
    let mut tris: Vec<(f64, Vector3<f64>)> = (1..h.len().saturating_sub(1))
        .filter_map(|k| {
            let w = (r[h[k]] - r[h[0]]).cross(&(r[h[k + 1]] - r[h[0]]));
            let l = w.norm();
            (l > 0.0).then(|| (l, if w.dot(u) < 0.0 { -w / l } else { w / l }))
        })
        .collect();
    tris.sort_by(|a, b| b.0.total_cmp(&a.0));
    tris.into_iter().take(3).map(|t| t.1).collect()
}

fn centroid(v: &[Point3<f64>]) -> Point3<f64> {
    let sum: Vector3<f64> = v.iter().map(|p| p.coords).sum();
    Point3::from(sum / v.len().max(1) as f64)
}

/// The point of `conv(r)` nearest the origin: the minimum over all triangles of `r` (the
/// hull's boundary is a union of such triangles, and each lies in the hull).
fn nearest_in_hull(r: &[Vector3<f64>]) -> Vector3<f64> {
    match r.len() {
        0 => Vector3::zeros(),
        1 => r[0],
        2 => closest_on_segment(&r[0], &r[1]),
        n => {
            let mut best = r[0];
            let mut bd = f64::INFINITY;
            for i in 0..n {
                for j in i + 1..n {
                    for k in j + 1..n {
                        let z = closest_on_triangle(&r[i], &r[j], &r[k]);
                        let d = z.norm_squared();
                        if d < bd {
                            bd = d;
                            best = z;
                        }
                    }
                }
            }
            best
        }
    }
}

/// Unit normals `w` (with `w . u > 0`) of the planes through three points of `r` that
/// support `r` (all of `r` within `tol` below them).
fn supporting_normals(r: &[Vector3<f64>], u: &Vector3<f64>, tol: f64) -> Vec<Vector3<f64>> {
    let n = r.len();
    let mut out: Vec<Vector3<f64>> = Vec::new();
    let ext = r
        .iter()
        .flat_map(|p| r.iter().map(move |q| (p - q).norm()))
        .fold(0.0, f64::max);
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let w = (r[j] - r[i]).cross(&(r[k] - r[i]));
                let l = w.norm();
                if l <= 1e-12 * ext * ext || l == 0.0 {
                    continue;
                }
                let mut w = w / l;
                if w.dot(u) < 0.0 {
                    w = -w;
                }
                let h = w.dot(&r[i]);
                if r.iter().all(|p| w.dot(p) <= h + tol)
                    && !out.iter().any(|c| (c - w).norm() < 1e-13)
                {
                    out.push(w);
                }
            }
        }
    }
    out
}

/// One fast MTD query (prepares the pair each time; use [`MtdFast`] for repeated calls).
pub fn mtd_fast(
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
) -> Result<MtdResult, GeometryError> {
    MtdFast::new(a, b).mtd(x_wa, x_wb)
}

/// The signed MTD by the chosen method.
pub fn mtd(
    a: &ConvexMesh,
    x_wa: &Pose,
    b: &ConvexMesh,
    x_wb: &Pose,
    method: MtdMethod,
) -> Result<MtdResult, GeometryError> {
    match method {
        MtdMethod::Exact => Ok(MtdResult {
            mtd: mtd_exact(a, x_wa, b, x_wb)?,
            method,
            fallback: None,
        }),
        MtdMethod::Fast => mtd_fast(a, x_wa, b, x_wb),
    }
}
