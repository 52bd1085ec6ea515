//! Plots of mbd results, PNG or SVG, drawn with plotters: line, panel, note and spectrum
//! charts of result channels ([`chart`]), the genset's torsional and misfire charts
//! ([`genset`]) and the engine-mounts grids (a row per mount) ([`mounts`]). Text uses the bundled DejaVu
//! Sans (`assets/`, its licence beside it).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod chart;
pub mod genset;
pub mod mounts;
