//! The cradle's groove: its surface, the pieces around it and those across it (see
//! `PartShape::cradle`).

use super::GrooveSurface;
use crate::scene::PartShape;
use touchfit::math::Pose;

/// The width (m) of the band of a groove's wall that only its exact surface holds against a
/// cylinder: the pieces around the groove keep this clear of it. 2 mm, eight times the
/// default contact prediction: a cylinder in contact with the wall is never within the
/// prediction distance of them.
pub const GROOVE_BAND: f64 = 0.002;

/// The cradle's groove surface, the pieces a cylinder meets around it and those a cylinder
/// across the groove meets (see [`PartShape::cradle`]), from the cradle's pieces `real`
/// ([`touchfit::geometry::cradle_pieces`] of `spec`); `None` when its walls are too thin for
/// the band.
///
/// In the cradle's frame (top face y = 0, groove axis z, [`touchfit::geometry::cradle_pieces`]):
/// the floor below y = -(r + band), a block under the back wall down to it, on each side a
/// block from beyond the wedges to the side face, and wedges whose inner faces are tangent to
/// the circle of radius r + band from the floor up to the lip slab's lower edge. Across the
/// groove: the cradle's floor, lip slabs and back wall, its other slabs cut off short of the
/// side faces, and on each side a block from there to the side face.
#[allow(clippy::type_complexity)]
pub(crate) fn cradle_groove(
    spec: &touchfit::geometry::CradleSpec,
    real: &[touchfit::geometry::ConvexMesh],
) -> Option<(
    GrooveSurface,
    Vec<(Pose, PartShape)>,
    Vec<(Pose, PartShape)>,
)> {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_8};
    let (w2, h, l2) = (spec.width / 2.0, spec.height, spec.length / 2.0);
    let r = spec.slot_radius;
    let (z0, z1) = (-l2, l2 - spec.back_wall);
    let n = spec.slabs;
    if GROOVE_BAND * 4.0 > (w2 - r).min(h - r) {
        return None;
    }
    let r_out = r + GROOVE_BAND;
    // The lip slab (cradle_pieces' last of each side) spans (n - 1) / n of pi / 2 from the
    // floor up; its lower inner vertex lies on the circle through the slabs' vertices.
    let dphi = FRAC_PI_2 / n as f64;
    let lip = dphi * (n - 1) as f64;
    let y_lip = -(r / (dphi / 2.0).cos()) * lip.cos();
    // Wedges of at most 22.5 deg from the floor to the lip angle.
    let m = (lip / FRAC_PI_8).ceil().max(1.0) as usize;
    let dw = lip / m as f64;
    let rv = r_out / (dw / 2.0).cos();
    let on = |phi: f64| (rv * phi.sin(), -rv * phi.cos());
    let mut chords = Vec::with_capacity(m);
    for k in 0..m {
        let a = if k == 0 {
            (0.0, -r_out)
        } else {
            on(dw * k as f64)
        };
        let mut b = on(dw * (k + 1) as f64);
        if k + 1 == m {
            // Up the same tangent line to the lip slab's lower edge.
            let t = (y_lip - a.1) / (b.1 - a.1);
            b = (a.0 + t * (b.0 - a.0), y_lip);
        }
        chords.push((a, b));
    }
    let rc = chords.iter().map(|(_, b)| b.0).fold(0.0, f64::max) + 1e-3;
    if rc + 1e-3 > w2 {
        return None;
    }
    let prism = |poly: &[(f64, f64)], za: f64, zb: f64| {
        let mut points = Vec::with_capacity(poly.len() * 2);
        for &(x, y) in poly {
            points.push([x, y, za]);
            points.push([x, y, zb]);
        }
        (Pose::identity(), PartShape::ConvexHull { points })
    };
    // One side's pieces between two heights: a block from x = rc to the side face, and
    // between it and the groove one piece per chord (inner vertices a and b).
    let side_pieces = |side: f64, rc: f64, bottom: f64, chords: &[((f64, f64), (f64, f64))]| {
        let block = [
            (side * rc, bottom),
            (side * w2, bottom),
            (side * w2, y_lip),
            (side * rc, y_lip),
        ];
        std::iter::once(prism(&block, z0, z1))
            .chain(chords.iter().map(move |&(a, b)| {
                let poly = [
                    (side * a.0, a.1),
                    (side * b.0, b.1),
                    (side * rc, b.1),
                    (side * rc, a.1),
                ];
                prism(&poly, z0, z1)
            }))
            .collect::<Vec<_>>()
    };
    let mut around = vec![
        prism(&[(-w2, -h), (w2, -h), (w2, -r_out), (-w2, -r_out)], -l2, l2),
        prism(&[(-w2, -r_out), (w2, -r_out), (w2, -r), (-w2, -r)], z1, l2),
    ];
    for side in [-1.0, 1.0] {
        around.extend(side_pieces(side, rc, -r_out, &chords));
    }
    // Across the groove: cradle_pieces' slabs below the lip (0..n-1 a side), from their
    // chords to x = rc_across only, and blocks from there to the side faces.
    let rv_real = r / (dphi / 2.0).cos();
    let on_real = |phi: f64| (rv_real * phi.sin(), -rv_real * phi.cos());
    let rc_across = on_real(lip).0 + 1e-3;
    if rc_across + 1e-3 > w2 {
        return None;
    }
    let real_chords: Vec<_> = (0..n - 1)
        .map(|k| {
            let a = if k == 0 {
                (0.0, -r)
            } else {
                on_real(dphi * k as f64)
            };
            (a, on_real(dphi * (k + 1) as f64))
        })
        .collect();
    let hull = |i: usize| (Pose::identity(), PartShape::hull_of(&real[i]));
    let mut across = vec![hull(0), hull(n), hull(2 * n), hull(2 * n + 1)];
    for side in [-1.0, 1.0] {
        across.extend(side_pieces(side, rc_across, -r, &real_chords));
    }
    // cradle_pieces' order: the floor, slabs 0..n of the -x side, of the +x side, the back
    // wall; the surface replaces all but each side's last slab and the back wall.
    let replaced = std::iter::once(0).chain(1..n).chain(n + 1..2 * n).collect();
    let groove = GrooveSurface {
        radius: r,
        band: GROOVE_BAND,
        z_min: z0,
        z_max: z1,
        lip_angle: lip,
        replaced,
    };
    Some((groove, around, across))
}
