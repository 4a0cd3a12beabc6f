//! Tests of the report figures: numbers against independent truths (Wilson bounds as roots of
//! their defining quadratic and a published table, the hull against a brute force), and the
//! PNGs decoded and measured (where a line of a known value lands, equal aspect).

use super::footprint::{convex_hull_2d, cross};
use super::*;
use image::RgbImage;
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::path::PathBuf;

const Z95: f64 = 1.959_964;

/// A fresh folder under the system temp dir, unique per test and process.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchfit-plots-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Checks the PNG signature and IHDR size by hand, then decodes the pixels.
fn load_png(path: &Path, size: (u32, u32)) -> RgbImage {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((w, h), size);
    image::load_from_memory(&bytes).unwrap().to_rgb8()
}

fn is(img: &RgbImage, x: u32, y: u32, c: RGBColor) -> bool {
    img.get_pixel(x, y).0 == [c.0, c.1, c.2]
}

/// Number of pixels of colour `c` in each row, over columns `x0..x1`.
fn row_counts(img: &RgbImage, c: RGBColor, x0: u32, x1: u32) -> Vec<usize> {
    (0..img.height())
        .map(|y| (x0..x1).filter(|&x| is(img, x, y, c)).count())
        .collect()
}

/// Number of pixels of colour `c` in each column, over rows `y0..y1`.
fn col_counts(img: &RgbImage, c: RGBColor, y0: u32, y1: u32) -> Vec<usize> {
    (0..img.width())
        .map(|x| (y0..y1).filter(|&y| is(img, x, y, c)).count())
        .collect()
}

/// Mean index of the entries above half the maximum (the centre of a thick line).
fn peak_centre(counts: &[usize]) -> f64 {
    let max = *counts.iter().max().unwrap();
    assert!(max > 0, "colour not found");
    let idx: Vec<usize> = (0..counts.len()).filter(|&i| 2 * counts[i] > max).collect();
    idx.iter().sum::<usize>() as f64 / idx.len() as f64
}

/// Bounding box (x0, y0, x1, y1) of the pixels of colour `c` inside the plot of the top view
/// (right of the y axis, above the x axis, below the title, left of the legend at x >= 800).
fn bbox(img: &RgbImage, c: RGBColor) -> (u32, u32, u32, u32) {
    let mut b = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        let inside = (100..790).contains(&x) && (45..530).contains(&y);
        if inside && p.0 == [c.0, c.1, c.2] {
            b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
        }
    }
    assert!(b.0 <= b.2, "colour not found");
    b
}

/// Hull by brute force: the points that are the end of some edge with every other point
/// strictly left of it or on the segment; returned sorted.
fn brute_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    let mut out = Vec::new();
    for &a in &p {
        for &b in &p {
            if a == b {
                continue;
            }
            let edge = p.iter().all(|&q| {
                let c = cross(a, b, q);
                let on_segment = c == 0.0
                    && (q[0] - a[0]) * (q[0] - b[0]) <= 0.0
                    && (q[1] - a[1]) * (q[1] - b[1]) <= 0.0;
                c > 0.0 || on_segment
            });
            if edge {
                out.push(a);
                out.push(b);
            }
        }
    }
    out.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    out.dedup();
    out
}

#[test]
fn hull_matches_brute_force() {
    // Small integer grids force duplicates and collinear triples; the arithmetic is exact.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..300 {
        let n = rng.random_range(3..25);
        let g = rng.random_range(2..8);
        let pts: Vec<[f64; 2]> = (0..n)
            .map(|_| {
                [
                    f64::from(rng.random_range(0..g)),
                    f64::from(rng.random_range(0..g)),
                ]
            })
            .collect();
        let hull = convex_hull_2d(&pts);
        let mut sorted = hull.clone();
        sorted.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        let brute = brute_hull(&pts);
        if brute.len() >= 3 {
            assert_eq!(sorted, brute, "case {case}: {pts:?}");
            // Strictly counter-clockwise, and every point inside or on the boundary.
            for i in 0..hull.len() {
                let (a, b, c) = (
                    hull[i],
                    hull[(i + 1) % hull.len()],
                    hull[(i + 2) % hull.len()],
                );
                assert!(cross(a, b, c) > 0.0, "case {case}: not strictly convex");
                assert!(pts.iter().all(|&q| cross(a, b, q) >= 0.0));
            }
        } else {
            // Collinear or a single point: the extreme points only.
            let mut distinct = pts.clone();
            distinct.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            distinct.dedup();
            let want = if distinct.len() == 1 {
                distinct.clone()
            } else {
                vec![distinct[0], distinct[distinct.len() - 1]]
            };
            assert_eq!(hull, want, "case {case}: {pts:?}");
        }
    }
    assert!(convex_hull_2d(&[]).is_empty());
    assert_eq!(
        convex_hull_2d(&[[f64::NAN, 0.0], [1.0, 1.0]]),
        vec![[1.0, 1.0]]
    );
}

#[test]
fn footprint_of_rotated_box_is_its_top_rectangle() {
    // Two pieces: a box split in half along x, plus a tilted pose component that must not
    // matter for x-y... it does, so keep the rotation about z only and check analytically.
    let half = |x0: f64, x1: f64| -> Vec<[f64; 3]> {
        let mut v = Vec::new();
        for x in [x0, x1] {
            for y in [-0.03, 0.03] {
                for z in [0.0, 0.04] {
                    v.push([x, y, z]);
                }
            }
        }
        v
    };
    let pieces = vec![half(-0.05, 0.0), half(0.0, 0.05)];
    let theta = 0.3_f64;
    let pose = Isometry3::new(
        nalgebra::Vector3::new(0.4, -0.1, 0.2),
        nalgebra::Vector3::z() * theta,
    );
    let fp = footprint(&pieces, &pose);
    assert_eq!(fp.len(), 4, "{fp:?}");
    let (c, s) = (theta.cos(), theta.sin());
    let mut want: Vec<[f64; 2]> = [[-0.05, -0.03], [0.05, -0.03], [0.05, 0.03], [-0.05, 0.03]]
        .iter()
        .map(|p| [0.4 + c * p[0] - s * p[1], -0.1 + s * p[0] + c * p[1]])
        .collect();
    for w in &mut want {
        let k = fp
            .iter()
            .position(|f| (f[0] - w[0]).abs() < 1e-12 && (f[1] - w[1]).abs() < 1e-12);
        assert!(k.is_some(), "corner {w:?} missing from {fp:?}");
    }
    // Counter-clockwise: positive signed area equal to the box's 0.1 x 0.06.
    let area: f64 = (0..4)
        .map(|i| {
            let (a, b) = (fp[i], fp[(i + 1) % 4]);
            0.5 * (a[0] * b[1] - a[1] * b[0])
        })
        .sum();
    assert!((area - 0.006).abs() < 1e-12);
}

fn constant_samples(levels: [f64; 3], t1: f64) -> Vec<ForceSample> {
    (0..=200)
        .map(|i| ForceSample {
            t: t1 * f64::from(i) / 200.0,
            f: levels,
        })
        .collect()
}

#[test]
fn forces_png_puts_constant_forces_at_proportional_rows_and_marks_steps() {
    let dir = temp_dir("forces");
    let path = dir.join("forces.png");
    let levels = [10.0, 4.0, -6.0];
    let steps = vec![
        StepSpan {
            name: "approach".into(),
            t0: 0.5,
            t1: 1.0,
        },
        StepSpan {
            name: "guarded move".into(),
            t0: 1.0,
            t1: 2.0,
        },
        StepSpan {
            name: "slide".into(),
            t0: 2.0,
            t1: 4.0,
        },
    ];
    forces_png(&path, &constant_samples(levels, 5.0), &steps, "constant").unwrap();
    let img = load_png(&path, FIG_SIZE);
    // Rows of the three lines, measured left of the legend (upper right).
    let rows: Vec<f64> = (0..3)
        .map(|k| peak_centre(&row_counts(&img, FORCE_COLOURS[k], 120, 700)))
        .collect();
    assert!(rows[0] < rows[1] && rows[1] < rows[2], "{rows:?}");
    // The y axis is linear: the row gaps are in the ratio of the force gaps, 6 : 10.
    let ratio = (rows[1] - rows[0]) / (rows[2] - rows[1]);
    assert!((ratio - 0.6).abs() < 0.03, "{rows:?} ratio {ratio}");
    // Each line is a horizontal line across the plot, not a few stray pixels.
    for k in 0..3 {
        let r = rows[k].round() as usize;
        let counts = row_counts(&img, FORCE_COLOURS[k], 0, img.width());
        let n = counts[r.saturating_sub(1)..=r + 1]
            .iter()
            .max()
            .copied()
            .unwrap();
        assert!(n > 700, "line {k}: {n} pixels on row {r}");
    }
    // Step boundaries at t = 0.5, 1, 2, 4: columns in the ratio of the times.
    let cols = col_counts(&img, STEP_LINE, 100, 500);
    let line_cols: Vec<usize> = (0..cols.len()).filter(|&x| cols[x] > 200).collect();
    assert_eq!(line_cols.len(), 4, "{line_cols:?}");
    let c: Vec<f64> = line_cols.iter().map(|&x| x as f64).collect();
    let ratio = (c[2] - c[1]) / (c[3] - c[1]);
    assert!((ratio - 1.0 / 3.0).abs() < 0.01, "{c:?}");
    // Step names: dark text pixels above the plot, below the title.
    let text = (c[0] as u32..c[3] as u32)
        .flat_map(|x| (40..72).map(move |y| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&v| v < 128))
        .count();
    assert!(text > 50, "{text} dark pixels where the step names go");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn forces_png_skips_nan_and_rejects_bad_input() {
    let dir = temp_dir("forces-nan");
    let path = dir.join("f.png");
    let mut samples = constant_samples([5.0, 0.0, -5.0], 2.0);
    for s in samples.iter_mut().skip(50).take(10) {
        s.f[0] = f64::NAN;
    }
    samples[120].t = f64::INFINITY;
    forces_png(&path, &samples, &[], "with gaps").unwrap();
    let img = load_png(&path, FIG_SIZE);
    let r = peak_centre(&row_counts(&img, FORCE_COLOURS[0], 120, 700)).round() as u32;
    // The Fx line is broken where its samples are NaN: a gap in the row, 10 of 200 samples.
    let run: Vec<bool> = (0..img.width())
        .map(|x| is(&img, x, r, FORCE_COLOURS[0]))
        .collect();
    let first = run.iter().position(|&b| b).unwrap();
    let last = run.iter().rposition(|&b| b).unwrap();
    let gap = run[first..=last].iter().filter(|&&b| !b).count();
    assert!(gap > 20, "gap of {gap} px");

    let e = forces_png(&path, &[], &[], "x").unwrap_err().to_string();
    assert!(e.contains("no force samples"), "{e}");
    let all_nan: Vec<ForceSample> = (0..5)
        .map(|i| ForceSample {
            t: f64::from(i),
            f: [f64::NAN; 3],
        })
        .collect();
    let e = forces_png(&path, &all_nan, &[], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("none of the 5 force samples is finite"), "{e}");
    let bad = [StepSpan {
        name: "lift".into(),
        t0: 2.0,
        t1: 1.0,
    }];
    let e = forces_png(&path, &samples, &bad, "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("step 0 (\"lift\")"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn rect(cx: f64, cy: f64, w: f64, h: f64) -> Vec<[f64; 2]> {
    vec![
        [cx - w / 2.0, cy - h / 2.0],
        [cx + w / 2.0, cy - h / 2.0],
        [cx + w / 2.0, cy + h / 2.0],
        [cx - w / 2.0, cy + h / 2.0],
    ]
}

#[test]
fn topview_png_has_equal_aspect_and_draws_every_layer() {
    let dir = temp_dir("topview");
    // A wide and a tall layout: the drawn rectangle keeps its 4 : 1 shape in both.
    for (k, (w, h)) in [(0.2, 0.05), (0.05, 0.2)].into_iter().enumerate() {
        let path = dir.join(format!("top{k}.png"));
        let outlines = vec![
            Outline {
                label: "nominal".into(),
                polygon: rect(0.5, 0.0, 0.1, 0.1),
                style: OutlineStyle::Nominal,
            },
            Outline {
                label: "true".into(),
                polygon: rect(0.52, 0.01, 0.1, 0.1),
                style: OutlineStyle::True,
            },
            Outline {
                label: "estimate".into(),
                polygon: rect(0.55, 0.02, w, h),
                style: OutlineStyle::Estimated,
            },
        ];
        let contacts = [[0.45, -0.02], [0.46, 0.03]];
        topview_png(&path, &outlines, &contacts, "top").unwrap();
        let img = load_png(&path, FIG_SIZE);
        let b = bbox(&img, ESTIMATE_COLOURS[0]);
        let (bw, bh) = (f64::from(b.2 - b.0), f64::from(b.3 - b.1));
        let want = w / h;
        assert!(
            (bw / bh - want).abs() < 0.04 * want,
            "{b:?}: {bw} x {bh}, want ratio {want}"
        );
        // The true square is square.
        let t = bbox(&img, TRUE_COLOUR);
        let (tw, th) = (f64::from(t.2 - t.0), f64::from(t.3 - t.1));
        assert!(tw > 50.0 && (tw / th - 1.0).abs() < 0.04, "{t:?}");
        // Nominal dashed grey and the contact dots are there.
        let grey = img
            .pixels()
            .filter(|p| p.0 == [NOMINAL_COLOUR.0, NOMINAL_COLOUR.1, NOMINAL_COLOUR.2])
            .count();
        assert!(grey > 200, "{grey} nominal pixels");
        let dots = bbox(&img, CONTACT_COLOUR);
        assert!(dots.2 > dots.0 && dots.3 > dots.1);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn topview_png_rejects_bad_input() {
    let dir = temp_dir("topview-bad");
    let path = dir.join("t.png");
    let e = topview_png(&path, &[], &[], "x").unwrap_err().to_string();
    assert!(e.contains("no outlines"), "{e}");
    let two = [Outline {
        label: "flat".into(),
        polygon: vec![[0.0, 0.0], [1.0, 0.0]],
        style: OutlineStyle::True,
    }];
    let e = topview_png(&path, &two, &[], "x").unwrap_err().to_string();
    assert!(e.contains("outline 0 (\"flat\") has 2 vertices"), "{e}");
    let mut poly = rect(0.0, 0.0, 1.0, 1.0);
    poly[2][1] = f64::NAN;
    let nan = [Outline {
        label: "est".into(),
        polygon: poly,
        style: OutlineStyle::Estimated,
    }];
    let e = topview_png(&path, &nan, &[], "x").unwrap_err().to_string();
    assert!(
        e.contains("outline 0 (\"est\") vertex 2 is not finite"),
        "{e}"
    );
    let ok = [Outline {
        label: "t".into(),
        polygon: rect(0.0, 0.0, 1.0, 1.0),
        style: OutlineStyle::True,
    }];
    let e = topview_png(&path, &ok, &[[0.0, f64::NAN]], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("contact point 0 is not finite"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn bin(lo: f64, hi: f64, n: usize, w: usize, wo: usize) -> Bin {
    Bin {
        lo,
        hi,
        n,
        success_with: w,
        success_without: wo,
        ci_with: wilson_interval(w, n, Z95),
        ci_without: wilson_interval(wo, n, Z95),
        ..Bin::default()
    }
}

#[test]
fn success_png_places_rates_and_markers() {
    let dir = temp_dir("success");
    let path = dir.join("s.png");
    // With estimation always seats, without never: the two curves sit at 100 % and 0 %.
    let off: Vec<Bin> = (0..7)
        .map(|i| bin(0.01 * f64::from(i), 0.01 * f64::from(i + 1), 40, 40, 0))
        .collect();
    let ang: Vec<Bin> = (0..6)
        .map(|i| bin(5.0 * f64::from(i), 5.0 * f64::from(i + 1), 40, 40, 0))
        .collect();
    success_png(&path, &off, &ang, &dissertation_markers(), "s").unwrap();
    let img = load_png(&path, SUCCESS_SIZE);
    let half = img.width() / 2;
    for (x0, x1) in [(0, half), (half, img.width())] {
        let with = peak_centre(&row_counts(&img, WITH_COLOUR, x0, x1));
        let without = peak_centre(&row_counts(&img, WITHOUT_COLOUR, x0, x1));
        // 0 % is far below 100 %: most of the plot height (about 400 px for 0..114 %).
        assert!(
            without - with > 300.0,
            "panel {x0}: rows {with} and {without}"
        );
        // Three dashed marker lines per panel.
        let cols = col_counts(&img, MARKER_COLOUR, 100, 500);
        let lines = (x0 as usize..x1 as usize)
            .filter(|&x| cols[x] > 60 && cols[x - 1] <= 60)
            .count();
        assert_eq!(lines, 3, "panel {x0}");
    }
    // Empty bins (n = 0) are left out rather than plotted as 0 %.
    let mut sparse = off.clone();
    sparse[3] = bin(0.03, 0.04, 0, 0, 0);
    success_png(&path, &sparse, &ang, &[], "s").unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn success_png_rejects_bad_input() {
    let dir = temp_dir("success-bad");
    let path = dir.join("s.png");
    let good = [bin(0.0, 0.01, 10, 5, 3)];
    let e = success_png(&path, &[], &good, &[], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no offset bins"), "{e}");
    let e = success_png(&path, &good, &[], &[], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no angle bins"), "{e}");
    let mut too_many = good[0].clone();
    too_many.success_with = 11;
    let e = success_png(&path, &good, &[too_many], &[], "x")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("angle bin 0") && e.contains("out of 10 trials"),
        "{e}"
    );
    let mut nan_ci = good[0].clone();
    nan_ci.ci_without = wilson_interval(12, 10, Z95);
    let e = success_png(&path, &[nan_ci], &good, &[], "x")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("offset bin 0") && e.contains("ci_without"),
        "{e}"
    );
    let mut edges = good[0].clone();
    edges.hi = edges.lo;
    let e = success_png(&path, &[edges], &good, &[], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("invalid edges"), "{e}");
    let m = [Marker {
        label: "m".into(),
        offset_m: f64::NAN,
        angle_deg: 1.0,
    }];
    let e = success_png(&path, &good, &good, &m, "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("marker 0 (\"m\")"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unwritable_path_is_an_error_naming_it() {
    let path = std::env::temp_dir()
        .join(format!("touchfit-plots-missing-{}", std::process::id()))
        .join("no")
        .join("f.png");
    let e = forces_png(&path, &constant_samples([1.0, 2.0, 3.0], 1.0), &[], "x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.png"), "{e}");
}

#[test]
fn single_sample_and_many_short_steps_still_render() {
    let dir = temp_dir("forces-edge");
    let one = [ForceSample {
        t: 3.0,
        f: [1.0, -1.0, 0.5],
    }];
    forces_png(&dir.join("one.png"), &one, &[], "one sample").unwrap();
    load_png(&dir.join("one.png"), FIG_SIZE);
    // Ten steps, some far too short for their names: shortened, not overprinted or dropped.
    let names = [
        "approach",
        "guarded move to side face",
        "exploratory slide",
        "align",
        "lift",
        "put down",
        "roll into slot",
        "slide to stop",
        "release",
        "retreat",
    ];
    let mut t = 0.0;
    let steps: Vec<StepSpan> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let d = if i % 3 == 1 { 0.1 } else { 1.0 };
            t += d;
            StepSpan {
                name: (*n).into(),
                t0: t - d,
                t1: t,
            }
        })
        .collect();
    let samples: Vec<ForceSample> = (0..=400)
        .map(|i| {
            let t = t * f64::from(i) / 400.0;
            ForceSample {
                t,
                f: [(3.0 * t).sin() * 8.0, 2.0, -(t * 0.5).cos() * 5.0],
            }
        })
        .collect();
    forces_png(&dir.join("many.png"), &samples, &steps, "ten steps").unwrap();
    load_png(&dir.join("many.png"), FIG_SIZE);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tick_labels_have_enough_decimals_and_no_negative_zero() {
    assert_eq!(tick_label(-1e-17, 2.0), "0.0");
    assert_eq!(tick_label(0.125, 0.2), "0.12"); // round half to even in the formatter
    assert_eq!(tick_label(0.6, 0.25), "0.60");
    assert_eq!(tick_label(0.6, 0.05), "0.600");
    assert_eq!(tick_label(250.0, 1000.0), "250");
}
