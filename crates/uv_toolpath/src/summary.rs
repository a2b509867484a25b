//! `--summary`: counts, lengths, bounding box, axis ranges and warnings of an import.

use std::fmt;

use crate::frames::TcpPoint;
use crate::{ClPath, Format, RefFrame, ReferencePath, Warning};

/// Range of one posted machine axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisRange {
    /// Axis letter.
    pub letter: char,
    /// Smallest value (mm or degrees).
    pub min: f64,
    /// Largest value (mm or degrees).
    pub max: f64,
}

/// What an import produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportSummary {
    /// Source file.
    pub file: String,
    /// Format read.
    pub format: Format,
    /// Why that format (format detection's reason).
    pub format_reason: String,
    /// Lines in the source.
    pub lines: u32,
    /// Points in the reference path.
    pub points: usize,
    /// Of which come from the source (the rest were inserted by resampling).
    pub original_points: usize,
    /// Points reached by a print move.
    pub print_points: usize,
    /// Maximal runs of print moves (swaths).
    pub print_runs: usize,
    /// TCP path length, m.
    pub length_m: f64,
    /// Length of the print moves, m.
    pub print_length_m: f64,
    /// Frame of the bounding box.
    pub frame_id: RefFrame,
    /// Bounding box of the TCP positions, m.
    pub bbox_min_m: [f64; 3],
    /// Bounding box of the TCP positions, m.
    pub bbox_max_m: [f64; 3],
    /// Smallest and largest tilt of the surface normal from workpiece +Z, degrees.
    pub tilt_deg: (f64, f64),
    /// Posted machine axis ranges (G-code only).
    pub axis_ranges: Vec<AxisRange>,
    /// Parser warnings.
    pub warnings: Vec<Warning>,
    /// Remarks on what the importer did (unwinding, ...).
    pub notes: Vec<String>,
}

impl ImportSummary {
    pub(crate) fn new(cl: &ClPath, points: &[TcpPoint], reference: &ReferencePath) -> Self {
        let mut bbox_min_m = [f64::INFINITY; 3];
        let mut bbox_max_m = [f64::NEG_INFINITY; 3];
        for p in &reference.points {
            for k in 0..3 {
                bbox_min_m[k] = bbox_min_m[k].min(p.position_m[k]);
                bbox_max_m[k] = bbox_max_m[k].max(p.position_m[k]);
            }
        }
        let mut print_length_m = 0.0;
        let mut print_runs = 0;
        for (k, w) in reference.points.windows(2).enumerate() {
            if w[1].print {
                print_length_m += w[1].s_m - w[0].s_m;
                if k == 0 || !w[0].print {
                    print_runs += 1;
                }
            }
        }
        let mut tilt_deg = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &cl.poses {
            let t = p.axis_in_workpiece.z.clamp(-1.0, 1.0).acos().to_degrees();
            tilt_deg = (tilt_deg.0.min(t), tilt_deg.1.max(t));
        }
        let mut axis_ranges = Vec::new();
        let mut notes = Vec::new();
        if !cl.machine_axes.is_empty() {
            for (k, letter) in ['X', 'Y', 'Z', 'A', 'B', 'C'].into_iter().enumerate() {
                let value = |a: &crate::MachineAxes| {
                    if k < 3 {
                        a.linear_mm[k]
                    } else {
                        a.rotary_deg[k - 3]
                    }
                };
                let (min, max) = cl
                    .machine_axes
                    .iter()
                    .map(value)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        (lo.min(v), hi.max(v))
                    });
                if k >= 3 && min == 0.0 && max == 0.0 {
                    continue;
                }
                if k >= 3 && (min < -360.0 || max > 360.0) {
                    notes.push(format!(
                        "{letter} winds beyond ±360° ({min:.3}..{max:.3}°); angles are used modulo 360°"
                    ));
                }
                axis_ranges.push(AxisRange { letter, min, max });
            }
        }
        Self {
            file: cl.file.clone(),
            format: cl.format,
            format_reason: cl.format_reason.clone(),
            lines: cl.lines,
            points: reference.points.len(),
            original_points: points.iter().filter(|p| p.original).count(),
            print_points: reference.points.iter().filter(|p| p.print).count(),
            print_runs,
            length_m: reference.points.last().map_or(0.0, |p| p.s_m),
            print_length_m,
            frame_id: reference.frame_id,
            bbox_min_m,
            bbox_max_m,
            tilt_deg,
            axis_ranges,
            warnings: cl.warnings.clone(),
            notes,
        }
    }
}

impl fmt::Display for ImportSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let frame = match self.frame_id {
            RefFrame::Workpiece => "workpiece",
            RefFrame::BaseLink => "base_link",
        };
        writeln!(
            f,
            "file:        {} ({}, {} lines)",
            self.file,
            self.format.name(),
            self.lines
        )?;
        writeln!(f, "format:      {}", self.format_reason)?;
        writeln!(
            f,
            "points:      {} ({} from the file, {} print, {} link), {} print runs",
            self.points,
            self.original_points,
            self.print_points,
            self.points - self.print_points,
            self.print_runs
        )?;
        writeln!(
            f,
            "length:      {:.4} m total, {:.4} m printing",
            self.length_m, self.print_length_m
        )?;
        let [x0, y0, z0] = self.bbox_min_m;
        let [x1, y1, z1] = self.bbox_max_m;
        writeln!(
            f,
            "bbox ({frame}): x {x0:.4}..{x1:.4} m, y {y0:.4}..{y1:.4} m, z {z0:.4}..{z1:.4} m"
        )?;
        writeln!(
            f,
            "normal tilt: {:.2}..{:.2}° from workpiece +Z",
            self.tilt_deg.0, self.tilt_deg.1
        )?;
        for r in &self.axis_ranges {
            let unit = if matches!(r.letter, 'X' | 'Y' | 'Z') {
                "mm"
            } else {
                "°"
            };
            writeln!(
                f,
                "axis {}:      {:.4}..{:.4} {unit}",
                r.letter, r.min, r.max
            )?;
        }
        for n in &self.notes {
            writeln!(f, "note:        {n}")?;
        }
        writeln!(f, "warnings:    {}", self.warnings.len())?;
        for w in &self.warnings {
            writeln!(f, "  {w}")?;
        }
        Ok(())
    }
}
