//! Success rate of a sweep against the initial offset and rotation of B (issue 7), with the
//! dissertation's three experiments marked.

use super::{Bin, Marker, XyChart};
use super::{FONT, MARKER_COLOUR, SUCCESS_SIZE, WITHOUT_COLOUR, WITH_COLOUR};
use anyhow::{bail, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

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
    let (x_lo, x_hi) = panel_x_range(bins, markers, to_x);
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
    draw_markers(&mut chart, markers)?;
    draw_rates(&mut chart, bins, to_x, x_hi - x_lo)?;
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

/// The x axis of a panel in plotted units: the bins, the markers and zero, with room on the
/// right for a centred marker label.
fn panel_x_range(bins: &[Bin], markers: &[(String, f64)], to_x: f64) -> (f64, f64) {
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
    (x_lo, x_hi + 0.06 * (x_hi - x_lo))
}

/// Scenario markers: dashed vertical lines up to 100 %, labels above in two staggered rows
/// (sorted by position) so close scenarios (5.6 and 6.2 cm) do not overprint each other.
fn draw_markers<DB: DrawingBackend>(
    chart: &mut XyChart<'_, DB>,
    markers: &[(String, f64)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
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
    Ok(())
}

/// Both variants' success rates at the bin centre, nudged apart so their error bars stay
/// visible, with their legend entries; empty bins have no rate and are left out. `x_span` is
/// the width of the x axis (for the error bars' caps).
fn draw_rates<'a, DB: DrawingBackend + 'a>(
    chart: &mut XyChart<'a, DB>,
    bins: &[Bin],
    to_x: f64,
    x_span: f64,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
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
        let cap = 0.012 * x_span;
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
    Ok(())
}

/// Success rate of a sweep (issue 7) in two panels: against the initial offset of B (bins in
/// metres, plotted in cm) and against its rotation (bins in degrees), each with and without
/// estimation and Wilson 95 % error bars (`ci_*` of the bins, see [`wilson_interval`](super::wilson_interval)), and the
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
    super::font::register()?;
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
