//! `uv_print demo`: the paper's experiment end to end on the shipped windshield part —
//! import, plan with every method, evaluate each with the same evaluator, print one table
//! like the paper's Table 4 / Figs. 11, 13, 17 beside the paper's own figures, and write
//! a report folder (report.md, report.html, table.csv, table.json, PNG figures).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use uv_methods::{MethodId, Planner as _, PolicyFiles, Registry};
use uv_metrics::metrics::{Evaluation, Evaluator, Metrics};
use uv_metrics::plot::{write_figures, Run};
use uv_planning::PlannerConfig;
use uv_toolpath::{import_file, ImportParams, RefFrame, ReferencePath};

use crate::demo_compare::Comparison;
use crate::plan_rl::learned_planner;
use crate::robot_args::RobotArgs;

#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Report folder.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// CNC file to print (default: the shipped windshield G-code).
    #[arg(long, value_name = "FILE")]
    pub cnc: Option<PathBuf>,
    /// Planner parameters (default: params/planner.yaml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Small GA/PSO budgets (a smoke run, e.g. for tests).
    #[arg(long)]
    pub quick: bool,
    #[command(flatten)]
    pub robot: RobotArgs,
}

/// The paper's reported figures (Table 4, Fig. 11), by method.
struct PaperRow {
    method: &'static str,
    max_error_mm: Option<f64>,
    mse: Option<[f64; 3]>,
}

const PAPER: &[PaperRow] = &[
    PaperRow {
        method: "move",
        max_error_mm: Some(9.01),
        mse: Some([1231.129, 1672.257, 1560.586]),
    },
    // The paper's text: "The maximum errors for the PSO and GA algorithms are 2.29 mm and
    // 1.89 mm, respectively".
    PaperRow {
        method: "pso",
        max_error_mm: Some(2.29),
        mse: Some([55.436, 7.987, 3.138]),
    },
    PaperRow {
        method: "ga",
        max_error_mm: Some(1.89),
        mse: Some([51.443, 5.533, 8.249]),
    },
    PaperRow {
        method: "gail-sac",
        max_error_mm: Some(0.63),
        mse: Some([40.025, 4.877, 4.771]),
    },
    PaperRow {
        method: "optimal",
        max_error_mm: None,
        mse: None,
    },
];

#[derive(Serialize)]
struct Row {
    method: String,
    plan_ms: f64,
    max_position_error_mm: f64,
    /// Over the print points only (swaths without lead-ins/outs and links).
    max_print_position_error_mm: Option<f64>,
    mse_mm2: [f64; 3],
    max_error_mm: [f64; 3],
    max_orientation_error_deg: f64,
    joint_velocity_std: [f64; 6],
    joint_velocity_change_std: [f64; 6],
    cartesian_velocity_variation_std: [f64; 3],
    tcp_speed_cv: Option<f64>,
    max_joint_speed_ratio: f64,
    max_joint_accel_ratio: Option<f64>,
    duration_s: f64,
    points_with_issues: usize,
    paper_max_error_mm: Option<f64>,
    paper_mse_mm2: Option<[f64; 3]>,
}

fn default_cnc() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../uv_toolpath/tests/fixtures/windshield/windshield.nc")
}

/// Runs `uv_print demo`: imports the part, plans and evaluates it with every classical
/// method and every learned one that has a policy, draws the figures and writes the
/// report folder.
pub fn run(a: &DemoArgs) -> anyhow::Result<()> {
    let t_all = Instant::now();
    let robot = a.robot.load()?;
    let tcp = robot.frame("tcp")?;
    let cnc = a.cnc.clone().unwrap_or_else(default_cnc);
    let cfg = demo_config(a)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;

    eprintln!("[demo] importing {}", cnc.display());
    let imported = import_file(&cnc, None, &ImportParams::default(), RefFrame::BaseLink)
        .with_context(|| format!("importing {}", cnc.display()))?;
    let reference = imported.reference;
    reference.save(&a.out.join("ref.json"))?;
    let evaluator = Evaluator::new(&robot, tcp, &reference)?;

    let demo = Demo {
        out: &a.out,
        robot: &robot,
        tcp,
        reference: &reference,
        cfg: &cfg,
        evaluator: &evaluator,
    };
    let mut results = Results::default();
    demo.classical_methods(&mut results)?;
    demo.learned_methods(&mut results)?;
    let mut figures = demo.figures(&results.evaluations, &mut results.notes)?;
    let comparison = crate::demo_compare::comparison(
        &uv_methods::policies_dir().join("compare"),
        &a.out.join("figures"),
        &mut results.notes,
    )?;
    figures.extend(comparison.figures.iter().cloned());

    write_reports(&a.out, &cnc, &results, &comparison, &figures)?;
    eprintln!(
        "[demo] done in {:.1} s: {}",
        t_all.elapsed().as_secs_f64(),
        a.out.join("report.html").display()
    );
    Ok(())
}

/// The planner parameters: `--params` (or params/planner.yaml), with 3 GA generations
/// and 3 PSO iterations under `--quick`.
fn demo_config(a: &DemoArgs) -> anyhow::Result<PlannerConfig> {
    let mut cfg = PlannerConfig::from_yaml_file(
        &a.params.clone().unwrap_or_else(PlannerConfig::default_path),
    )?;
    if a.quick {
        cfg.ga.generations = 3;
        cfg.pso.iterations = 3;
    }
    Ok(cfg)
}

/// What the demo plans with and writes to: the report folder, the robot and its tool
/// frame, the imported part, the planner parameters and the one evaluator of all methods.
struct Demo<'a> {
    out: &'a Path,
    robot: &'a uv_kinematics::Robot,
    tcp: uv_kinematics::FrameId,
    reference: &'a ReferencePath,
    cfg: &'a PlannerConfig,
    evaluator: &'a Evaluator<'a>,
}

/// What the methods gave so far: the evaluations drawn in the figures (in plot order),
/// the table rows and the notes.
#[derive(Default)]
struct Results {
    evaluations: Vec<(String, Evaluation)>,
    rows: Vec<Row>,
    notes: Vec<String>,
}

impl Demo<'_> {
    /// Plans with each classical method of the registry (uv_methods), in registry order,
    /// saves and evaluates each plan; all of them go into the figures.
    fn classical_methods(&self, results: &mut Results) -> anyhow::Result<()> {
        let methods: Vec<MethodId> = MethodId::ALL
            .into_iter()
            .filter(|m| !m.is_learned())
            .collect();
        for (i, m) in methods.iter().enumerate() {
            eprintln!(
                "[demo] ({}/{}) planning with {} …",
                i + 1,
                methods.len(),
                m.name()
            );
            let t0 = Instant::now();
            let planner = Registry::with(&[*m], &PolicyFiles::default());
            let p = planner
                .plan(m.name(), self.robot, self.tcp, self.reference, self.cfg)
                .with_context(|| format!("planning with {}", m.name()))?;
            let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
            let ev = self.record(*m, m.name(), &p, plan_ms, results)?;
            eprintln!(
                "[demo]     {} in {:.0} ms: max error {:.3} mm, TCP speed CV {}",
                m.name(),
                plan_ms,
                ev.metrics.max_position_error_mm,
                ev.metrics
                    .tcp_speed_cv
                    .map_or("-".into(), |v| format!("{v:.4}"))
            );
            results.evaluations.push((m.name().to_string(), ev));
        }
        Ok(())
    }

    /// Saves `m`'s plan as `OUT/traj_<method>.json`, evaluates it and adds its table row
    /// (labelled `label`) and notes to `results`; returns the evaluation.
    fn record(
        &self,
        m: MethodId,
        label: &str,
        p: &uv_planning::Plan,
        plan_ms: f64,
        results: &mut Results,
    ) -> anyhow::Result<Evaluation> {
        let (row, ev) = save_and_evaluate(
            self.out,
            m,
            label,
            p,
            plan_ms,
            self.evaluator,
            &mut results.notes,
        )?;
        results.rows.push(row);
        Ok(ev)
    }

    /// Plans with each learned method that has a policy (see [`learned_policy`]), saves
    /// and evaluates each plan. A shipped policy's plan goes into the figures after the
    /// classical ones unless it strays over [`PLOT_MAX_ERROR_MM`]; an experimental one
    /// (or a straying one) is in the table only, with a note.
    fn learned_methods(&self, results: &mut Results) -> anyhow::Result<()> {
        let mut plotted = results.evaluations.len();
        for m in [MethodId::Sac, MethodId::Bc, MethodId::GailSac] {
            let Some((policy, label)) = learned_policy(m, &mut results.notes) else {
                continue;
            };
            eprintln!("[demo] planning with {label} ({}) …", policy.display());
            let t0 = Instant::now();
            let p = learned_planner(m, Some(&policy), None)?.plan(
                self.robot,
                self.tcp,
                self.reference,
                self.cfg,
            )?;
            let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
            let ev = self.record(m, &label, &p, plan_ms, results)?;
            eprintln!(
                "[demo]     {label} in {plan_ms:.0} ms: max error {:.3} mm",
                ev.metrics.max_position_error_mm
            );
            let err_mm = ev.metrics.max_position_error_mm;
            if label == m.name() && err_mm <= PLOT_MAX_ERROR_MM {
                results.evaluations.insert(plotted, (label, ev));
                plotted += 1;
            } else {
                results.notes.push(format!(
                    "{label}: in the table only (max error {err_mm:.0} mm would swamp the figures; they show the other methods)"
                ));
            }
        }
        Ok(())
    }

    /// The figures in `OUT/figures`: the paths of `evaluations` against the reference,
    /// then the training curves; their paths (missing logs noted in `notes`).
    fn figures(
        &self,
        evaluations: &[(String, Evaluation)],
        notes: &mut Vec<String>,
    ) -> anyhow::Result<Vec<PathBuf>> {
        eprintln!("[demo] writing figures");
        let runs: Vec<Run<'_>> = evaluations
            .iter()
            .map(|(n, e)| Run {
                name: n,
                evaluation: e,
            })
            .collect();
        let mut figures = write_figures(
            &self.out.join("figures"),
            self.evaluator.reference_in_base_m(),
            &runs,
        )?;
        figures.extend(training_figures(&self.out.join("figures"), notes)?);
        Ok(figures)
    }
}

/// The policy of learned method `m` and its label: the shipped policy (labelled with the
/// method's name), else `experimental/<stem>_v0.safetensors` beside it (labelled
/// "(experimental)"); `None` when the method takes no policy, or (with a note in `notes`)
/// when neither file exists.
fn learned_policy(m: MethodId, notes: &mut Vec<String>) -> Option<(PathBuf, String)> {
    let shipped = m.default_policy()?;
    let stem = shipped
        .file_stem()
        .and_then(|f| f.to_str())
        .unwrap_or("")
        .to_string();
    let experimental = shipped.parent().map(|d| {
        d.join("experimental")
            .join(format!("{stem}_v0.safetensors"))
    });
    if shipped.exists() {
        Some((shipped, m.name().to_string()))
    } else if let Some(e) = experimental.filter(|e| e.exists()) {
        Some((e, format!("{} (experimental)", m.name())))
    } else {
        notes.push(format!(
            "{}: not run — no trained policy ships with the repository yet (issue 6)",
            m.name()
        ));
        None
    }
}

/// A learned method whose path strays further than this (mm) is reported in the table only:
/// drawn beside sub-millimetre paths it would flatten every other curve.
const PLOT_MAX_ERROR_MM: f64 = 100.0;

/// The training runs behind the shipped policies: `policies/training/<run>.csv` (each
/// run's `rewards.csv`), one figure per environment like the paper's Figs. 7 and 9.
const TRAINING_FIGURES: [(&str, &str, usize, &[&str]); 2] = [
    (
        "fig07_reacher_rewards.png",
        "Reacher (paper Fig. 7): episode reward",
        20,
        &[
            "reacher_sac",
            "reacher_her_sac",
            "reacher_bc_sac",
            "reacher_gail_sac",
        ],
    ),
    (
        "fig09_print_rewards.png",
        "printing MDP, windshield (paper Fig. 9): episode reward",
        200,
        &["windshield_sac", "windshield_bc_sac", "windshield_gail_sac"],
    ),
];

/// Save method `m`'s plan as `traj_<name>.json` in `out` and evaluate it: its table row
/// (labelled `label`) and evaluation; its notes go to `notes`.
fn save_and_evaluate(
    out: &Path,
    m: MethodId,
    label: &str,
    p: &uv_planning::Plan,
    plan_ms: f64,
    evaluator: &Evaluator,
    notes: &mut Vec<String>,
) -> anyhow::Result<(Row, Evaluation)> {
    let traj_path = out.join(format!("traj_{}.json", m.name()));
    p.trajectory.save(&traj_path)?;
    let ev = evaluator.evaluate(&p.trajectory, &traj_path.display().to_string())?;
    for n in &p.notes {
        notes.push(format!("{label}: {n}"));
    }
    let paper = PAPER.iter().find(|r| r.method == m.name());
    let r = row(label, plan_ms, &ev.metrics, p.diagnostics.len(), paper);
    Ok((r, ev))
}

/// The table on stdout with the algorithm comparison and the notes, and `table.json`,
/// `table.csv`, `compare.json`, `report.md` and `report.html` in `out` (figures linked
/// relative to it).
fn write_reports(
    out: &Path,
    cnc: &Path,
    results: &Results,
    comparison: &Comparison,
    figures: &[PathBuf],
) -> anyhow::Result<()> {
    let (rows, notes) = (&results.rows[..], &results.notes[..]);
    let table = text_table(rows);
    println!("{table}");
    print!("{}", crate::demo_compare::markdown(comparison));
    for n in notes {
        println!("note: {n}");
    }
    std::fs::write(out.join("table.json"), serde_json::to_string_pretty(rows)?)?;
    std::fs::write(out.join("table.csv"), csv_table(rows))?;
    let compare_json = out.join("compare.json");
    std::fs::write(
        &compare_json,
        serde_json::to_string_pretty(&comparison.rows)?,
    )
    .with_context(|| format!("writing {}", compare_json.display()))?;
    let rel: Vec<String> = figures
        .iter()
        .filter_map(|f| f.strip_prefix(out).ok().map(|p| p.display().to_string()))
        .collect();
    std::fs::write(
        out.join("report.md"),
        markdown(cnc, rows, comparison, notes, &rel),
    )?;
    std::fs::write(
        out.join("report.html"),
        html(cnc, rows, comparison, notes, &rel),
    )?;
    Ok(())
}

fn training_figures(dir: &Path, notes: &mut Vec<String>) -> anyhow::Result<Vec<PathBuf>> {
    let training = uv_methods::policies_dir().join("training");
    let mut out = Vec::new();
    for (file, title, window, runs) in TRAINING_FIGURES {
        let mut curves = Vec::new();
        for run in runs {
            let csv = training.join(format!("{run}.csv"));
            if !csv.exists() {
                notes.push(format!("{file}: no training log {} shipped", csv.display()));
                continue;
            }
            let rows = uv_rl::train::read_csv(&csv)
                .with_context(|| format!("reading training log {}", csv.display()))?;
            curves.push(uv_rl::plot::Curve {
                label: run.replace('_', " "),
                points: rows.iter().map(|r| (r.0, r.1)).collect(),
            });
        }
        if curves.is_empty() {
            continue;
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(file);
        uv_rl::plot::reward_curves(&path, title, &curves, window)
            .with_context(|| format!("drawing {}", path.display()))?;
        out.push(path);
    }
    Ok(out)
}

fn row(
    method: &str,
    plan_ms: f64,
    mt: &Metrics,
    points_with_issues: usize,
    paper: Option<&PaperRow>,
) -> Row {
    Row {
        method: method.into(),
        plan_ms,
        max_position_error_mm: mt.max_position_error_mm,
        max_print_position_error_mm: mt.max_print_position_error_mm,
        mse_mm2: [mt.mse_mm2.xz, mt.mse_mm2.xy, mt.mse_mm2.yz],
        max_error_mm: [mt.max_error_mm.xz, mt.max_error_mm.xy, mt.max_error_mm.yz],
        max_orientation_error_deg: mt.max_orientation_error_deg,
        joint_velocity_std: mt.joint_velocity_std,
        joint_velocity_change_std: mt.joint_velocity_change_std,
        cartesian_velocity_variation_std: [
            mt.cartesian_velocity_variation_std.x,
            mt.cartesian_velocity_variation_std.y,
            mt.cartesian_velocity_variation_std.z,
        ],
        tcp_speed_cv: mt.tcp_speed_cv,
        max_joint_speed_ratio: mt.max_joint_speed_ratio,
        max_joint_accel_ratio: mt.max_joint_accel_ratio,
        duration_s: mt.duration_s,
        points_with_issues,
        paper_max_error_mm: paper.and_then(|r| r.max_error_mm),
        paper_mse_mm2: paper.and_then(|r| r.mse),
    }
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.prec$}"))
}

const COLUMNS: usize = 15;

const HEADERS: [&str; COLUMNS] = [
    "method",
    "max err mm",
    "print max err",
    "paper max err",
    "MSE XZ",
    "MSE XY",
    "MSE YZ",
    "paper MSE XZ/XY/YZ",
    "max orient deg",
    "A2 vel-change std",
    "TCP var std x/y/z mm/s²",
    "speed CV",
    "joint speed/lim",
    "joint accel/lim",
    "plan ms",
];

fn cells(r: &Row) -> [String; COLUMNS] {
    [
        r.method.clone(),
        format!("{:.4}", r.max_position_error_mm),
        opt(r.max_print_position_error_mm, 4),
        opt(r.paper_max_error_mm, 2),
        format!("{:.4}", r.mse_mm2[0]),
        format!("{:.4}", r.mse_mm2[1]),
        format!("{:.4}", r.mse_mm2[2]),
        r.paper_mse_mm2.map_or("-".into(), |m| {
            format!("{:.1}/{:.1}/{:.1}", m[0], m[1], m[2])
        }),
        format!("{:.3}", r.max_orientation_error_deg),
        format!("{:.5}", r.joint_velocity_change_std[1]),
        format!(
            "{:.0}/{:.0}/{:.0}",
            r.cartesian_velocity_variation_std[0],
            r.cartesian_velocity_variation_std[1],
            r.cartesian_velocity_variation_std[2]
        ),
        opt(r.tcp_speed_cv, 4),
        format!("{:.3}", r.max_joint_speed_ratio),
        opt(r.max_joint_accel_ratio, 3),
        format!("{:.0}", r.plan_ms),
    ]
}

fn text_table(rows: &[Row]) -> String {
    let all: Vec<[String; COLUMNS]> = rows.iter().map(cells).collect();
    let widths: Vec<usize> = (0..COLUMNS)
        .map(|c| {
            all.iter()
                .map(|r| r[c].chars().count())
                .chain([HEADERS[c].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut s = String::new();
    let line = |cols: Vec<&str>| -> String {
        cols.iter()
            .enumerate()
            .map(|(i, c)| format!("{c:>w$}", w = widths[i]))
            .collect::<Vec<_>>()
            .join("  ")
    };
    let _ = writeln!(s, "{}", line(HEADERS.to_vec()));
    for r in &all {
        let _ = writeln!(s, "{}", line(r.iter().map(String::as_str).collect()));
    }
    s
}

fn csv_table(rows: &[Row]) -> String {
    let mut s = HEADERS.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(
            &cells(r)
                .iter()
                .map(|c| c.replace(',', ";"))
                .collect::<Vec<_>>()
                .join(","),
        );
        s.push('\n');
    }
    s
}

fn markdown(
    cnc: &Path,
    rows: &[Row],
    comparison: &Comparison,
    notes: &[String],
    figures: &[String],
) -> String {
    let mut s = format!("# uv_print demo\n\nPart: `{}`. Every method evaluated by the same evaluator (`uv_metrics`).\n\n", cnc.display());
    s.push_str(&markdown_table(&HEADERS, rows.iter().map(cells)));
    s.push_str(&crate::demo_compare::markdown(comparison));
    s.push_str("\n## Notes\n\n");
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
    s.push_str("\n## Figures\n\n");
    for f in figures {
        let _ = writeln!(s, "![{f}]({f})\n");
    }
    s
}

/// A markdown table: the header row, its rule, then one line per row of cells.
pub(crate) fn markdown_table<const N: usize>(
    headers: &[&str; N],
    rows: impl Iterator<Item = [String; N]>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", headers.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(N));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

/// An HTML table of escaped cells: the header row, then the rows.
fn html_table<const N: usize>(
    headers: &[&str; N],
    rows: impl Iterator<Item = [String; N]>,
) -> String {
    let mut s = String::from("<table><tr>");
    for h in headers {
        let _ = write!(s, "<th>{}</th>", html_escape(h));
    }
    s.push_str("</tr>");
    for r in rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{}</td>", html_escape(&c));
        }
        s.push_str("</tr>");
    }
    s.push_str("</table>");
    s
}

fn html_escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn html(
    cnc: &Path,
    rows: &[Row],
    comparison: &Comparison,
    notes: &[String],
    figures: &[String],
) -> String {
    let mut s = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>uv_print demo</title>\
         <style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}\
         td,th{border:1px solid #999;padding:3px 6px;text-align:right}img{max-width:100%}</style></head><body>",
    );
    let _ = write!(
        s,
        "<h1>uv_print demo</h1><p>Part: <code>{}</code></p>",
        html_escape(&cnc.display().to_string())
    );
    s.push_str(&html_table(&HEADERS, rows.iter().map(cells)));
    if !comparison.rows.is_empty() {
        let _ = write!(
            s,
            "<h2>Algorithm comparison (paper Table 3)</h2><p>{}</p>",
            html_escape(&crate::demo_compare::legend())
        );
        s.push_str(&html_table(
            &crate::demo_compare::HEADERS,
            comparison.rows.iter().map(crate::demo_compare::cells),
        ));
    }
    s.push_str("<h2>Notes</h2><ul>");
    for n in notes {
        let _ = write!(s, "<li>{}</li>", html_escape(n));
    }
    s.push_str("</ul><h2>Figures</h2>");
    for f in figures {
        let _ = write!(s, "<p><img src=\"{0}\" alt=\"{0}\"></p>", html_escape(f));
    }
    s.push_str("</body></html>\n");
    s
}
