//! The engine-mounts example's plots (seed 000, Figs 1-4): the mount forces' order spectra
//! and their time histories low-passed at the third order (`engine_models::runs::mounts`),
//! FCM against OWCM, perfect against imperfect, optimized against original parameters, drawn
//! as grids of a row per mount and a column per direction x, y, z (3×3 for the seed's three
//! mounts).

use anyhow::{Context, bail};
use engine_models::orders::OrderSpectrum;
use engine_models::runs::mounts::{AXES, low_passed};
use plotters::prelude::*;
use std::path::Path;

use crate::chart::{FONT_FAMILY, palette, register_font};

/// One curve of a grid cell.
pub struct GridSeries {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
}

/// How a grid is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GridKind {
    /// Crosses at the first series' points (the seed's × at half and whole orders), open
    /// circles at the others' (so equal values stay visible, the cross inside the circle),
    /// logarithmic y axis spanning `decades` below the largest value.
    Orders {
        /// Decades shown below the peak.
        decades: f64,
    },
    /// Lines, linear y axis.
    Lines,
}

/// A grid of a row per mount (`rows`) and a column per direction x, y, z of `cells`
/// (row-major, three per row), every cell with the same axes (as the seed's figures: the
/// mounts and directions compare at a glance), a legend above; PNG, 350 px high per row.
/// Errors on no rows, a cell count other than three per row, or no finite point.
pub fn grid_plot(
    path: &Path,
    title: &str,
    rows: &[String],
    x_label: &str,
    y_label: &str,
    cells: &[Vec<GridSeries>],
    kind: GridKind,
) -> anyhow::Result<()> {
    if rows.is_empty() || cells.len() != 3 * rows.len() {
        bail!(
            "grid plot {title:?}: need three cells per row, got {} rows and {} cells",
            rows.len(),
            cells.len()
        );
    }
    register_font()?;
    let pts = || {
        cells
            .iter()
            .flatten()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let (x0, x1) = pts().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if x0 > x1 {
        bail!("grid plot {title:?}: no finite point");
    }
    let xr = match kind {
        // Room for the crosses at the first and last order.
        GridKind::Orders { .. } => x0 - 0.25..x1 + 0.25,
        GridKind::Lines if x1 > x0 => x0..x1,
        GridKind::Lines => x0 - 1.0..x0 + 1.0,
    };
    let height = 350 * u32::try_from(rows.len()).context("rows")?;
    let root = BitMapBackend::new(path, (1500, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, (FONT_FAMILY, 24))?;
    let (legend, body) = root.split_vertically(34);
    let labels: Vec<&str> = cells[0].iter().map(|s| s.label.as_str()).collect();
    for (k, l) in labels.iter().enumerate() {
        let x = 80 + 480 * k as i32;
        let c = palette(k);
        legend.draw(&PathElement::new(
            vec![(x, 16), (x + 30, 16)],
            c.stroke_width(3),
        ))?;
        legend.draw(&Text::new(l.to_string(), (x + 38, 8), (FONT_FAMILY, 16)))?;
    }
    let areas = body.split_evenly((rows.len(), 3));
    for (i, area) in areas.iter().enumerate() {
        let caption = format!("{}, {}", rows[i / 3], AXES[i % 3]);
        let mut b = ChartBuilder::on(area);
        b.caption(caption, (FONT_FAMILY, 15))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(64);
        match kind {
            GridKind::Orders { decades } => {
                let top = y1.max(f64::MIN_POSITIVE);
                let floor = top * 10f64.powf(-decades);
                let lo = 10f64.powf(floor.log10().floor());
                let hi = 10f64.powf(top.log10().ceil());
                let mut chart = b.build_cartesian_2d(xr.clone(), (lo..hi).log_scale())?;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .label_style((FONT_FAMILY, 12))
                    .light_line_style(RGBColor(238, 238, 238))
                    .draw()?;
                for (k, s) in cells[i].iter().enumerate() {
                    let c = palette(k);
                    let shown = s.points.iter().filter(|p| p.1 >= lo);
                    if k == 0 {
                        chart.draw_series(shown.map(|&p| Cross::new(p, 5, c.stroke_width(2))))?;
                    } else {
                        chart.draw_series(shown.map(|&p| Circle::new(p, 7, c.stroke_width(2))))?;
                    }
                }
            }
            GridKind::Lines => {
                let pad = 0.05 * (y1 - y0).max(1e-9);
                let mut chart = b.build_cartesian_2d(xr.clone(), (y0 - pad)..(y1 + pad))?;
                chart
                    .configure_mesh()
                    .x_desc(x_label)
                    .y_desc(y_label)
                    .label_style((FONT_FAMILY, 12))
                    .light_line_style(RGBColor(238, 238, 238))
                    .draw()?;
                for (k, s) in cells[i].iter().enumerate() {
                    let c = palette(k);
                    chart.draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        c.stroke_width(1 + (k == 0) as u32),
                    ))?;
                }
            }
        }
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The mounts of the cases (the fewest any case has).
fn mounts(cases: &[(&str, &[[OrderSpectrum; 3]])]) -> usize {
    cases.iter().map(|(_, s)| s.len()).min().unwrap_or(0)
}

/// The cells of an order grid: per channel, one series per `(label, spectra)` of `cases`
/// (the amplitude at every half order, N).
pub fn order_cells(cases: &[(&str, &[[OrderSpectrum; 3]])]) -> Vec<Vec<GridSeries>> {
    let mut cells = Vec::new();
    for m in 0..mounts(cases) {
        for a in 0..3 {
            cells.push(
                cases
                    .iter()
                    .map(|(label, s)| GridSeries {
                        label: label.to_string(),
                        points: s[m][a]
                            .orders
                            .iter()
                            .zip(&s[m][a].amplitude)
                            .map(|(o, v)| (*o, *v))
                            .collect(),
                    })
                    .collect(),
            );
        }
    }
    cells
}

/// The cells of a time grid: per channel, one series per `(label, spectra)` of `cases`, the
/// channel's dynamic part (its mean, the static load, removed) low-passed at the third order
/// over the two revolutions from crank angle 0 (in degrees), kN.
pub fn time_cells(cases: &[(&str, &[[OrderSpectrum; 3]])]) -> Vec<Vec<GridSeries>> {
    let angles: Vec<f64> = (0..=720).map(|d| (d as f64).to_radians()).collect();
    let mut cells = Vec::new();
    for m in 0..mounts(cases) {
        for a in 0..3 {
            cells.push(
                cases
                    .iter()
                    .map(|(label, s)| GridSeries {
                        label: label.to_string(),
                        points: low_passed(&s[m][a], 3.0, &angles)
                            .iter()
                            .enumerate()
                            .map(|(d, v)| (d as f64, (v - s[m][a].mean) * 1e-3))
                            .collect(),
                    })
                    .collect(),
            );
        }
    }
    cells
}
