//! Charts of the genset's torsional and misfire analyses (PNG): x-y charts with lines and
//! point marks on a linear or logarithmic y axis (mode shapes, Campbell diagram, forced
//! response), and phase-angle diagrams (seed 001 Figs 4.26-4.28: the cylinders' marks on a
//! circle and the measured order vector). [`crate::chart`]'s line plots have neither point-only
//! series nor log axes, hence these. Text uses the bundled DejaVu Sans
//! (`mbd-plot/assets/DejaVuSans-LICENSE.txt`), registered under its own family name.

use anyhow::{Context, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FAMILY: &str = "genset-sans";

fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "the bundled DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A 2-px line through the points.
    Line,
    /// A 1-px line.
    Thin,
    /// Filled circles, no line.
    Points,
    /// A line with a filled circle at every point.
    LinePoints,
}

/// One series of an [`xy_chart`].
pub struct XySeries {
    /// Legend label (empty: not in the legend).
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Look.
    pub mark: Mark,
    /// Colour index into the palette.
    pub colour: usize,
}

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The palette colour `k` (wrapping).
pub fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

fn bounds(series: &[XySeries], log_y: bool) -> anyhow::Result<((f64, f64), (f64, f64))> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in series.iter().flat_map(|s| s.points.iter()) {
        if x.is_finite() && y.is_finite() && (!log_y || y > 0.0) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 > x1 {
        bail!("no finite point to plot");
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if log_y {
        y0 = y0.max(y1 * 1e-6);
        Ok(((x0, x1), (y0 / 1.5, y1 * 1.5)))
    } else {
        let pad = if y1 > y0 { 0.05 * (y1 - y0) } else { 1.0 };
        Ok(((x0, x1), (y0 - pad, y1 + pad)))
    }
}

macro_rules! draw_xy {
    ($root:expr, $title:expr, $xl:expr, $yl:expr, $series:expr, $xr:expr, $yr:expr, $log:expr, $pos:expr) => {{
        let mut chart = ChartBuilder::on($root)
            .caption($title, (FAMILY, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d($xr, $yr)?;
        chart
            .configure_mesh()
            .x_desc($xl)
            .y_desc($yl)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .draw()?;
        let mut labelled = false;
        for s in $series {
            let c = colour(s.colour);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| x.is_finite() && y.is_finite() && (!$log || y > 0.0))
                .collect();
            let width = if s.mark == Mark::Thin { 1 } else { 2 };
            let drawn = match s.mark {
                Mark::Points => {
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?
                }
                Mark::Line | Mark::Thin => {
                    chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(width)))?
                }
                Mark::LinePoints => {
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
                    chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(width)))?
                }
            };
            if !s.label.is_empty() {
                labelled = true;
                drawn.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .position($pos)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FAMILY, 13))
                .draw()?;
        }
    }};
}

/// Where the legend of an [`xy_chart`] goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// Upper left corner.
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower right corner.
    LowerRight,
}

/// An x-y chart into the PNG `path` (1100 × 650 px), y linear or logarithmic, the legend at
/// its upper right; points that are not finite (or not positive on a log axis) are skipped.
pub fn xy_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[XySeries],
    log_y: bool,
) -> anyhow::Result<()> {
    xy_chart_with(
        path,
        title,
        x_label,
        y_label,
        series,
        log_y,
        Legend::UpperRight,
    )
}

/// [`xy_chart`] with the legend at `legend`.
pub fn xy_chart_with(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[XySeries],
    log_y: bool,
    legend: Legend,
) -> anyhow::Result<()> {
    let pos = match legend {
        Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
        Legend::UpperRight => SeriesLabelPosition::UpperRight,
        Legend::LowerRight => SeriesLabelPosition::LowerRight,
    };
    ensure_font()?;
    let ((x0, x1), (y0, y1)) = bounds(series, log_y).with_context(|| title.to_string())?;
    let root = BitMapBackend::new(path, (1100, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    if log_y {
        draw_xy!(
            &root,
            title,
            x_label,
            y_label,
            series,
            x0..x1,
            (y0..y1).log_scale(),
            true,
            pos
        );
    } else {
        draw_xy!(
            &root,
            title,
            x_label,
            y_label,
            series,
            x0..x1,
            y0..y1,
            false,
            pos
        );
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// One labelled direction on a [`phase_diagram`]: an angle measured from the vertical
/// (cosine) axis towards the horizontal (sine) axis, rad.
pub struct PhaseMark {
    /// Label next to the mark.
    pub label: String,
    /// Angle, rad.
    pub angle: f64,
    /// Colour index.
    pub colour: usize,
}

/// A phase-angle diagram (seed 001 Fig 4.28): the cosine term up, the sine term to the right
/// (a phasor `c = a e^(iψ)` is drawn at `(a sin ψ, a cos ψ)`), the marks on the unit circle and
/// the arrows from the origin (`(label, x, y, colour)`, lengths relative to 1), into `root`.
fn draw_phase<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    marks: &[PhaseMark],
    arrows: &[(String, f64, f64, usize)],
    note: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(-1.35..1.35, -1.35..1.35)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("sine term")
        .y_desc("cosine term")
        .label_style((FAMILY, 12))
        .draw()?;
    let circle: Vec<(f64, f64)> = (0..=180)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * f64::from(k) / 180.0;
            (a.sin(), a.cos())
        })
        .collect();
    chart.draw_series(LineSeries::new(circle, BLACK.mix(0.4)))?;
    chart.draw_series(LineSeries::new(
        vec![(-1.3, 0.0), (1.3, 0.0)],
        BLACK.mix(0.3),
    ))?;
    chart.draw_series(LineSeries::new(
        vec![(0.0, -1.3), (0.0, 1.3)],
        BLACK.mix(0.3),
    ))?;
    for m in marks {
        let (x, y) = (m.angle.sin(), m.angle.cos());
        let c = colour(m.colour);
        chart.draw_series(std::iter::once(Circle::new((x, y), 6, c.filled())))?;
        chart.draw_series(std::iter::once(Text::new(
            m.label.clone(),
            (1.15 * x - 0.08, 1.15 * y + 0.04),
            (FAMILY, 15).into_font().color(&c),
        )))?;
    }
    for (label, x, y, k) in arrows {
        let c = colour(*k);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (*x, *y)],
            c.stroke_width(3),
        )))?;
        chart
            .draw_series(std::iter::once(Circle::new((*x, *y), 4, c.filled())))?
            .label(label.clone())
            .legend(move |(px, py)| {
                PathElement::new(vec![(px, py), (px + 20, py)], c.stroke_width(3))
            });
    }
    if !arrows.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 12))
            .draw()?;
    }
    if !note.is_empty() {
        root.draw(&Text::new(note.to_string(), (15, 35), (FAMILY, 13)))?;
    }
    Ok(())
}

/// One panel of [`phase_diagrams`].
pub struct PhasePanel {
    /// Panel title.
    pub title: String,
    /// Cylinder marks.
    pub marks: Vec<PhaseMark>,
    /// Arrows `(label, x, y, colour)`.
    pub arrows: Vec<(String, f64, f64, usize)>,
    /// A line of text at the top left.
    pub note: String,
}

/// Phase-angle diagrams side by side into the PNG `path` (each panel 520 × 560 px).
pub fn phase_diagrams(path: &Path, panels: &[PhasePanel]) -> anyhow::Result<()> {
    ensure_font()?;
    if panels.is_empty() {
        bail!("no phase diagram to draw");
    }
    let root = BitMapBackend::new(path, (520 * panels.len() as u32, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, panels.len()));
    for (a, p) in areas.iter().zip(panels) {
        draw_phase(a, &p.title, &p.marks, &p.arrows, &p.note)?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
