//! Readable tables of [`Metrics`]: one trajectory, or several side by side (the form of the
//! paper's tables).

use std::fmt::Write;

use crate::metrics::Metrics;

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.prec$}"))
}

/// One table row: label, unit, one formatted value per metrics set.
type Row = (String, &'static str, Vec<String>);

/// Collects the table's rows in order, formatting each metric for every metrics set.
struct RowBuilder<'a> {
    all: &'a [&'a Metrics],
    out: Vec<Row>,
}

impl RowBuilder<'_> {
    /// Appends the row `label` (in `unit`) with `f` of every metrics set.
    fn row(&mut self, label: &str, unit: &'static str, f: &dyn Fn(&Metrics) -> String) {
        self.out.push((
            label.to_owned(),
            unit,
            self.all.iter().map(|m| f(m)).collect(),
        ));
    }

    /// The accuracy rows: position, path, per-plane and orientation errors, completion, AC.
    fn accuracy(&mut self) {
        self.row("compared / samples", "", &|m| {
            format!("{}/{}", m.compared_points, m.trajectory_samples)
        });
        self.row("max position error (Eq. 29)", "mm", &|m| {
            format!("{:.3}", m.max_position_error_mm)
        });
        self.row("rms position error", "mm", &|m| {
            format!("{:.3}", m.rms_position_error_mm)
        });
        self.row("max path deviation (Eq. 11)", "mm", &|m| {
            format!("{:.3}", m.max_path_deviation_mm)
        });
        self.row("MSE X-Z (Table 4)", "mm²", &|m| {
            format!("{:.3}", m.mse_mm2.xz)
        });
        self.row("MSE X-Y", "mm²", &|m| format!("{:.3}", m.mse_mm2.xy));
        self.row("MSE Y-Z", "mm²", &|m| format!("{:.3}", m.mse_mm2.yz));
        self.row("max error X-Z (Fig. 11)", "mm", &|m| {
            format!("{:.3}", m.max_error_mm.xz)
        });
        self.row("max error X-Y", "mm", &|m| {
            format!("{:.3}", m.max_error_mm.xy)
        });
        self.row("max error Y-Z", "mm", &|m| {
            format!("{:.3}", m.max_error_mm.yz)
        });
        self.row("max orientation error (geodesic)", "deg", &|m| {
            format!("{:.3}", m.max_orientation_error_deg)
        });
        self.row("max orientation error (Eq. 12)", "deg", &|m| {
            format!("{:.3}", m.max_orientation_error_eq12_deg)
        });
        self.row("completion C (Eq. 13)", "", &|m| {
            format!("{:.4}", m.completion)
        });
        self.row("AC mean (Eq. 16)", "", &|m| format!("{:.4}", m.ac_mean));
        self.row("AC max (Eq. 16)", "", &|m| format!("{:.4}", m.ac_max));
    }

    /// The smoothness rows: Eq. 30, joint velocity (change) spread, TCP velocity variation.
    fn smoothness(&mut self) {
        self.row("joint smoothness (Eq. 30)", "rad²", &|m| {
            format!("{:.4e}", m.joint_smoothness)
        });
        for j in 0..uv_kinematics::N_JOINTS {
            self.row(
                &format!("A{} velocity std (Fig. 12)", j + 1),
                "rad/s",
                &|m| format!("{:.5}", m.joint_velocity_std[j]),
            );
        }
        for j in 0..uv_kinematics::N_JOINTS {
            self.row(
                &format!("A{} velocity change std (Fig. 13)", j + 1),
                "rad/s",
                &|m| format!("{:.5}", m.joint_velocity_change_std[j]),
            );
        }
        self.row("TCP velocity variation std X (Fig. 17)", "mm/s²", &|m| {
            format!("{:.3}", m.cartesian_velocity_variation_std.x)
        });
        self.row("TCP velocity variation std Y", "mm/s²", &|m| {
            format!("{:.3}", m.cartesian_velocity_variation_std.y)
        });
        self.row("TCP velocity variation std Z", "mm/s²", &|m| {
            format!("{:.3}", m.cartesian_velocity_variation_std.z)
        });
    }

    /// The printing and feasibility rows, then path lengths and duration.
    fn printing_feasibility_and_extent(&mut self) {
        self.row("max position error, print points", "mm", &|m| {
            opt(m.max_print_position_error_mm, 3)
        });
        self.row("TCP print speed mean", "mm/s", &|m| {
            opt(m.tcp_print_speed_mean_mm_s, 2)
        });
        self.row("TCP print speed CV", "", &|m| opt(m.tcp_speed_cv, 4));
        self.row("joint limit violations", "", &|m| {
            m.joint_limit_violations.to_string()
        });
        self.row("max joint speed / limit", "", &|m| {
            format!("{:.3}", m.max_joint_speed_ratio)
        });
        self.row("max joint accel / limit", "", &|m| {
            opt(m.max_joint_accel_ratio, 3)
        });
        self.row("path length (Eq. 14)", "mm", &|m| {
            format!("{:.1}", m.path_length_mm)
        });
        self.row("reference length (Eq. 15)", "mm", &|m| {
            format!("{:.1}", m.reference_length_mm)
        });
        self.row("duration", "s", &|m| format!("{:.3}", m.duration_s));
    }
}

/// Rows: label, unit, one formatted value per metrics set.
fn rows(all: &[&Metrics]) -> Vec<Row> {
    let mut rows = RowBuilder {
        all,
        out: Vec::new(),
    };
    rows.accuracy();
    rows.smoothness();
    rows.printing_feasibility_and_extent();
    rows.out
}

/// Side-by-side table: one column per `(name, metrics)`.
pub fn comparison_table(columns: &[(&str, &Metrics)]) -> String {
    let all: Vec<&Metrics> = columns.iter().map(|c| c.1).collect();
    let rows = rows(&all);
    let label_w = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    let unit_w = rows.iter().map(|r| r.1.chars().count()).max().unwrap_or(0);
    let col_w: Vec<usize> = (0..columns.len())
        .map(|c| {
            rows.iter()
                .map(|r| r.2[c].chars().count())
                .chain(std::iter::once(columns[c].0.chars().count()))
                .max()
                .unwrap_or(0)
        })
        .collect();
    let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(s.chars().count())));
    let lpad =
        |s: &str, w: usize| format!("{}{s}", " ".repeat(w.saturating_sub(s.chars().count())));
    let mut out = String::new();
    let _ = write!(out, "{}  {}", pad("metric", label_w), pad("unit", unit_w));
    for (c, (name, _)) in columns.iter().enumerate() {
        let _ = write!(out, "  {}", lpad(name, col_w[c]));
    }
    out.push('\n');
    for (label, unit, values) in &rows {
        let _ = write!(out, "{}  {}", pad(label, label_w), pad(unit, unit_w));
        for (c, v) in values.iter().enumerate() {
            let _ = write!(out, "  {}", lpad(v, col_w[c]));
        }
        out.push('\n');
    }
    out
}

/// Table of one trajectory.
pub fn table(metrics: &Metrics) -> String {
    comparison_table(&[("value", metrics)])
}
