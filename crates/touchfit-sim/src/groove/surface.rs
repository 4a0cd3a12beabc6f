//! The groove's exact surface: a cylinder's deepest point at each end of its stretch in
//! the groove (see the module above).

use rapier3d_f64::glamx::{DVec2, DVec3};
use rapier3d_f64::math::Pose as GPose;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The exact surface of a groove in its part's frame: the part frame's z axis is the
/// groove's axis, the groove opens towards +y (its floor is the line y = -`radius`), and it
/// runs from z = `z_min` to z = `z_max`. The surface is the part of the cylinder of
/// `radius` within `lip_angle` of the floor, seen from the axis; above that, up to the
/// lips, the pieces not in `replaced` are the groove's wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrooveSurface {
    /// Radius of the groove (m).
    pub radius: f64,
    /// Width of the band of the wall behind the surface (m): the surface holds a cylinder's
    /// point up to this deep in the wall; the pieces around the groove keep this clear of
    /// it and meet a point deeper.
    pub band: f64,
    /// Start of the groove along the axis (m, part frame).
    pub z_min: f64,
    /// End of the groove along the axis (m, part frame).
    pub z_max: f64,
    /// Half-angle of the surface about the floor (rad, in (0, pi/2)): a point of the
    /// groove's wall at an angle from the floor (seen from the axis) up to this is the
    /// exact surface's.
    pub lip_angle: f64,
    /// The pieces of the part that the surface replaces for a cylinder (indices into the
    /// part's pieces): the facets of the groove's wall below `lip_angle` and any piece that
    /// only those facets cover (the cradle's floor, tangent to the groove's floor line).
    pub replaced: Vec<usize>,
}

impl GrooveSurface {
    /// Why the surface is not usable with `pieces` pieces (`None`: it is).
    #[must_use]
    pub fn fault(&self, pieces: usize) -> Option<String> {
        let finite = [
            self.radius,
            self.band,
            self.z_min,
            self.z_max,
            self.lip_angle,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Some(
                "the groove's radius, band, z_min, z_max and lip_angle must be finite".into(),
            );
        }
        if self.radius <= 0.0 || self.band <= 0.0 {
            return Some(format!(
                "groove radius {} and band {} must be positive",
                self.radius, self.band
            ));
        }
        if self.z_min >= self.z_max {
            return Some(format!(
                "groove z_min {} is not below z_max {}",
                self.z_min, self.z_max
            ));
        }
        if !(self.lip_angle > 0.0 && self.lip_angle < std::f64::consts::FRAC_PI_2) {
            return Some(format!(
                "groove lip_angle {} is not in (0, pi/2)",
                self.lip_angle
            ));
        }
        if let Some(i) = self.replaced.iter().find(|&&i| i >= pieces) {
            return Some(format!(
                "replaced piece {i} is not one of the part's {pieces} pieces"
            ));
        }
        None
    }

    /// The contacts of a cylinder (parry's: axis along its own y, `half_height` either side
    /// of its origin) at pose `x_gc` in the groove's frame with the surface, within
    /// `prediction` (m): the deepest point of each end of the cylinder's stretch within the
    /// groove's length, when it lies on the surface's sector and band. None when the
    /// cylinder's axis is more than 60 degrees off the groove's ([`MIN_AXIS_COS`]).
    #[must_use]
    pub fn cylinder_contacts(
        &self,
        radius: f64,
        half_height: f64,
        x_gc: &GPose,
        prediction: f64,
    ) -> [Option<SurfaceContact>; 2] {
        let Some(curves) = end_curves(self.z_min, self.z_max, radius, half_height, x_gc) else {
            return [None, None];
        };
        let cos_lip = self.lip_angle.cos();
        curves.map(|c| {
            c.and_then(|c| c.farthest())
                .and_then(|p| self.contact_at(p, p.x.hypot(p.y), cos_lip, prediction))
        })
    }

    /// The contact of an end curve's point `p` farthest from the axis (at `rho` from it), if
    /// it lies on the surface's sector and within `prediction` of the surface.
    fn contact_at(
        &self,
        p: DVec3,
        rho: f64,
        cos_lip: f64,
        prediction: f64,
    ) -> Option<SurfaceContact> {
        // A pose gone non-finite gets no contact.
        if !rho.is_finite() || rho < 1e-12 {
            return None;
        }
        // The direction from the axis to the point, into the wall.
        let out = DVec3::new(p.x / rho, p.y / rho, 0.0);
        if -out.y < cos_lip {
            return None;
        }
        // Deeper than the band, the point is through the wall, beside the groove or beyond
        // the part: the pieces around the groove meet it.
        let dist = self.radius - rho;
        if dist > prediction || dist < -self.band {
            return None;
        }
        Some(SurfaceContact {
            on_surface: DVec3::new(out.x * self.radius, out.y * self.radius, p.z),
            on_cylinder: p,
            normal: -out,
            dist,
        })
    }
}

/// One contact of a cylinder with a groove's surface, in the groove's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceContact {
    /// The point of the surface (on the groove's cylinder, at the contact's z).
    pub on_surface: DVec3,
    /// The point of the cylinder (its farthest from the axis on the end curve).
    pub on_cylinder: DVec3,
    /// The surface's normal out of the part, into the groove (towards the axis).
    pub normal: DVec3,
    /// Signed distance along `normal` from the surface to the cylinder's point (m; negative
    /// when the cylinder is in the wall).
    pub dist: f64,
}

/// The cylinder's axis must be within acos of this of the groove's for the surface to
/// stand in (60 degrees).
pub const MIN_AXIS_COS: f64 = 0.5;

/// Whether the surface stands in for a cylinder at `x_gc` in the groove's frame: its axis
/// (parry's cylinder's y) within 60 degrees of the groove's (z).
pub(super) fn stands_in(x_gc: &GPose) -> bool {
    (x_gc.rotation * DVec3::Y).z.abs() >= MIN_AXIS_COS
}

/// A closed curve, `centre + u cos t + v sin t`: an end disk's rim (`u`, `v` the cylinder's
/// radial axes times its radius) or the cylinder's section by a plane z = const.
#[derive(Debug, Clone, Copy)]
pub(super) struct Curve {
    pub(super) centre: DVec3,
    pub(super) u: DVec3,
    pub(super) v: DVec3,
}

/// One end of the stretch of the cylinder within the groove's length: the cylinder's own end
/// disk there and the groove's end plane there. The stretch's points farthest from the axis
/// are on the rim of that disk within the groove's length or on the plane's section within
/// the cylinder's length (or where the two cross).
#[derive(Debug, Clone, Copy)]
pub(super) struct StretchEnd {
    rim: Curve,
    section: Curve,
    /// The plane's z.
    plane: f64,
    /// The groove's length (z_min, z_max) and the cylinder's centre, axis and half height.
    z: (f64, f64),
    centre: DVec3,
    axis: DVec3,
    half_height: f64,
}

/// The two ends of the stretch of the cylinder whose axis lies in z_min..z_max (both `None`
/// when the stretch is empty); `None` when the axis is too steep.
pub(super) fn end_curves(
    z_min: f64,
    z_max: f64,
    radius: f64,
    half_height: f64,
    x_gc: &GPose,
) -> Option<[Option<StretchEnd>; 2]> {
    let a = x_gc.rotation * DVec3::Y;
    if a.z.abs() < MIN_AXIS_COS {
        return None;
    }
    let u = x_gc.rotation * DVec3::X;
    let v = x_gc.rotation * DVec3::Z;
    let c = x_gc.translation;
    // The axis parameters (from the centre) at the groove's two end planes, in order.
    let (mut s_a, mut s_b) = ((z_min - c.z) / a.z, (z_max - c.z) / a.z);
    let (mut z_a, mut z_b) = (z_min, z_max);
    if s_a > s_b {
        std::mem::swap(&mut s_a, &mut s_b);
        std::mem::swap(&mut z_a, &mut z_b);
    }
    if s_a.max(-half_height) > s_b.min(half_height) {
        return Some([None, None]);
    }
    // A section by z = const: each radial direction slid along the axis back into the plane.
    let (su, sv) = (u - a * (u.z / a.z), v - a * (v.z / a.z));
    let end = |s_end: f64, s_plane: f64, plane: f64| StretchEnd {
        rim: Curve {
            centre: c + a * s_end,
            u: u * radius,
            v: v * radius,
        },
        section: Curve {
            centre: c + a * s_plane,
            u: su * radius,
            v: sv * radius,
        },
        plane,
        z: (z_min, z_max),
        centre: c,
        axis: a,
        half_height,
    };
    Some([
        Some(end(-half_height, s_a, z_a)),
        Some(end(half_height, s_b, z_b)),
    ])
}

impl StretchEnd {
    /// The stretch's point farthest from the axis at this end: the best of the rim's
    /// farthest point (if within the groove's length), the section's (if within the
    /// cylinder's) and the points where the rim crosses the plane.
    pub(super) fn farthest(&self) -> Option<DVec3> {
        const EPS: f64 = 1e-9;
        let rho = |p: &DVec3| p.x.hypot(p.y);
        let mut best: Option<DVec3> = None;
        let mut offer = |p: DVec3| {
            if best.is_none_or(|b| rho(&p) > rho(&b)) {
                best = Some(p);
            }
        };
        // The rim, unless wholly outside the groove's length; the section, unless wholly
        // beyond the cylinder's ends.
        let rim_reach = self.rim.u.z.hypot(self.rim.v.z);
        let z = self.rim.centre.z;
        if z + rim_reach >= self.z.0 && z - rim_reach <= self.z.1 {
            let p = self.rim.farthest_from_axis();
            if (self.z.0 - EPS..=self.z.1 + EPS).contains(&p.z) {
                offer(p);
            }
        }
        let s = (self.section.centre - self.centre).dot(self.axis);
        let section_reach = self
            .section
            .u
            .dot(self.axis)
            .hypot(self.section.v.dot(self.axis));
        if (s.abs() - section_reach) <= self.half_height {
            let q = self.section.farthest_from_axis();
            if (q - self.centre).dot(self.axis).abs() <= self.half_height + EPS {
                offer(q);
            }
        }
        // The rim crosses z = plane where A cos t + B sin t = C.
        let (aa, bb) = (self.rim.u.z, self.rim.v.z);
        let cc = self.plane - self.rim.centre.z;
        let m = aa.hypot(bb);
        if m > 0.0 && cc.abs() <= m {
            let (phase, spread) = (bb.atan2(aa), (cc / m).acos());
            for t in [phase + spread, phase - spread] {
                let (s, c) = t.sin_cos();
                offer(self.rim.centre + self.rim.u * c + self.rim.v * s);
            }
        }
        best
    }
}

impl Curve {
    /// The point of the curve farthest from the z axis. The squared distance h(t) is a
    /// trigonometric quadratic with at most two maxima a turn: each of 16 samples above both
    /// its neighbours brackets one with a neighbour (by the sign of h'), which Newton's
    /// method safeguarded by bisection refines; the larger is kept.
    pub(super) fn farthest_from_axis(&self) -> DVec3 {
        let pc = DVec2::new(self.centre.x, self.centre.y);
        let pu = DVec2::new(self.u.x, self.u.y);
        let pv = DVec2::new(self.v.x, self.v.y);
        // h = |pc|^2 + 2A cos t + 2B sin t + |pu|^2 cos^2 t + |pv|^2 sin^2 t + 2C sin t cos t.
        let (aa, bb, cc) = (pc.dot(pu), pc.dot(pv), pu.dot(pv));
        let d = pv.length_squared() - pu.length_squared();
        let h = |s: f64, c: f64| (pc + pu * c + pv * s).length_squared();
        // h' and h'' at t.
        let slope = |t: f64| {
            let (s, c) = t.sin_cos();
            let (s2, c2) = (2.0 * s * c, c * c - s * s);
            (
                -2.0 * aa * s + 2.0 * bb * c + d * s2 + 2.0 * cc * c2,
                -2.0 * aa * c - 2.0 * bb * s + 2.0 * d * c2 - 4.0 * cc * s2,
            )
        };
        const SAMPLES: usize = 16;
        let step = TAU / SAMPLES as f64;
        // cos and sin of the samples by rotation.
        let (sd, cd) = step.sin_cos();
        let mut hs = [0.0; SAMPLES];
        let (mut s, mut c) = (0.0, 1.0);
        for hk in &mut hs {
            *hk = h(s, c);
            (s, c) = (s * cd + c * sd, c * cd - s * sd);
        }
        let mut best = (0.0, f64::NEG_INFINITY);
        for k in 0..SAMPLES {
            let (before, after) = (hs[(k + SAMPLES - 1) % SAMPLES], hs[(k + 1) % SAMPLES]);
            if hs[k] < before || hs[k] < after {
                continue;
            }
            let t0 = step * k as f64;
            let (g0, _) = slope(t0);
            // h' > 0 at the sample: the maximum is after it.
            let (mut lo, mut hi) = if g0 > 0.0 {
                (t0, t0 + step)
            } else {
                (t0 - step, t0)
            };
            let mut t = t0;
            for _ in 0..40 {
                let (g1, g2) = slope(t);
                if g1 > 0.0 {
                    lo = t;
                } else {
                    hi = t;
                }
                let newton = t - g1 / g2;
                let next = if g2 < 0.0 && newton > lo && newton < hi {
                    newton
                } else {
                    (lo + hi) / 2.0
                };
                let done = (next - t).abs() < 1e-13;
                t = next;
                if done || hi - lo < 1e-13 {
                    break;
                }
            }
            let (s, c) = t.sin_cos();
            let ht = h(s, c);
            if ht > best.1 {
                best = (t, ht);
            }
        }
        let (s, c) = best.0.sin_cos();
        self.centre + self.u * c + self.v * s
    }
}
