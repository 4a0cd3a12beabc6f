//! Estimated end-effector force against time, the steps marked (Figs. 28-40).

use super::{fit_text, padded, tick_label, ForceSample, StepSpan, XyChart};
use super::{FIG_SIZE, FONT, FORCE_COLOURS, STEP_LINE};
use anyhow::{bail, Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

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
    let good = check_input(path, samples, steps)?;
    let ((t_lo, t_hi), (f_lo, f_hi)) = ranges(&good, steps);

    super::font::register()?;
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
    draw_components(&mut chart, samples)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;
    draw_step_names(&root, &chart, steps, (t_lo, f_hi))?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Whether a sample can be drawn: finite time and components.
fn finite(s: &ForceSample) -> bool {
    s.t.is_finite() && s.f.iter().all(|v| v.is_finite())
}

/// Checks the input and returns the finite samples (at least one).
fn check_input<'s>(
    path: &Path,
    samples: &'s [ForceSample],
    steps: &[StepSpan],
) -> Result<Vec<&'s ForceSample>> {
    if samples.is_empty() {
        bail!("force plot {}: no force samples", path.display());
    }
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
    Ok(good)
}

/// The time axis (covering the samples and the steps) and the force axis (covering the
/// samples and zero, padded by 8 %).
fn ranges(good: &[&ForceSample], steps: &[StepSpan]) -> ((f64, f64), (f64, f64)) {
    let (mut t_lo, mut t_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut f_lo, mut f_hi) = (0.0_f64, 0.0_f64); // keep zero in view
    for s in good {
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
    ((t_lo, t_hi), padded(f_lo, f_hi, 0.08))
}

/// The Fx, Fy, Fz lines, broken at non-finite samples, with their legend entries.
fn draw_components(
    chart: &mut XyChart<'_, BitMapBackend<'_>>,
    samples: &[ForceSample],
) -> Result<()> {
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
    Ok(())
}

/// Step names above the plot, centred on their span, alternating between two rows so that
/// neighbours do not collide; a name longer than twice its span is shortened. `top_left` is
/// the chart's (t_lo, f_hi) corner.
fn draw_step_names(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    chart: &XyChart<'_, BitMapBackend<'_>>,
    steps: &[StepSpan],
    top_left: (f64, f64),
) -> Result<()> {
    let f_hi = top_left.1;
    let style: TextStyle<'_> = (FONT, 14).into_font().color(&BLACK);
    let (_, y_top) = chart.backend_coord(&top_left);
    for (i, s) in steps.iter().enumerate() {
        let (x0, _) = chart.backend_coord(&(s.t0, f_hi));
        let (x1, _) = chart.backend_coord(&(s.t1, f_hi));
        let width = (x1 - x0).max(1) as u32;
        let text = fit_text(root, &s.name, &style, 2 * width);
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
    Ok(())
}
