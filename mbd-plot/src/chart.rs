//! Line plots of result channels and stem/bar plots of order or frequency spectra, as PNG or
//! SVG.
//!
//! The file type follows the extension of the path: `.png` gives a bitmap (plotters'
//! bitmap backend, encoded by the `image` crate), `.svg` a vector file. Any other extension
//! is refused, so a misspelt path fails loudly instead of writing a file no viewer opens.
//! Text is laid out with the DejaVu Sans font bundled in `mbd-plot/assets` (Bitstream Vera
//! licence, `mbd-plot/assets/DejaVuSans-LICENSE.txt`) and registered with plotters under the
//! family name `"sans-serif"` on first use, so no system font, fontconfig or FreeType is
//! needed. SVG files name the family `sans-serif` and leave the glyphs to the viewer.

use anyhow::{Context, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans 2.37, unmodified (see `mbd-plot/assets/DejaVuSans-LICENSE.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Font family under which the bundled font is registered and by which the plots ask for it.
const FAMILY: &str = "sans-serif";

/// Size of every plot, pixels (PNG) or SVG user units.
const SIZE: (u32, u32) = (1000, 560);

/// One curve: a label and its points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
}

/// Image formats the plots can be written in, chosen by the path's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// Portable Network Graphics bitmap (`.png`), `SIZE` pixels.
    Png,
    /// Scalable Vector Graphics (`.svg`).
    Svg,
}

impl ImageFormat {
    /// The format of `path` from its extension (case-insensitive), or an error naming the path.
    pub fn of(path: &Path) -> anyhow::Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            _ => bail!(
                "cannot tell the image format of {}: use a .png or .svg extension",
                path.display()
            ),
        }
    }
}

/// How the values of a spectrum are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BarStyle {
    /// A vertical line from the axis floor to the value, with a dot on top.
    Stem,
    /// A filled bar of the given width, in x-axis units (e.g. 0.3 orders).
    Bar {
        /// Bar width, x-axis units.
        width: f64,
    },
}

/// Options of [`spectrum_plot_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumOptions {
    /// Logarithmic y axis. Values that are not positive, or below `log_floor_ratio` times the
    /// largest value, are drawn down to the floor only (they are not shown as bars).
    pub log_y: bool,
    /// Lowest value shown on a logarithmic axis, as a fraction of the largest value.
    pub log_floor_ratio: f64,
    /// Stems or bars.
    pub style: BarStyle,
}

impl Default for SpectrumOptions {
    /// Linear axis, stems, and (if switched to log) six decades below the peak.
    fn default() -> Self {
        Self {
            log_y: false,
            log_floor_ratio: 1e-6,
            style: BarStyle::Stem,
        }
    }
}

/// Register the bundled font with plotters once per process; later calls return the first
/// outcome.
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

/// Open the backend that `path`'s extension asks for and hand its drawing area to `draw`.
macro_rules! with_backend {
    ($path:expr, |$root:ident| $body:expr) => {{
        let path: &Path = $path;
        ensure_font()?;
        match ImageFormat::of(path)? {
            ImageFormat::Png => {
                let $root = BitMapBackend::new(path, SIZE).into_drawing_area();
                $body?;
                $root
                    .present()
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            ImageFormat::Svg => {
                let $root = SVGBackend::new(path, SIZE).into_drawing_area();
                $body?;
                $root
                    .present()
                    .with_context(|| format!("writing {}", path.display()))?;
            }
        }
        Ok(())
    }};
}

/// Colour-blind-safe qualitative palette (Okabe & Ito, *Color Universal Design*, 2008): blue,
/// vermillion, bluish green, reddish purple, orange, sky blue, black. Series `k` takes colour
/// `k mod 7`; with the line styles cycling every three, no two of the first 21 series look
/// alike.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// Light and bold grid lines: faint, so that 1-px data lines stand out.
const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);

/// Peak-to-peak below which a channel is round-off, as a fraction of the magnitude of the
/// coordinates it was computed from ([`is_round_off`]). A difference of two `f64` positions of
/// magnitude `L` carries a round-off of about `ε L = 2.2e-16 L` per operation; even summed
/// over 10⁶ integration steps that is `2.2e-10 L`, below this threshold, while the smallest
/// motion worth plotting on an engine (0.1 µm on a 0.1 m flywheel, `1e-6 L`) is three decades
/// above it.
pub const ROUND_OFF_RATIO: f64 = 1e-9;

/// Whether the finite values of `series` span (peak to peak) no more than
/// [`ROUND_OFF_RATIO`] times `scale`, the magnitude of the coordinates they were computed
/// from, in the same unit (e.g. a probe's distance from the origin for a displacement taken as
/// the difference of two positions). Such a channel is round-off, not motion: a rigid
/// crankshaft's "nodding" is `1e-13` mm. Also true when no value is finite.
pub fn is_round_off(series: &[f64], scale: f64) -> bool {
    let (lo, hi) = series
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    lo > hi || hi - lo <= ROUND_OFF_RATIO * scale.abs()
}

/// Min/max decimation for drawing `points` (sorted by `x`) across `columns` pixel columns
/// spanning the x range `x`: in each column it keeps the first point, the lowest, the highest
/// and the last, in their original order, so the drawn line reaches every extreme of the
/// record and joins the columns as the full record would; at most `4 columns` points. A record
/// with no more than `4 columns` points, `columns = 0`, or x values that decrease anywhere is
/// returned unchanged.
pub fn decimate_min_max(points: &[(f64, f64)], x: Range<f64>, columns: usize) -> Vec<(f64, f64)> {
    let sorted = points.windows(2).all(|w| w[0].0 <= w[1].0);
    let span = x.end - x.start;
    if points.len() <= 4 * columns || columns == 0 || !sorted || span.is_nan() || span <= 0.0 {
        return points.to_vec();
    }
    let column = |px: f64| {
        (((px - x.start) / span * columns as f64).floor().max(0.0) as usize).min(columns - 1)
    };
    let mut out = Vec::with_capacity(4 * columns);
    let mut k = 0;
    while k < points.len() {
        let c = column(points[k].0);
        let first = k;
        let (mut low, mut high) = (k, k);
        while k < points.len() && column(points[k].0) == c {
            if points[k].1 < points[low].1 {
                low = k;
            }
            if points[k].1 > points[high].1 {
                high = k;
            }
            k += 1;
        }
        let mut keep = [first, low, high, k - 1];
        keep.sort_unstable();
        let mut last = None;
        for i in keep {
            if last != Some(i) {
                out.push(points[i]);
                last = Some(i);
            }
        }
    }
    out
}

/// How a series' line is drawn (always 1 px wide: a wider line is a polygon per segment on
/// the bitmap backend, which leaves hollow outlines and fragments on dense records).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// Continuous line.
    #[default]
    Solid,
    /// 8-px dashes, 5-px gaps.
    Dashed,
    /// 2-px dots, 3-px gaps.
    Dotted,
}

/// The look of one series: its line and whether each point gets a marker (for records of a
/// few points, such as a sweep). The colour follows the series' index ([`PALETTE`] order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SeriesStyle {
    /// Line style.
    pub line: LineStyle,
    /// A filled circle (3 px radius) at every point.
    pub markers: bool,
}

impl SeriesStyle {
    /// The style a series without a given one gets: solid, dashed, dotted by index, no markers.
    pub fn automatic(index: usize) -> Self {
        let line = [LineStyle::Solid, LineStyle::Dashed, LineStyle::Dotted][index % 3];
        Self {
            line,
            markers: false,
        }
    }

    /// A solid line with a marker at each point.
    pub fn markers() -> Self {
        Self {
            line: LineStyle::Solid,
            markers: true,
        }
    }

    /// A line of style `line`, no markers.
    pub fn line(line: LineStyle) -> Self {
        Self {
            line,
            markers: false,
        }
    }
}

/// A second y axis on the right, the left axis' values times `factor` (e.g. rpm on the left,
/// deg/s = 6 × rpm on the right).
#[derive(Debug, Clone, PartialEq)]
pub struct SecondaryAxis {
    /// Axis description, with the unit.
    pub label: String,
    /// Right-axis value per left-axis value (> 0).
    pub factor: f64,
}

/// Options of [`line_plot_with`] and of each [`Panel`]; build with the methods, e.g.
/// `LineOptions::default().style(0, SeriesStyle::markers()).note("...")`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineOptions {
    /// Style of series `k` at index `k`; series beyond the list get
    /// [`SeriesStyle::automatic`].
    pub styles: Vec<SeriesStyle>,
    /// A second y axis on the right.
    pub secondary_y: Option<SecondaryAxis>,
    /// Lines of text shown under the legend, outside the data (wrapped to the legend's width).
    pub notes: Vec<String>,
}

impl LineOptions {
    /// Give series `index` the style `style` (the ones before it keep theirs or get automatic
    /// ones).
    pub fn style(mut self, index: usize, style: SeriesStyle) -> Self {
        while self.styles.len() <= index {
            let k = self.styles.len();
            self.styles.push(SeriesStyle::automatic(k));
        }
        self.styles[index] = style;
        self
    }

    /// Add a right y axis: the left values times `factor` (> 0), described by `label`.
    pub fn secondary_y(mut self, label: &str, factor: f64) -> Self {
        self.secondary_y = Some(SecondaryAxis {
            label: label.into(),
            factor,
        });
        self
    }

    /// Add a line of text under the legend.
    pub fn note(mut self, text: &str) -> Self {
        self.notes.push(text.into());
        self
    }

    fn style_of(&self, index: usize) -> SeriesStyle {
        self.styles
            .get(index)
            .copied()
            .unwrap_or_else(|| SeriesStyle::automatic(index))
    }
}

/// One of the stacked panels of a [`panel_plot`]: its own y axis and series, the x axis
/// shared with the others.
#[derive(Clone)]
pub struct Panel<'a> {
    /// y-axis description, with the unit.
    pub y_label: &'a str,
    /// The curves.
    pub series: &'a [Series<'a>],
    /// Styles, right axis, notes.
    pub options: LineOptions,
    /// Share of the height (relative to the other panels' weights; 1 by default).
    pub weight: f64,
}

impl<'a> Panel<'a> {
    /// A panel of weight 1 with automatic styles.
    pub fn new(y_label: &'a str, series: &'a [Series<'a>]) -> Self {
        Self {
            y_label,
            series,
            options: LineOptions::default(),
            weight: 1.0,
        }
    }

    /// The same panel with `options`.
    pub fn options(mut self, options: LineOptions) -> Self {
        self.options = options;
        self
    }

    /// The same panel with height share `weight` (> 0).
    pub fn weight(mut self, weight: f64) -> Self {
        self.weight = weight;
        self
    }
}

/// Plot `series` against a common x axis into a PNG or SVG file at `path` (the format follows
/// the extension, see the module docs), with automatic styles ([`line_plot_with`]).
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> anyhow::Result<()> {
    line_plot_with(
        path,
        title,
        x_label,
        y_label,
        series,
        &LineOptions::default(),
    )
}

/// [`line_plot`] with the styles, right axis and notes of `options`: a single-panel
/// [`panel_plot`].
pub fn line_plot_with(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    options: &LineOptions,
) -> anyhow::Result<()> {
    panel_plot(
        path,
        title,
        x_label,
        &[Panel::new(y_label, series).options(options.clone())],
    )
}

/// Stacked line plots sharing one x axis (e.g. two speeds above and their difference below),
/// into a PNG or SVG file at `path`. Each series is drawn as a 1-px line in its own colour and
/// style ([`SeriesStyle`]), min/max-decimated to the plot's pixel columns
/// ([`decimate_min_max`]), the first series on top; the legend and the notes sit in a strip to
/// the right of the data, beside their panel. Non-finite points are skipped; an error is
/// returned when a panel has no finite point, a weight is not positive or a right axis'
/// factor is not positive.
pub fn panel_plot(path: &Path, title: &str, x_label: &str, panels: &[Panel]) -> anyhow::Result<()> {
    if panels.is_empty() {
        bail!("line plot {title:?}: no panel to plot");
    }
    let (mut x0, mut x1) = (f64::MAX, f64::MIN);
    let mut y = Vec::with_capacity(panels.len());
    for p in panels {
        if !(p.weight > 0.0 && p.weight.is_finite()) {
            bail!(
                "line plot {title:?}, panel {:?}: weight {} is not positive",
                p.y_label,
                p.weight
            );
        }
        if let Some(sec) = &p.options.secondary_y
            && !(sec.factor > 0.0 && sec.factor.is_finite())
        {
            bail!(
                "line plot {title:?}, panel {:?}: right-axis factor {} is not positive",
                p.y_label,
                sec.factor
            );
        }
        let (mut y0, mut y1) = (f64::MAX, f64::MIN);
        for &(px, py) in p.series.iter().flat_map(|s| s.points.iter()) {
            if px.is_finite() && py.is_finite() {
                x0 = x0.min(px);
                x1 = x1.max(px);
                y0 = y0.min(py);
                y1 = y1.max(py);
            }
        }
        if y0 > y1 {
            bail!(
                "line plot {title:?}, panel {:?}: no finite point to plot",
                p.y_label
            );
        }
        // 5 % of the span; a constant (to 1e-12 of its size) gets ±5 % of its value, or ±1
        // if it is 0, so that it is drawn as a line in the middle.
        let size = y1.abs().max(y0.abs());
        let pad = if y1 - y0 > 1e-12 * size {
            0.05 * (y1 - y0)
        } else if size > 0.0 {
            0.05 * size
        } else {
            1.0
        };
        y.push((y0 - pad)..(y1 + pad));
    }
    if x0 >= x1 {
        x1 = x0 + 1.0;
    }
    with_backend!(path, |root| draw_panels(
        &root,
        title,
        x_label,
        panels,
        &y,
        x0..x1
    ))
}

/// A plot with no data: the title and `lines` of text in the middle (e.g. "rigid crankshaft:
/// no nodding" where a channel [`is_round_off`]), PNG or SVG by the extension of `path`.
pub fn note_plot(path: &Path, title: &str, lines: &[&str]) -> anyhow::Result<()> {
    with_backend!(path, |root| draw_note(&root, title, lines))
}

fn draw_note<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    lines: &[&str],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let body = root.titled(title, (FAMILY, 22))?;
    let (w, h) = body.dim_in_pixel();
    let font: TextStyle = (FAMILY, 18).into();
    let y0 = h as i32 / 2 - 14 * lines.len() as i32;
    for (k, line) in lines.iter().enumerate() {
        let (tw, _) = body.estimate_text_size(line, &font)?;
        body.draw(&Text::new(
            line.to_string(),
            ((w as i32 - tw as i32) / 2, y0 + 28 * k as i32),
            font.clone(),
        ))?;
    }
    Ok(())
}

/// The labels of a linear axis over `range`: as many decimals as a tenth of the span needs
/// (so neighbouring ticks never print alike), trailing zeros dropped; exponent form when the
/// values reach 10⁵ or stay below 10⁻³.
fn linear_tick_formatter(range: &Range<f64>) -> impl Fn(&f64) -> String + use<> {
    let step = ((range.end - range.start).abs() / 10.0).max(1e-300);
    let big = range.start.abs().max(range.end.abs());
    let exponent = !(1e-3..1e5).contains(&big);
    let decimals = (-step.log10()).ceil().clamp(0.0, 12.0) as usize;
    let significant = ((big / step).log10().ceil() as usize + 1).clamp(1, 9);
    move |v: &f64| {
        let v = *v;
        if v == 0.0 || v.abs() < 1e-6 * step {
            return "0".into();
        }
        if exponent {
            let s = format!("{:.*e}", significant - 1, v);
            let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{e}")
        } else {
            let s = format!("{v:.decimals$}");
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            }
        }
    }
}

/// Width of the y label area: the widest tick label of `range` plus room for the rotated
/// axis description, pixels.
fn y_label_area<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labels: &dyn Fn(&f64) -> String,
    range: &Range<f64>,
) -> anyhow::Result<u32>
where
    DB::ErrorType: 'static,
{
    let font: TextStyle = (FAMILY, 14).into();
    let mut widest = 0;
    for k in 0..=10 {
        let v = range.start + (range.end - range.start) * k as f64 / 10.0;
        widest = widest.max(area.estimate_text_size(&labels(&v), &font)?.0);
    }
    Ok(widest + 40)
}

/// Greedy word wrap of `text` into lines no wider than `width` pixels in `font`.
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle,
    width: u32,
) -> anyhow::Result<Vec<String>>
where
    DB::ErrorType: 'static,
{
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && area.estimate_text_size(&candidate, font)?.0 > width {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    Ok(lines)
}

/// Draw a line of `style` through backend points on `area` (1 px).
fn styled_path<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    points: Vec<(i32, i32)>,
    line: LineStyle,
    color: RGBColor,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let style = color.stroke_width(1);
    match line {
        LineStyle::Solid => area.draw(&PathElement::new(points, style))?,
        LineStyle::Dashed => area.draw(&DashedPathElement::new(points, 8, 5, style))?,
        LineStyle::Dotted => area.draw(&DashedPathElement::new(points, 2, 3, style))?,
    }
    Ok(())
}

type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draw `panel`'s series on `chart`, the first on top.
fn draw_panel_series<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    panel: &Panel,
    x: &Range<f64>,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
    for (k, s) in panel.series.iter().enumerate().rev() {
        let color = PALETTE[k % PALETTE.len()];
        let style = panel.options.style_of(k);
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let drawn = decimate_min_max(&points, x.clone(), columns);
        let line = color.stroke_width(1);
        match style.line {
            LineStyle::Solid => {
                chart.draw_series(LineSeries::new(drawn, line))?;
            }
            LineStyle::Dashed => {
                chart.draw_series(DashedLineSeries::new(drawn, 8, 5, line))?;
            }
            LineStyle::Dotted => {
                chart.draw_series(DashedLineSeries::new(drawn, 2, 3, line))?;
            }
        }
        if style.markers {
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
        }
    }
    Ok(())
}

/// Lay out and draw the panels of [`panel_plot`]; `y[i]` is panel `i`'s y range.
fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    panels: &[Panel],
    y: &[Range<f64>],
    x: Range<f64>,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let body = root.titled(title, (FAMILY, 22))?.margin(8, 0, 0, 0);
    let (width, height) = body.dim_in_pixel();
    let font: TextStyle = (FAMILY, 14).into();
    // The legend strip: as wide as the longest label (plus the 30-px line sample), within
    // 16-34 % of the width; notes wrap to it.
    let mut widest = 0;
    for s in panels.iter().flat_map(|p| p.series.iter()) {
        widest = widest.max(body.estimate_text_size(s.label, &font)?.0);
    }
    let has_notes = panels.iter().any(|p| !p.options.notes.is_empty());
    let legend_width = (widest + 55)
        .max(if has_notes { 260 } else { 0 })
        .clamp(width * 16 / 100, width * 34 / 100);
    let (plots, legend) = body.split_horizontally(width - legend_width);
    let total: f64 = panels.iter().map(|p| p.weight).sum();
    let mut tops = vec![0];
    let mut acc = 0.0;
    for p in &panels[..panels.len() - 1] {
        acc += p.weight;
        tops.push((f64::from(height) * acc / total).round() as i32);
    }
    let areas = plots.split_by_breakpoints([] as [i32; 0], &tops[1..]);
    let x_labels = linear_tick_formatter(&x);
    // One left and one right label width for all panels, so that their x axes line up.
    let secondary: Vec<_> = panels
        .iter()
        .zip(y)
        .map(|(p, y)| {
            p.options
                .secondary_y
                .as_ref()
                .map(|sec| (sec, (y.start * sec.factor)..(y.end * sec.factor)))
        })
        .collect();
    let (mut left, mut right) = (0, 0);
    for (y, sec) in y.iter().zip(&secondary) {
        left = left.max(y_label_area(&plots, &linear_tick_formatter(y), y)?);
        if let Some((_, range)) = sec {
            right = right.max(y_label_area(&plots, &linear_tick_formatter(range), range)?);
        }
    }
    for (i, (panel, area)) in panels.iter().zip(&areas).enumerate() {
        let bottom = i + 1 == panels.len();
        let y_labels = linear_tick_formatter(&y[i]);
        let secondary = secondary[i].clone();
        let mut builder = ChartBuilder::on(area);
        builder
            .margin_top(6)
            .margin_left(6)
            .margin_bottom(if bottom { 6 } else { 2 })
            .x_label_area_size(if bottom { 48 } else { 26 })
            .y_label_area_size(left);
        // A panel without a right axis of its own keeps the same width free (a right label
        // area would repeat the left labels there).
        match (&secondary, right) {
            (_, 0) => builder.margin_right(28),
            (Some(_), _) => builder.margin_right(4).right_y_label_area_size(right),
            (None, _) => builder.margin_right(4 + right),
        };
        let mut chart = builder.build_cartesian_2d(x.clone(), y[i].clone())?;
        // About one y label per 40 px of height, 3 to 10.
        let n_y = (area.dim_in_pixel().1 / 40).clamp(3, 10) as usize;
        let mesh = |chart: &mut Chart2d<'_, DB>| -> anyhow::Result<()> {
            chart
                .configure_mesh()
                .light_line_style(GRID_LIGHT.stroke_width(1))
                .bold_line_style(GRID_BOLD.stroke_width(1))
                .label_style((FAMILY, 14))
                .x_label_formatter(&x_labels)
                .y_label_formatter(&y_labels)
                .y_labels(n_y)
                .x_desc(if bottom { x_label } else { "" })
                .y_desc(panel.y_label)
                .axis_desc_style((FAMILY, 15))
                .draw()?;
            Ok(())
        };
        if let Some((sec, range)) = secondary {
            let right = linear_tick_formatter(&range);
            // The right label area passes to the secondary axis here, so the primary mesh
            // (drawn after) labels the left axis only.
            let mut dual = chart.set_secondary_coord(x.clone(), range);
            mesh(&mut dual)?;
            dual.configure_secondary_axes()
                .label_style((FAMILY, 14))
                .y_label_formatter(&right)
                .y_labels(n_y)
                .y_desc(sec.label.as_str())
                .axis_desc_style((FAMILY, 15))
                .draw()?;
            draw_panel_series(&mut dual, panel, &x)?;
        } else {
            mesh(&mut chart)?;
            draw_panel_series(&mut chart, panel, &x)?;
        }
        // The legend beside the panel, then its notes.
        let mut row = tops[i] + 14;
        for (k, s) in panel.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let style = panel.options.style_of(k);
            styled_path(&legend, vec![(6, row), (36, row)], style.line, color)?;
            if style.markers {
                legend.draw(&Circle::new((21, row), 3, color.filled()))?;
            }
            legend.draw(&Text::new(s.label.to_string(), (42, row - 8), font.clone()))?;
            row += 20;
        }
        let note_font = (FAMILY, 13).into_font().color(&RGBColor(60, 60, 60));
        for note in &panel.options.notes {
            row += 6;
            for line in wrap(&legend, note, &note_font, legend_width - 12)? {
                legend.draw(&Text::new(line, (6, row - 8), note_font.clone()))?;
                row += 17;
            }
        }
    }
    Ok(())
}

/// Plot a spectrum, `bars` = `(x, value)` pairs such as (order, amplitude) or (frequency in Hz,
/// amplitude), as stems on a linear y axis, with a vertical line and a label at each of
/// `markers` = `(x, label)` (e.g. `(262.0, "whoop 262 Hz")`). PNG or SVG by the extension
/// of `path`. See [`spectrum_plot_with`] for bars and a logarithmic axis.
pub fn spectrum_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    bars: &[(f64, f64)],
    markers: &[(f64, &str)],
) -> anyhow::Result<()> {
    spectrum_plot_with(
        path,
        title,
        x_label,
        y_label,
        bars,
        markers,
        &SpectrumOptions::default(),
    )
}

/// [`spectrum_plot`] with a choice of stems or bars and of a linear or logarithmic y axis.
/// The x axis spans the bars and the markers with a margin; the linear y axis starts at 0
/// (or at the most negative value); the logarithmic one spans whole decades from
/// `log_floor_ratio` times the peak (or the smallest positive value, if larger) to the peak.
/// Errors on no bars, non-finite values, or (log axis) no positive value.
pub fn spectrum_plot_with(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    bars: &[(f64, f64)],
    markers: &[(f64, &str)],
    options: &SpectrumOptions,
) -> anyhow::Result<()> {
    if bars.is_empty() {
        bail!("spectrum plot {title:?}: no values to plot");
    }
    if let Some((x, y)) = bars
        .iter()
        .copied()
        .chain(markers.iter().map(|&(x, _)| (x, 0.0)))
        .find(|(x, y)| !x.is_finite() || !y.is_finite())
    {
        bail!("spectrum plot {title:?}: non-finite point ({x}, {y})");
    }
    let xs = bars.iter().map(|b| b.0).chain(markers.iter().map(|m| m.0));
    let (x0, x1) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let half_width = match options.style {
        BarStyle::Stem => 0.0,
        BarStyle::Bar { width } => 0.5 * width.abs(),
    };
    let pad = (0.03 * (x1 - x0))
        .max(half_width)
        .max(1e-9 * x1.abs().max(1.0));
    let x = (x0 - pad).min(if x0 >= 0.0 { 0.0 } else { f64::MAX })..(x1 + pad);
    let y_max = bars.iter().map(|b| b.1).fold(f64::MIN, f64::max);
    let y_min = bars.iter().map(|b| b.1).fold(f64::MAX, f64::min);
    let bars = Bars {
        bars,
        markers,
        half_width,
        style: options.style,
    };
    if options.log_y {
        let min_positive = bars
            .bars
            .iter()
            .map(|b| b.1)
            .filter(|&y| y > 0.0)
            .fold(f64::MAX, f64::min);
        if y_max <= 0.0 {
            bail!("spectrum plot {title:?}: a logarithmic axis needs a positive value");
        }
        let floor = 10f64.powf(
            min_positive
                .max(y_max * options.log_floor_ratio.abs())
                .log10()
                .floor(),
        );
        let top = 10f64.powf((1.5 * y_max).log10().ceil());
        // The range starts a hair below the floor so that its decade is labelled.
        let y = ((floor * (1.0 - 1e-9))..top).log_scale();
        with_backend!(path, |root| bars.draw(
            &root,
            title,
            x_label,
            y_label,
            x.clone(),
            y,
            floor,
            top,
            &|v: &f64| tick_label(*v)
        ))
    } else {
        let (lo, hi) = (y_min.min(0.0), y_max.max(0.0));
        let span = (hi - lo).max(1e-300);
        let (lo, hi) = (lo - 0.05 * span * f64::from(lo < 0.0), hi + 0.1 * span);
        let labels = linear_tick_formatter(&(lo..hi));
        with_backend!(path, |root| bars.draw(
            &root,
            title,
            x_label,
            y_label,
            x.clone(),
            lo..hi,
            0.0,
            hi,
            &labels
        ))
    }
}

/// A tick label: three significant figures, in exponent form outside 0.01..10 000 (so log
/// decades read `1e-5`, not `9.999999999e-6`).
fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() >= 1e4 || v.abs() < 1e-2 {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// The data of one spectrum plot, drawn on either backend and either y scale.
struct Bars<'a> {
    bars: &'a [(f64, f64)],
    markers: &'a [(f64, &'a str)],
    half_width: f64,
    style: BarStyle,
}

impl Bars<'_> {
    /// Draw on `root` with x range `x` and y coordinate `y`; `floor` is where stems start and
    /// `top` the top of the y axis (marker lines run from `floor` to `top`).
    #[allow(clippy::too_many_arguments)]
    fn draw<DB, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        title: &str,
        x_label: &str,
        y_label: &str,
        x: Range<f64>,
        y: Y,
        floor: f64,
        top: f64,
        y_labels: &dyn Fn(&f64) -> String,
    ) -> anyhow::Result<()>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        Y: AsRangedCoord<Value = f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        root.fill(&WHITE)?;
        let body = root.titled(title, (FAMILY, 22))?.margin(8, 0, 0, 0);
        let (width, _) = body.dim_in_pixel();
        let font: TextStyle = (FAMILY, 14).into();
        // The marker labels go in a strip to the right of the data, as a legend.
        let mut widest = 0;
        for &(_, label) in self.markers {
            widest = widest.max(body.estimate_text_size(label, &font)?.0);
        }
        let legend_width = if self.markers.is_empty() {
            0
        } else {
            (widest + 55).clamp(width * 16 / 100, width * 34 / 100)
        };
        let (plot, legend) = body.split_horizontally(width - legend_width);
        let x_labels = linear_tick_formatter(&x);
        let y_area = y_label_area(&plot, y_labels, &(floor.min(top)..top))?;
        let mut chart = ChartBuilder::on(&plot)
            .margin_top(6)
            .margin_left(6)
            .margin_bottom(6)
            .margin_right(28)
            .x_label_area_size(48)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x, y)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(GRID_LIGHT.stroke_width(1))
            .bold_line_style(GRID_BOLD.stroke_width(1))
            .label_style((FAMILY, 14))
            .x_label_formatter(&x_labels)
            .y_label_formatter(y_labels)
            .x_desc(x_label)
            .y_desc(y_label)
            .axis_desc_style((FAMILY, 15))
            .draw()?;
        let color = PALETTE[0];
        // On a log axis `floor` is the lowest value shown; values below it are drawn to it.
        let clip = |v: f64| if v < floor && floor > 0.0 { floor } else { v };
        match self.style {
            BarStyle::Stem => {
                chart.draw_series(self.bars.iter().map(|&(bx, by)| {
                    PathElement::new(vec![(bx, floor), (bx, clip(by))], color.stroke_width(2))
                }))?;
                chart.draw_series(
                    self.bars
                        .iter()
                        .map(|&(bx, by)| Circle::new((bx, clip(by)), 3, color.filled())),
                )?;
            }
            BarStyle::Bar { .. } => {
                let w = self.half_width;
                chart.draw_series(self.bars.iter().map(|&(bx, by)| {
                    Rectangle::new([(bx - w, floor), (bx + w, clip(by))], color.filled())
                }))?;
            }
        }
        for (k, &(mx, label)) in self.markers.iter().enumerate() {
            let (line, colour) = MARKERS[k % MARKERS.len()];
            let a = chart.backend_coord(&(mx, floor));
            let b = chart.backend_coord(&(mx, top));
            styled_path(root, vec![a, b], line, colour)?;
            let row = 14 + 20 * k as i32;
            styled_path(&legend, vec![(6, row), (36, row)], line, colour)?;
            legend.draw(&Text::new(
                label.to_string(),
                (42, row - 8),
                font.clone().color(&colour),
            ))?;
        }
        Ok(())
    }
}

/// Line style and colour of the spectrum markers, in turn: red dashed, black dotted, green
/// solid.
const MARKERS: [(LineStyle, RGBColor); 3] = [
    (LineStyle::Dashed, RGBColor(200, 30, 30)),
    (LineStyle::Dotted, RGBColor(0, 0, 0)),
    (LineStyle::Solid, RGBColor(0, 158, 115)),
];

#[cfg(test)]
mod tick_tests {
    use super::tick_label;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(9.999999999e-6), "1e-5");
        assert_eq!(tick_label(2.5e-7), "2.5e-7");
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(1400.0), "1400");
        assert_eq!(tick_label(0.0), "0");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system temp dir, unique to this test and process.
    fn temp_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("mbd-plot-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn sine() -> Vec<Series<'static>> {
        vec![Series {
            label: "sin",
            points: (0..200)
                .map(|k| {
                    let t = k as f64 * 0.01;
                    (t, (2.0 * std::f64::consts::PI * 3.0 * t).sin())
                })
                .collect(),
        }]
    }

    /// Decode a PNG and return its image; checks the signature first.
    fn decode_png(path: &Path) -> image::RgbImage {
        let bytes = std::fs::read(path).unwrap();
        assert!(bytes.len() > 1000, "{} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .unwrap()
            .to_rgb8()
    }

    /// Dark pixels (all channels < 100) in the rows `rows`: text and axes are black.
    fn dark_pixels(img: &image::RgbImage, rows: Range<u32>) -> usize {
        rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 100))
            .count()
    }

    #[test]
    fn line_plot_writes_a_png_with_text() {
        let path = temp_dir("line").join("sine.png");
        line_plot(&path, "A sine wave, 3 Hz", "time (s)", "y (-)", &sine()).unwrap();
        let img = decode_png(&path);
        assert_eq!((img.width(), img.height()), SIZE);
        let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        // Anti-aliased text and lines give many grey levels; a blank image has one colour.
        assert!(colours.len() > 50, "{} colours", colours.len());
        // The caption sits in the top 45 rows, above the plot frame: dark pixels there are
        // glyphs (no axis line crosses that band).
        assert!(dark_pixels(&img, 0..45) > 200, "caption not rendered");
    }

    #[test]
    fn line_plot_writes_an_svg() {
        let path = temp_dir("line-svg").join("sine.svg");
        line_plot(&path, "A sine wave, 3 Hz", "time (s)", "y (-)", &sine()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("<svg"), "{}", &text[..40.min(text.len())]);
        assert!(text.contains("A sine wave, 3 Hz"));
        assert!(text.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn spectrum_plot_writes_png_and_svg_with_markers() {
        let dir = temp_dir("spectrum");
        let bars: Vec<(f64, f64)> = (1..=24)
            .map(|k| {
                (
                    0.5 * k as f64,
                    if k % 4 == 0 { 40.0 / k as f64 } else { 0.3 },
                )
            })
            .collect();
        let markers = [(2.0, "firing order 2"), (6.5, "whoop 262 Hz")];
        let png = dir.join("orders.png");
        spectrum_plot(
            &png,
            "Gas torque orders",
            "order",
            "amplitude (N m)",
            &bars,
            &markers,
        )
        .unwrap();
        let img = decode_png(&png);
        let red = img.pixels().filter(|p| p.0[0] > 150 && p.0[1] < 90).count();
        assert!(red > 300, "marker lines and labels: {red} red pixels");
        let svg = dir.join("orders.svg");
        let options = SpectrumOptions {
            log_y: true,
            style: BarStyle::Bar { width: 0.3 },
            ..SpectrumOptions::default()
        };
        spectrum_plot_with(
            &svg,
            "Gas torque orders",
            "order",
            "N m",
            &bars,
            &markers,
            &options,
        )
        .unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("whoop 262 Hz") && text.contains("<rect"));
        let log_png = dir.join("orders-log.png");
        spectrum_plot_with(&log_png, "log", "order", "N m", &bars, &markers, &options).unwrap();
        decode_png(&log_png);
    }

    /// A dense record: 16 000 samples of a 40-period sine with a slow drift, as a run's
    /// time history at its output step.
    fn dense() -> Vec<(f64, f64)> {
        (0..16_000)
            .map(|k| {
                let t = k as f64 * 5e-5;
                (t, (2.0 * std::f64::consts::PI * 50.0 * t).sin() + 0.3 * t)
            })
            .collect()
    }

    #[test]
    fn decimation_keeps_every_column_extreme_and_the_ends() {
        let points = dense();
        let x = 0.0..0.8;
        let columns = 700;
        let kept = decimate_min_max(&points, x.clone(), columns);
        assert!(kept.len() <= 4 * columns, "{} points", kept.len());
        assert_eq!(kept.first(), points.first());
        assert_eq!(kept.last(), points.last());
        assert!(kept.windows(2).all(|w| w[0].0 <= w[1].0), "order kept");
        let column = |px: f64| ((px / 0.8 * columns as f64) as usize).min(columns - 1);
        let extremes = |p: &[(f64, f64)]| {
            let mut e = vec![(f64::MAX, f64::MIN); columns];
            for &(px, py) in p {
                let c = &mut e[column(px)];
                *c = (c.0.min(py), c.1.max(py));
            }
            e
        };
        // Exact equality: the kept points are copies of the record's.
        assert_eq!(extremes(&kept), extremes(&points));
        // Short records, unsorted ones and zero columns pass through unchanged.
        assert_eq!(
            decimate_min_max(&points[..100], x.clone(), columns),
            &points[..100]
        );
        let mut unsorted = points.clone();
        unsorted.swap(10, 20);
        assert_eq!(decimate_min_max(&unsorted, x.clone(), columns), unsorted);
        assert_eq!(decimate_min_max(&points, x, 0), points);
    }

    #[test]
    fn round_off_is_told_from_motion() {
        // A rigid crank's "nodding": 1e-13 mm = 1e-16 m on a probe 0.3 m from the origin.
        let scale = 0.3;
        let rigid: Vec<f64> = (0..1000).map(|k| 1e-16 * (k as f64 * 0.1).sin()).collect();
        assert!(is_round_off(&rigid, scale));
        // Accumulated round-off of 10⁶ steps, 2.2e-10 L, is still round-off ...
        assert!(is_round_off(&[0.0, 2.2e-10 * scale], scale));
        // ... 0.1 µm of real motion (1e-6 of a 0.1 m flywheel, scaled here) is not.
        assert!(!is_round_off(&[0.0, 1e-7], scale));
        assert!(!is_round_off(&[0.0, f64::NAN, 1.06e-5], scale));
        assert!(is_round_off(&[], scale));
    }

    #[test]
    fn tick_labels_fit_their_range() {
        let f = linear_tick_formatter(&(1500.0..4500.0));
        assert_eq!(f(&4500.0), "4500");
        assert_eq!(f(&1500.0), "1500");
        let f = linear_tick_formatter(&(0.0..0.8));
        assert_eq!(
            (f(&0.0), f(&0.1), f(&0.25)),
            ("0".into(), "0.1".into(), "0.25".into())
        );
        // A narrow range keeps enough decimals for neighbours to differ.
        let f = linear_tick_formatter(&(3650.0..3650.01));
        assert_ne!(f(&3650.002), f(&3650.003));
        let f = linear_tick_formatter(&(0.0..2.5e-5));
        assert_eq!(f(&1.5e-5), "1.5e-5");
    }

    /// Pixels of exactly `c`.
    fn pixels_of(img: &image::RgbImage, c: RGBColor) -> Vec<(u32, u32)> {
        img.enumerate_pixels()
            .filter(|(_, _, p)| p.0 == [c.0, c.1, c.2])
            .map(|(x, y, _)| (x, y))
            .collect()
    }

    #[test]
    fn dense_series_are_clean_1px_lines_with_the_legend_beside_the_data() {
        let dir = temp_dir("dense");
        let a = dense();
        let b: Vec<(f64, f64)> = a.iter().map(|&(t, y)| (t, y + 0.02)).collect();
        let series = [
            Series {
                label: "journal 1",
                points: a,
            },
            Series {
                label: "flywheel",
                points: b,
            },
        ];
        let png = dir.join("dense.png");
        line_plot_with(
            &png,
            "Two close speeds",
            "time (s)",
            "speed (rpm)",
            &series,
            &LineOptions::default().secondary_y("speed (deg/s)", 6.0),
        )
        .unwrap();
        let img = decode_png(&png);
        let strip = img.width() * 84 / 100;
        let blue = pixels_of(&img, PALETTE[0]);
        type Pixels = Vec<(u32, u32)>;
        let (in_strip, in_plot): (Pixels, Pixels) = blue.into_iter().partition(|p| p.0 >= strip);
        // The legend sample of series 0: a 30-px 1-px line in the strip, on one row.
        assert!(in_strip.len() >= 25, "{} legend pixels", in_strip.len());
        let rows: std::collections::HashSet<u32> = in_strip.iter().map(|p| p.1).collect();
        assert_eq!(
            rows.len(),
            1,
            "legend rows {rows:?}: data reached the strip"
        );
        // The data: a 1-px line reaches, in each pixel column, a contiguous run of rows
        // (a 2-px line on this backend is a polygon per segment whose outlines leave gaps).
        let mut by_column = std::collections::BTreeMap::<u32, Vec<u32>>::new();
        for &(x, y) in &in_plot {
            by_column.entry(x).or_default().push(y);
        }
        assert!(by_column.len() > 500, "{} columns drawn", by_column.len());
        for rows in by_column.values_mut() {
            rows.sort_unstable();
        }
        let gappy = by_column
            .values()
            .filter(|rows| rows.windows(2).any(|w| w[1] - w[0] > 2))
            .count();
        // The second (dashed) series overdraws the first in places; allow 5 % of columns.
        assert!(
            gappy * 20 <= by_column.len(),
            "{gappy} of {} columns have gaps",
            by_column.len()
        );
        // Nothing is cut at the right edge: the last 4 columns are white.
        for x in img.width() - 4..img.width() {
            for y in 0..img.height() {
                assert_eq!(img.get_pixel(x, y).0, [255, 255, 255], "({x}, {y})");
            }
        }
    }

    #[test]
    fn panels_notes_and_note_plots_are_written() {
        let dir = temp_dir("panels");
        let speed = sine();
        let diff = [Series {
            label: "journal 1 − flywheel",
            points: speed[0].points.iter().map(|&(t, y)| (t, 0.1 * y)).collect(),
        }];
        let png = dir.join("panels.png");
        panel_plot(
            &png,
            "Speed and difference",
            "time (s)",
            &[
                Panel::new("speed (rpm)", &speed).options(
                    LineOptions::default()
                        .style(0, SeriesStyle::markers())
                        .note("a note long enough to be wrapped over two lines of the strip"),
                ),
                Panel::new("difference (rpm)", &diff).weight(0.5),
            ],
        )
        .unwrap();
        let img = decode_png(&png);
        assert_eq!((img.width(), img.height()), SIZE);
        // Series 0 of both panels is blue: data in both halves of the height.
        let blue = pixels_of(&img, PALETTE[0]);
        let mid = img.height() * 2 / 3;
        assert!(blue.iter().any(|p| p.1 < mid) && blue.iter().any(|p| p.1 > mid + 20));
        let svg = dir.join("note.svg");
        note_plot(&svg, "Flywheel nodding", &["rigid crankshaft: no nodding"]).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("rigid crankshaft: no nodding"));
        let bad = Panel::new("y", &diff).weight(0.0);
        assert!(panel_plot(&dir.join("w.png"), "t", "x", &[bad]).is_err());
        let bad = Panel::new("y", &diff).options(LineOptions::default().secondary_y("z", -1.0));
        assert!(panel_plot(&dir.join("f.png"), "t", "x", &[bad]).is_err());
        assert!(panel_plot(&dir.join("e.png"), "t", "x", &[]).is_err());
    }

    #[test]
    fn refuses_unknown_extensions_and_empty_data() {
        let dir = temp_dir("errors");
        let err = line_plot(&dir.join("a.jpg"), "t", "x", "y", &sine()).unwrap_err();
        assert!(err.to_string().contains(".png or .svg"), "{err}");
        assert!(line_plot(&dir.join("a.png"), "t", "x", "y", &[]).is_err());
        assert!(spectrum_plot(&dir.join("b.png"), "t", "x", "y", &[], &[]).is_err());
        assert!(spectrum_plot(&dir.join("c.png"), "t", "x", "y", &[(1.0, f64::NAN)], &[]).is_err());
        let log = SpectrumOptions {
            log_y: true,
            ..SpectrumOptions::default()
        };
        let zero = [(1.0, 0.0)];
        assert!(spectrum_plot_with(&dir.join("d.png"), "t", "x", "y", &zero, &[], &log).is_err());
    }
}

/// Register the bundled font (for plots drawn with plotters outside this module, e.g. the
/// engine-mounts grids); they ask for it by [`FONT_FAMILY`].
pub fn register_font() -> anyhow::Result<()> {
    ensure_font()
}

/// The family name the bundled font is registered under.
pub const FONT_FAMILY: &str = FAMILY;

/// Colour `k mod 7` of the plots' colour-blind-safe palette.
pub fn palette(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}
