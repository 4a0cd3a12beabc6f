//! PNG figures for run and sweep reports: estimated force against time (Figs. 28-40), part B
//! from above (Fig. 41), and success rate against initial pose error (issue 7).
//!
//! Plain data in, PNG out: nothing here knows about the executor. Every function checks its
//! input first and returns an error naming the offending item (empty input, NaN in a polygon,
//! a bin with more successes than trials) instead of panicking or drawing nonsense; NaN force
//! samples are the exception, they are skipped (the line is broken there) because a log may
//! legitimately hold a few samples where the force estimate was undefined.

use anyhow::{bail, Context, Result};
use nalgebra::{Isometry3, Point3};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Font family for all text; fontconfig resolves it (DejaVu Sans on a stock Linux).
const FONT: &str = "sans-serif";
/// Colours of Fx, Fy, Fz (tab10 red, green, blue: distinguishable, also in greyscale order).
const FORCE_COLOURS: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];
/// Colour of the step boundaries in the force plot.
const STEP_LINE: RGBColor = RGBColor(150, 150, 150);
/// Nominal outline (dashed).
const NOMINAL_COLOUR: RGBColor = RGBColor(140, 140, 140);
/// True outline (solid).
const TRUE_COLOUR: RGBColor = RGBColor(0, 0, 0);
/// Estimated outlines, in order of appearance (blue, orange, purple).
const ESTIMATE_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];
/// Outlines of style `Other`, in order of appearance (brown, pink, olive).
const OTHER_COLOURS: [RGBColor; 3] = [
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
];
/// Contact points in the top view.
const CONTACT_COLOUR: RGBColor = RGBColor(214, 39, 40);
/// "With estimation" and "without estimation" in the success plot.
const WITH_COLOUR: RGBColor = RGBColor(31, 119, 180);
const WITHOUT_COLOUR: RGBColor = RGBColor(214, 39, 40);
/// Scenario markers in the success plot.
const MARKER_COLOUR: RGBColor = RGBColor(90, 90, 90);

/// Size of the force and top-view figures in pixels.
const FIG_SIZE: (u32, u32) = (1000, 600);
/// Size of the two-panel success figure in pixels.
const SUCCESS_SIZE: (u32, u32) = (1200, 550);

pub use touchfit_lab::sweep::Bin;
pub use touchfit_lab::{ForceSample, StepSpan};

/// How an outline of part B is drawn in the top view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutlineStyle {
    /// The nominal pose: dashed grey.
    Nominal,
    /// The simulator's true pose: solid black.
    True,
    /// An estimate: solid, one colour per estimated outline.
    Estimated,
    /// Anything else: thin solid, the next estimate colour.
    Other,
}

/// One outline of part B seen from above.
#[derive(Debug, Clone, PartialEq)]
pub struct Outline {
    /// Legend text.
    pub label: String,
    /// Closed polygon in world x-y (metres); the last vertex connects to the first.
    pub polygon: Vec<[f64; 2]>,
    /// Line style.
    pub style: OutlineStyle,
}

/// A reference scenario marked on the success plot (the dissertation's three experiments).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Text next to the line.
    pub label: String,
    /// Offset of the scenario in metres.
    pub offset_m: f64,
    /// Rotation of the scenario in degrees.
    pub angle_deg: f64,
}

/// The dissertation's three experiments (Chapter 5, Eqs. 68, 71, 74): initial offset and
/// rotation of B against the nominal pose of Eq. 65.
pub fn dissertation_markers() -> Vec<Marker> {
    [
        ("exp. 1", 0.022, 4.9),
        ("exp. 2", 0.062, 26.4),
        ("exp. 3", 0.056, 17.5),
    ]
    .iter()
    .map(|&(l, o, a)| Marker {
        label: l.to_string(),
        offset_m: o,
        angle_deg: a,
    })
    .collect()
}

pub use touchfit_lab::stats::wilson_interval;

/// 2-D cross product of (a - o) and (b - o): positive when o, a, b turn counter-clockwise.
fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull of 2-D points by Andrew's monotone chain: counter-clockwise, starting at the
/// lowest-x (then lowest-y) point, without repeated or collinear vertices. Non-finite points
/// are ignored. Fewer than three distinct points, or all collinear, give the one or two
/// extreme points.
pub fn convex_hull_2d(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .collect();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    // Lower chain left to right, then upper chain right to left; `<= 0` drops collinear points.
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    if hull.len() < 3 {
        // All points collinear: the chains collapse to the two end points.
        return vec![p[0], p[p.len() - 1]];
    }
    hull
}

/// Footprint of part B seen from above: the vertices of B's convex pieces (in B's frame) moved
/// by the pose `x_wb`, projected to the world x-y plane, and their 2-D convex hull
/// (counter-clockwise). For the top view of Fig. 41.
pub fn footprint(pieces_vertices_b: &[Vec<[f64; 3]>], x_wb: &Isometry3<f64>) -> Vec<[f64; 2]> {
    let projected: Vec<[f64; 2]> = pieces_vertices_b
        .iter()
        .flatten()
        .map(|v| {
            let w = x_wb * Point3::new(v[0], v[1], v[2]);
            [w.x, w.y]
        })
        .collect();
    convex_hull_2d(&projected)
}

/// "Nice" range padding: the span grown by `frac` on both sides, never zero-width.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= f64::EPSILON * lo.abs().max(hi.abs()).max(1.0) {
        let d = 0.5 * lo.abs().max(1.0);
        return (lo - d, hi + d);
    }
    (lo - frac * span, hi + frac * span)
}

/// Tick label with as many decimals as a tenth of `span` needs, and no "-0.0".
fn tick_label(v: f64, span: f64) -> String {
    let step = (span / 10.0).abs().max(1e-12);
    let decimals = (-step.log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{v:.decimals$}");
    if s.parse::<f64>() == Ok(0.0) {
        format!("{:.decimals$}", 0.0)
    } else {
        s
    }
}

/// Shortens `text` with an ellipsis until it fits in `max_px` pixels.
fn fit_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    max_px: u32,
) -> String {
    let width = |s: &str| area.estimate_text_size(s, style).map_or(0, |(w, _)| w);
    if width(text) <= max_px {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    for keep in (1..chars.len()).rev() {
        let s: String = chars[..keep].iter().collect::<String>() + "…";
        if width(&s) <= max_px {
            return s;
        }
    }
    String::new()
}

/// Estimated end-effector force components against time, with the steps marked (as the
/// dissertation's Figs. 28-40): vertical grey lines at step boundaries and the step names
/// along the top in two alternating rows. Samples with a non-finite time or component are
/// skipped (the line is broken there); at least one finite sample is required. Writes a
/// 1000x600 PNG to `path`.
pub fn forces_png(
    path: &Path,
    samples: &[ForceSample],
    steps: &[StepSpan],
    title: &str,
) -> Result<()> {
    if samples.is_empty() {
        bail!("force plot {}: no force samples", path.display());
    }
    let finite = |s: &ForceSample| s.t.is_finite() && s.f.iter().all(|v| v.is_finite());
    let good: Vec<&ForceSample> = samples.iter().filter(|s| finite(s)).collect();
    if good.is_empty() {
        bail!(
            "force plot {}: none of the {} force samples is finite",
            path.display(),
            samples.len()
        );
    }
    for (i, s) in steps.iter().enumerate() {
        if !(s.t0.is_finite() && s.t1.is_finite() && s.t1 >= s.t0) {
            bail!(
                "force plot {}: step {i} ({:?}) has an invalid span [{}, {}] s",
                path.display(),
                s.name,
                s.t0,
                s.t1
            );
        }
    }
    let (mut t_lo, mut t_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut f_lo, mut f_hi) = (0.0_f64, 0.0_f64); // keep zero in view
    for s in &good {
        t_lo = t_lo.min(s.t);
        t_hi = t_hi.max(s.t);
        for v in s.f {
            f_lo = f_lo.min(v);
            f_hi = f_hi.max(v);
        }
    }
    for s in steps {
        t_lo = t_lo.min(s.t0);
        t_hi = t_hi.max(s.t1);
    }
    if t_hi <= t_lo {
        t_hi = t_lo + 1.0;
    }
    let (f_lo, f_hi) = padded(f_lo, f_hi, 0.08);

    let root = BitMapBackend::new(path, FIG_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let area = root.titled(title, (FONT, 24))?;
    let mut chart = ChartBuilder::on(&area)
        .margin(12)
        // Room above the plot for two rows of step names.
        .margin_top(if steps.is_empty() { 12 } else { 44 })
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(t_lo..t_hi, f_lo..f_hi)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("estimated end-effector force (N), world axes")
        .x_label_formatter(&|v| tick_label(*v, t_hi - t_lo))
        .y_label_formatter(&|v| tick_label(*v, f_hi - f_lo))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;

    // Step boundaries first so the force lines are drawn over them.
    let mut bounds: Vec<f64> = steps.iter().flat_map(|s| [s.t0, s.t1]).collect();
    bounds.sort_by(f64::total_cmp);
    bounds.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * (1.0 + b.abs()));
    chart.draw_series(
        bounds
            .iter()
            .map(|&t| PathElement::new(vec![(t, f_lo), (t, f_hi)], STEP_LINE.stroke_width(1))),
    )?;

    for (k, name) in ["Fx", "Fy", "Fz"].iter().enumerate() {
        // Runs of consecutive finite samples; a non-finite one ends a run.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for s in samples {
            if finite(s) {
                runs.last_mut().expect("never empty").push((s.t, s.f[k]));
            } else if !runs.last().expect("never empty").is_empty() {
                runs.push(Vec::new());
            }
        }
        let colour = FORCE_COLOURS[k];
        // A run of one sample has no length; show it as a dot.
        chart.draw_series(
            runs.iter()
                .filter(|r| r.len() == 1)
                .map(|r| Circle::new(r[0], 3, colour.filled())),
        )?;
        chart
            .draw_series(
                runs.into_iter()
                    .filter(|r| !r.is_empty())
                    .map(move |r| PathElement::new(r, colour.stroke_width(2))),
            )?
            .label(format!("{name} (N)"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;

    // Step names above the plot, centred on their span, alternating between two rows so that
    // neighbours do not collide; a name longer than twice its span is shortened.
    let style: TextStyle<'_> = (FONT, 14).into_font().color(&BLACK);
    let (_, y_top) = chart.backend_coord(&(t_lo, f_hi));
    for (i, s) in steps.iter().enumerate() {
        let (x0, _) = chart.backend_coord(&(s.t0, f_hi));
        let (x1, _) = chart.backend_coord(&(s.t1, f_hi));
        let width = (x1 - x0).max(1) as u32;
        let text = fit_text(&root, &s.name, &style, 2 * width);
        if text.is_empty() {
            continue;
        }
        let row = if i % 2 == 0 { 22 } else { 6 };
        root.draw(&Text::new(
            text,
            ((x0 + x1) / 2, y_top - row),
            style.pos(Pos::new(HPos::Center, VPos::Bottom)),
        ))?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Part B from above (world x-y in metres, equal scale on both axes), as in Fig. 41: nominal
/// outlines dashed grey, true solid black, estimated solid in colour, contact points as small
/// red dots. Every outline needs at least three vertices, all finite; contact points must be
/// finite. Writes a 1000x600 PNG to `path`.
pub fn topview_png(
    path: &Path,
    outlines: &[Outline],
    contact_points: &[[f64; 2]],
    title: &str,
) -> Result<()> {
    if outlines.is_empty() {
        bail!("top view {}: no outlines to draw", path.display());
    }
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (i, o) in outlines.iter().enumerate() {
        if o.polygon.len() < 3 {
            bail!(
                "top view {}: outline {i} ({:?}) has {} vertices, at least 3 needed",
                path.display(),
                o.label,
                o.polygon.len()
            );
        }
        for (j, v) in o.polygon.iter().enumerate() {
            if !(v[0].is_finite() && v[1].is_finite()) {
                bail!(
                    "top view {}: outline {i} ({:?}) vertex {j} is not finite: {v:?}",
                    path.display(),
                    o.label
                );
            }
            x_lo = x_lo.min(v[0]);
            x_hi = x_hi.max(v[0]);
            y_lo = y_lo.min(v[1]);
            y_hi = y_hi.max(v[1]);
        }
    }
    for (j, p) in contact_points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            bail!(
                "top view {}: contact point {j} is not finite: {p:?}",
                path.display()
            );
        }
        x_lo = x_lo.min(p[0]);
        x_hi = x_hi.max(p[0]);
        y_lo = y_lo.min(p[1]);
        y_hi = y_hi.max(p[1]);
    }
    let (x_lo, x_hi) = padded(x_lo, x_hi, 0.06);
    let (y_lo, y_hi) = padded(y_lo, y_hi, 0.06);

    let root = BitMapBackend::new(path, FIG_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let area = root.titled(title, (FONT, 24))?;
    let builder = |xr: std::ops::Range<f64>, yr: std::ops::Range<f64>| {
        ChartBuilder::on(&area)
            .margin(12)
            .margin_right(200) // legend outside the drawing, on the right
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(xr, yr)
    };
    // Equal aspect: measure the plotting area once, then widen the tighter axis so one metre
    // is the same number of pixels both ways (building draws nothing, so building twice is
    // free).
    let (w_px, h_px) = builder(0.0..1.0, 0.0..1.0)?.plotting_area().dim_in_pixel();
    let (w_px, h_px) = (f64::from(w_px.max(1)), f64::from(h_px.max(1)));
    let scale = ((x_hi - x_lo) / w_px).max((y_hi - y_lo) / h_px); // metres per pixel
    let (xc, yc) = (0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi));
    let (hx, hy) = (0.5 * scale * w_px, 0.5 * scale * h_px);
    let mut chart = builder(xc - hx..xc + hx, yc - hy..yc + hy)?;
    chart
        .configure_mesh()
        .x_desc("world x (m)")
        .y_desc("world y (m)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_label_formatter(&|v| tick_label(*v, 2.0 * hx))
        .y_label_formatter(&|v| tick_label(*v, 2.0 * hy))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(220, 220, 220))
        .draw()?;

    // The legend is drawn by hand to the right of the plot: plotters clips series labels to
    // the plotting area, and inside it they would hide outlines.
    let mut legend: Vec<(String, ShapeStyle, bool)> = Vec::new();
    let (mut n_est, mut n_other) = (0, 0);
    for o in outlines {
        let mut closed: Vec<(f64, f64)> = o.polygon.iter().map(|v| (v[0], v[1])).collect();
        closed.push(closed[0]);
        let (style, dashed) = match o.style {
            OutlineStyle::Nominal => (NOMINAL_COLOUR.stroke_width(2), true),
            OutlineStyle::True => (TRUE_COLOUR.stroke_width(2), false),
            OutlineStyle::Estimated => {
                n_est += 1;
                (
                    ESTIMATE_COLOURS[(n_est - 1) % ESTIMATE_COLOURS.len()].stroke_width(2),
                    false,
                )
            }
            OutlineStyle::Other => {
                n_other += 1;
                (
                    OTHER_COLOURS[(n_other - 1) % OTHER_COLOURS.len()].stroke_width(1),
                    false,
                )
            }
        };
        if dashed {
            chart.draw_series(DashedLineSeries::new(closed, 10, 6, style))?;
        } else {
            chart.draw_series(std::iter::once(PathElement::new(closed, style)))?;
        }
        legend.push((o.label.clone(), style, dashed));
    }
    chart.draw_series(
        contact_points
            .iter()
            .map(|p| Circle::new((p[0], p[1]), 3, CONTACT_COLOUR.filled())),
    )?;
    let (x_plot_right, y_plot_top) = chart.backend_coord(&(xc + hx, yc + hy));
    let text_style: TextStyle<'_> = (FONT, 15).into_font().color(&BLACK);
    let x0 = x_plot_right + 20;
    let mut y = y_plot_top + 10;
    for (label, style, dashed) in &legend {
        if *dashed {
            for k in 0..2 {
                let a = x0 + 14 * k;
                root.draw(&PathElement::new(vec![(a, y), (a + 9, y)], *style))?;
            }
        } else {
            root.draw(&PathElement::new(vec![(x0, y), (x0 + 24, y)], *style))?;
        }
        let text = fit_text(
            &root,
            label,
            &text_style,
            (FIG_SIZE.0 as i32 - x0 - 40).max(1) as u32,
        );
        root.draw(&Text::new(
            text,
            (x0 + 32, y),
            text_style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        y += 22;
    }
    if !contact_points.is_empty() {
        root.draw(&Circle::new((x0 + 12, y), 3, CONTACT_COLOUR.filled()))?;
        root.draw(&Text::new(
            "contact points",
            (x0 + 32, y),
            text_style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Checks one bin of the success plot; `unit` names the bin kind in the message.
fn check_bin(path: &Path, kind: &str, i: usize, b: &Bin) -> Result<()> {
    let where_ = || format!("success plot {}: {kind} bin {i}", path.display());
    if !(b.lo.is_finite() && b.hi.is_finite() && b.hi > b.lo) {
        bail!("{}: invalid edges [{}, {})", where_(), b.lo, b.hi);
    }
    if b.success_with > b.n || b.success_without > b.n {
        bail!(
            "{}: {} / {} successes (with / without estimation) out of {} trials",
            where_(),
            b.success_with,
            b.success_without,
            b.n
        );
    }
    for (name, (lo, hi)) in [("ci_with", b.ci_with), ("ci_without", b.ci_without)] {
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 1.0) {
            bail!(
                "{}: {name} ({lo}, {hi}) is not an interval inside [0, 1]",
                where_()
            );
        }
    }
    Ok(())
}

/// One panel of the success plot. `to_x` converts bin edges and marker positions to the
/// plotted unit.
fn success_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    bins: &[Bin],
    markers: &[(String, f64)],
    x_desc: &str,
    caption: &str,
    to_x: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut x_lo = bins
        .iter()
        .map(|b| b.lo * to_x)
        .fold(f64::INFINITY, f64::min);
    let mut x_hi = bins
        .iter()
        .map(|b| b.hi * to_x)
        .fold(f64::NEG_INFINITY, f64::max);
    for (_, m) in markers {
        x_lo = x_lo.min(*m);
        x_hi = x_hi.max(*m);
    }
    x_lo = x_lo.min(0.0);
    // Room on the right for a centred marker label.
    let x_hi = x_hi + 0.06 * (x_hi - x_lo);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 19))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(65)
        .build_cartesian_2d(x_lo..x_hi, 0.0..114.0)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("seated (%)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .y_labels(12)
        .y_label_formatter(&|v| {
            if *v <= 100.0 {
                format!("{v:.0}")
            } else {
                String::new()
            }
        })
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(220, 220, 220))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;

    // Scenario markers: dashed vertical lines up to 100 %, labels above in two staggered rows
    // (sorted by position) so close scenarios (5.6 and 6.2 cm) do not overprint each other.
    let mut order: Vec<usize> = (0..markers.len()).collect();
    order.sort_by(|&a, &b| markers[a].1.total_cmp(&markers[b].1));
    let style = (FONT, 13).into_font().color(&MARKER_COLOUR);
    for (rank, &i) in order.iter().enumerate() {
        let (label, m) = (&markers[i].0, markers[i].1);
        let top = if rank % 2 == 0 { 103.0 } else { 108.0 };
        chart
            .draw_series(DashedLineSeries::new(
                vec![(m, 0.0), (m, top)],
                6,
                4,
                MARKER_COLOUR.stroke_width(1),
            ))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (m, top),
                style.pos(Pos::new(HPos::Center, VPos::Bottom)),
            )))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }

    // Both variants at the bin centre, nudged apart so their error bars stay visible; empty
    // bins have no rate and are left out.
    let variants = [
        ("with estimation", WITH_COLOUR, -0.12, true),
        ("without estimation", WITHOUT_COLOUR, 0.12, false),
    ];
    for (name, colour, nudge, with) in variants {
        let pts: Vec<(f64, f64, f64, f64)> = bins
            .iter()
            .filter(|b| b.n > 0)
            .map(|b| {
                let x = (0.5 * (b.lo + b.hi) + nudge * (b.hi - b.lo)) * to_x;
                let (s, ci) = if with {
                    (b.success_with, b.ci_with)
                } else {
                    (b.success_without, b.ci_without)
                };
                (x, 100.0 * s as f64 / b.n as f64, 100.0 * ci.0, 100.0 * ci.1)
            })
            .collect();
        let cap = 0.012 * (x_hi - x_lo);
        chart
            .draw_series(pts.iter().flat_map(|&(x, _, lo, hi)| {
                [
                    PathElement::new(vec![(x, lo), (x, hi)], colour.stroke_width(1)),
                    PathElement::new(vec![(x - cap, lo), (x + cap, lo)], colour.stroke_width(1)),
                    PathElement::new(vec![(x - cap, hi), (x + cap, hi)], colour.stroke_width(1)),
                ]
            }))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(x, y, _, _)| (x, y)),
                colour.stroke_width(2),
            ))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y, _, _)| Circle::new((x, y), 4, colour.filled())),
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label(name)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (24, 0)], colour.stroke_width(2))
                    + Circle::new((12, 0), 4, colour.filled())
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// Success rate of a sweep (issue 7) in two panels: against the initial offset of B (bins in
/// metres, plotted in cm) and against its rotation (bins in degrees), each with and without
/// estimation and Wilson 95 % error bars (`ci_*` of the bins, see [`wilson_interval`]), and the
/// `markers` (e.g. [`dissertation_markers`]) as labelled vertical lines. Bins with `n = 0` are
/// left out. Writes a 1200x550 PNG to `path`.
pub fn success_png(
    path: &Path,
    bins_offset: &[Bin],
    bins_angle: &[Bin],
    markers: &[Marker],
    title: &str,
) -> Result<()> {
    if bins_offset.is_empty() {
        bail!("success plot {}: no offset bins", path.display());
    }
    if bins_angle.is_empty() {
        bail!("success plot {}: no angle bins", path.display());
    }
    for (i, b) in bins_offset.iter().enumerate() {
        check_bin(path, "offset", i, b)?;
    }
    for (i, b) in bins_angle.iter().enumerate() {
        check_bin(path, "angle", i, b)?;
    }
    for (i, m) in markers.iter().enumerate() {
        if !(m.offset_m.is_finite() && m.angle_deg.is_finite()) {
            bail!(
                "success plot {}: marker {i} ({:?}) is not finite",
                path.display(),
                m.label
            );
        }
    }
    let root = BitMapBackend::new(path, SUCCESS_SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let area = root.titled(title, (FONT, 24))?;
    let panels = area.split_evenly((1, 2));
    let m_off: Vec<(String, f64)> = markers
        .iter()
        .map(|m| {
            (
                format!("{} ({:.1} cm)", m.label, m.offset_m * 100.0),
                m.offset_m * 100.0,
            )
        })
        .collect();
    let m_ang: Vec<(String, f64)> = markers
        .iter()
        .map(|m| (format!("{} ({:.1}°)", m.label, m.angle_deg), m.angle_deg))
        .collect();
    success_panel(
        &panels[0],
        bins_offset,
        &m_off,
        "initial offset of B in the table plane (cm)",
        "against offset",
        100.0,
    )?;
    success_panel(
        &panels[1],
        bins_angle,
        &m_ang,
        "initial rotation of B about the table normal (deg)",
        "against rotation",
        1.0,
    )?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests;
