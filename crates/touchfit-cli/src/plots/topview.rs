//! Part B from above: nominal, true and estimated outlines and the contact points (Fig. 41).

use super::{fit_text, padded, tick_label, Outline, OutlineStyle, XyChart};
use super::{
    CONTACT_COLOUR, ESTIMATE_COLOURS, FIG_SIZE, FONT, NOMINAL_COLOUR, OTHER_COLOURS, TRUE_COLOUR,
};
use anyhow::{bail, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A legend entry of the top view: label, line style, dashed or not.
type LegendEntry = (String, ShapeStyle, bool);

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
    let (x_lo, x_hi, y_lo, y_hi) = checked_bounds(path, outlines, contact_points)?;
    let (x_lo, x_hi) = padded(x_lo, x_hi, 0.06);
    let (y_lo, y_hi) = padded(y_lo, y_hi, 0.06);

    super::font::register()?;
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

    let legend = draw_outlines(&mut chart, outlines)?;
    chart.draw_series(
        contact_points
            .iter()
            .map(|p| Circle::new((p[0], p[1]), 3, CONTACT_COLOUR.filled())),
    )?;
    let top_right = chart.backend_coord(&(xc + hx, yc + hy));
    draw_legend(&root, top_right, &legend, !contact_points.is_empty())?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Checks the outlines (at least one, each with three or more finite vertices) and the
/// contact points (finite), and returns the box (x_lo, x_hi, y_lo, y_hi) around them all.
fn checked_bounds(
    path: &Path,
    outlines: &[Outline],
    contact_points: &[[f64; 2]],
) -> Result<(f64, f64, f64, f64)> {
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
    Ok((x_lo, x_hi, y_lo, y_hi))
}

/// Draws every outline closed, in its style, and returns their legend entries in order.
fn draw_outlines(
    chart: &mut XyChart<'_, BitMapBackend<'_>>,
    outlines: &[Outline],
) -> Result<Vec<LegendEntry>> {
    let mut legend: Vec<LegendEntry> = Vec::new();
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
    Ok(legend)
}

/// The legend, drawn by hand to the right of the plot (whose top-right corner in pixels is
/// `top_right`): plotters clips series labels to the plotting area, and inside it they would
/// hide outlines. A last entry for the contact points when there are any.
fn draw_legend(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    top_right: (i32, i32),
    legend: &[LegendEntry],
    contacts: bool,
) -> Result<()> {
    let (x_plot_right, y_plot_top) = top_right;
    let text_style: TextStyle<'_> = (FONT, 15).into_font().color(&BLACK);
    let x0 = x_plot_right + 20;
    let mut y = y_plot_top + 10;
    for (label, style, dashed) in legend {
        if *dashed {
            for k in 0..2 {
                let a = x0 + 14 * k;
                root.draw(&PathElement::new(vec![(a, y), (a + 9, y)], *style))?;
            }
        } else {
            root.draw(&PathElement::new(vec![(x0, y), (x0 + 24, y)], *style))?;
        }
        let text = fit_text(
            root,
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
    if contacts {
        root.draw(&Circle::new((x0 + 12, y), 3, CONTACT_COLOUR.filled()))?;
        root.draw(&Text::new(
            "contact points",
            (x0 + 32, y),
            text_style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}
