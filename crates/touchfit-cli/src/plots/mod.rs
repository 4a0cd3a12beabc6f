//! PNG figures for run and sweep reports: estimated force against time (Figs. 28-40), part B
//! from above (Fig. 41), and success rate against initial pose error (issue 7).
//!
//! Plain data in, PNG out: nothing here knows about the executor. Every function checks its
//! input first and returns an error naming the offending item (empty input, NaN in a polygon,
//! a bin with more successes than trials) instead of panicking or drawing nonsense; NaN force
//! samples are the exception, they are skipped (the line is broken there) because a log may
//! legitimately hold a few samples where the force estimate was undefined.
//!
//! One file per figure ([`forces`], [`topview`], [`success`]); [`footprint`] projects part B
//! for the top view; [`stats`] holds the Wilson interval the sweep computes its bins' error
//! bars with (statistics, not drawing: it is here only until it moves to the experiment
//! crate). This file holds what the figures share: the palette, the font (embedded, [`font`]) and sizes, the plain
//! data types the callers fill in, and the axis and text helpers.

mod font;
mod footprint;
mod forces;
mod success;
mod topview;

pub use footprint::footprint;
pub use forces::forces_png;
pub use success::{dissertation_markers, success_png};
pub use topview::topview_png;
pub use touchfit_lab::stats::wilson_interval;
pub use touchfit_lab::sweep::Bin;
pub use touchfit_lab::{ForceSample, StepSpan};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A chart with f64 axes both ways, as every figure here draws.
type XyChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Font family for all text: the name the embedded DejaVu Sans is registered under
/// ([`font::register`]).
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

#[cfg(test)]
mod tests;
