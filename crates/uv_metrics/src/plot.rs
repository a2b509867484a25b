//! PNG figures like the paper's, for one trajectory or several of one reference:
//!
//! | file | paper | content |
//! |---|---|---|
//! | `fig10_path_projections.png` | Fig. 10 | TCP path projected on X-Z, X-Y, Y-Z against the reference |
//! | `fig11_error_along_path.png` | Fig. 11 | position error (Eq. 29), path deviation (Eq. 11), orientation error along the reference arc length |
//! | `fig12_joint_velocities.png` | Fig. 12 | joint velocities A1…A6 over time |
//! | `fig16_tcp_velocity.png` | Fig. 16 | TCP velocity per base_link axis over time |
//!
//! Text is rendered by plotters' `ab_glyph` with a TrueType font read from the system:
//! `$UV_PRINT_FONT`, else DejaVu Sans (`/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf`,
//! Debian package `fonts-dejavu-core`). No fontconfig.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{MetricsError, Result};
use crate::metrics::Evaluation;

/// Fonts tried when `$UV_PRINT_FONT` is not set.
pub const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

const FONT: &str = "sans-serif";
const REFERENCE_COLOR: RGBColor = RGBColor(220, 30, 30);
const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 23, 23),
    RGBColor(140, 86, 75),
];

/// Why no font could be registered for the figures.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FontError {
    /// None of the candidate files exists.
    #[error("no font found (tried {tried}); install fonts-dejavu-core or set UV_PRINT_FONT")]
    NotFound {
        /// The files tried, comma-separated.
        tried: String,
    },
    /// The file is not a TrueType font plotters can use.
    #[error("{file}: not a usable TrueType font")]
    Unusable {
        /// The font file.
        file: String,
    },
}

/// Registers the TTF as "sans-serif" once per process ($UV_PRINT_FONT, else
/// [`FONT_CANDIDATES`]; its bytes live for the process: plotters keeps a `'static`
/// reference). Every crate that draws (uv_rl's reward curves too) calls this one.
pub fn ensure_font() -> std::result::Result<(), FontError> {
    static FONT_READY: OnceLock<std::result::Result<(), FontError>> = OnceLock::new();
    FONT_READY
        .get_or_init(|| {
            let candidates: Vec<PathBuf> = match std::env::var_os("UV_PRINT_FONT") {
                Some(p) => vec![PathBuf::from(p)],
                None => FONT_CANDIDATES.iter().map(PathBuf::from).collect(),
            };
            let (path, bytes) = candidates
                .iter()
                .find_map(|p| std::fs::read(p).ok().map(|b| (p.clone(), b)))
                .ok_or_else(|| FontError::NotFound {
                    tried: candidates
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                })?;
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            for style in [FontStyle::Normal, FontStyle::Bold] {
                plotters::style::register_font(FONT, style, bytes).map_err(|_| {
                    FontError::Unusable {
                        file: path.display().to_string(),
                    }
                })?;
            }
            Ok(())
        })
        .clone()
}

/// One trajectory to draw: its label and evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    pub name: &'a str,
    pub evaluation: &'a Evaluation,
}

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Padded range of `values` (never empty, never degenerate).
fn span(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05)
        .max(1e-3 * hi.abs().max(lo.abs()))
        .max(1e-6);
    (lo - pad)..(hi + pad)
}

fn draw_err<E: std::fmt::Debug>(file: &Path) -> impl Fn(E) -> MetricsError + '_ {
    move |e| MetricsError::Plot {
        file: file.display().to_string(),
        why: format!("{e:?}"),
    }
}

struct Line {
    label: String,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

fn line(label: impl Into<String>, color: RGBColor, width: u32, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: label.into(),
        color,
        width,
        points,
    }
}

/// One panel: title, axis labels, lines with a legend.
fn panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    file: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
) -> Result<()> {
    let err = draw_err(file);
    let x = span(lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
    let y = span(lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x, y)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(&err)?;
    for l in lines {
        // plotters overshoots steep segments drawn wider than 1 px (plotters issue #549):
        // data lines stay 1 px wide, the legend shows them thicker.
        let legend_style = l.color.stroke_width(3);
        chart
            .draw_series(LineSeries::new(
                l.points.iter().copied(),
                l.color.stroke_width(l.width),
            ))
            .map_err(&err)?
            .label(l.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], legend_style));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(&err)?;
    Ok(())
}

fn figure(
    file: &Path,
    size: (u32, u32),
    title: &str,
    layout: (usize, usize),
    mut draw: impl FnMut(usize, &DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    let err = draw_err(file);
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(title, (FONT, 28)).map_err(&err)?;
    for (i, area) in root.split_evenly(layout).iter().enumerate() {
        draw(i, area)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// Writes the four figures into `dir` (created if missing) and returns their paths.
/// `reference_in_base_m` is the reference polyline in base_link (see
/// [`crate::Evaluator::reference_in_base_m`]).
pub fn write_figures(
    dir: &Path,
    reference_in_base_m: &[Vector3<f64>],
    runs: &[Run<'_>],
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|os_error| MetricsError::Io {
        file: dir.display().to_string(),
        action: "create the plot directory",
        os_error,
    })?;
    ensure_font().map_err(|e| MetricsError::Plot {
        file: dir.display().to_string(),
        why: e.to_string(),
    })?;
    let names: Vec<&str> = runs.iter().map(|r| r.name).collect();
    let subtitle = names.join(" vs ");
    Ok(vec![
        fig10(dir, &subtitle, runs, reference_in_base_m)?,
        fig11(dir, &subtitle, runs)?,
        fig12(dir, &subtitle, runs)?,
        fig16(dir, &subtitle, runs)?,
    ])
}

/// Fig. 10: the reference and each run's TCP path projected on the X-Z, X-Y and Y-Z planes.
fn fig10(
    dir: &Path,
    subtitle: &str,
    runs: &[Run<'_>],
    reference_in_base_m: &[Vector3<f64>],
) -> Result<PathBuf> {
    let f10 = dir.join("fig10_path_projections.png");
    let planes = [
        ("X-Z plane", 0usize, 2usize),
        ("X-Y plane", 0, 1),
        ("Y-Z plane", 1, 2),
    ];
    let axis = ["x", "y", "z"];
    figure(
        &f10,
        (1860, 640),
        &format!("Cartesian path, base_link (Fig. 10): {subtitle}"),
        (1, 3),
        |i, area| {
            let (title, a, b) = planes[i];
            let mut lines = vec![line(
                "reference",
                REFERENCE_COLOR,
                2,
                reference_in_base_m
                    .iter()
                    .map(|p| (p[a] * 1e3, p[b] * 1e3))
                    .collect(),
            )];
            for (k, r) in runs.iter().enumerate() {
                lines.push(line(
                    r.name,
                    color(k),
                    1,
                    r.evaluation
                        .series
                        .tcp_in_base_mm
                        .iter()
                        .map(|p| (p[a], p[b]))
                        .collect(),
                ));
            }
            panel(
                area,
                &f10,
                title,
                &format!("{} (mm)", axis[a]),
                &format!("{} (mm)", axis[b]),
                &lines,
            )
        },
    )?;
    Ok(f10)
}

/// Fig. 11: position error, path deviation and orientation error along the reference.
fn fig11(dir: &Path, subtitle: &str, runs: &[Run<'_>]) -> Result<PathBuf> {
    let f11 = dir.join("fig11_error_along_path.png");
    type Pick = fn(&crate::metrics::Series) -> &Vec<f64>;
    let rows: [(&str, &str, Pick); 3] = [
        ("Position error |p - p_ref| (Eq. 29)", "error (mm)", |s| {
            &s.position_error_mm
        }),
        (
            "Distance to the reference path (Eq. 11)",
            "deviation (mm)",
            |s| &s.path_deviation_mm,
        ),
        ("Orientation error (geodesic angle)", "error (deg)", |s| {
            &s.orientation_error_deg
        }),
    ];
    figure(
        &f11,
        (1400, 1100),
        &format!("Error along the path (Fig. 11): {subtitle}"),
        (3, 1),
        |i, area| {
            let (title, y, pick) = rows[i];
            let lines: Vec<Line> = runs
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let s = &r.evaluation.series;
                    line(
                        r.name,
                        color(k),
                        1,
                        s.s_ref_mm
                            .iter()
                            .copied()
                            .zip(pick(s).iter().copied())
                            .collect(),
                    )
                })
                .collect();
            panel(area, &f11, title, "reference arc length s (mm)", y, &lines)
        },
    )?;
    Ok(f11)
}

/// Fig. 12: each joint's velocity over time.
fn fig12(dir: &Path, subtitle: &str, runs: &[Run<'_>]) -> Result<PathBuf> {
    let f12 = dir.join("fig12_joint_velocities.png");
    figure(
        &f12,
        (1800, 1000),
        &format!("Joint velocities (Fig. 12): {subtitle}"),
        (2, 3),
        |j, area| {
            let lines: Vec<Line> = runs
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let s = &r.evaluation.series;
                    line(
                        r.name,
                        color(k),
                        1,
                        s.joint_velocity_t_s
                            .iter()
                            .zip(&s.joint_velocity_rad_s)
                            .map(|(t, v)| (*t, v[j]))
                            .collect(),
                    )
                })
                .collect();
            panel(
                area,
                &f12,
                &format!("A{}", j + 1),
                "time (s)",
                "velocity (rad/s)",
                &lines,
            )
        },
    )?;
    Ok(f12)
}

/// Fig. 16: the TCP velocity per base_link axis over time.
fn fig16(dir: &Path, subtitle: &str, runs: &[Run<'_>]) -> Result<PathBuf> {
    let axis = ["x", "y", "z"];
    let f16 = dir.join("fig16_tcp_velocity.png");
    figure(
        &f16,
        (1400, 1100),
        &format!("TCP velocity in base_link (Fig. 16): {subtitle}"),
        (3, 1),
        |a, area| {
            let lines: Vec<Line> = runs
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let s = &r.evaluation.series;
                    line(
                        r.name,
                        color(k),
                        1,
                        s.tcp_velocity_t_s
                            .iter()
                            .zip(&s.tcp_velocity_mm_s)
                            .map(|(t, v)| (*t, v[a]))
                            .collect(),
                    )
                })
                .collect();
            let name = axis[a].to_uppercase();
            panel(
                area,
                &f16,
                &format!("{name} direction"),
                "time (s)",
                &format!("v{} (mm/s)", axis[a]),
                &lines,
            )
        },
    )?;
    Ok(f16)
}
