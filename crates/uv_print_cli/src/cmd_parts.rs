//! `uv_print parts`: the whole chain over the parts corpus (`parts/`, uv_toolpath::corpus,
//! plus the shipped windshield): import → plan (each method) → check against the reference
//! → the bridge's stream check, every part at its default placement and one other. One
//! row per part, placement and method in `OUT/table.md` and `OUT/table.json`; the imported
//! references and the plans stay in `OUT/<part>/<placement>/`.
//!
//! Every method is timed within the joint limits (`--timing within-limits` of `plan`, the
//! print-grade parameterization), so that the stream check means the same for all of them.
//! "print speed" is the slowest swath's held speed (the least TCP speed over the interior
//! points of any print run), "limited by" the print-grade planner's note on the first
//! swath that could not hold the requested speed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context as _;
use serde::Serialize;
use uv_core::JointTrajectory;
use uv_planning::{PlannerConfig, TimingMode};
use uv_rsi::{Session, StreamConfig};
use uv_toolpath::corpus::{corpus, default_placement, Expect};
use uv_toolpath::params::PlacementParams;
use uv_toolpath::{ImportParams, RefFrame, ReferencePath};

use crate::cmd_plan::PlanMethodArg;
use crate::robot_args::RobotArgs;

#[derive(clap::Args, Debug)]
pub struct PartsArgs {
    /// Output directory: table.md, table.json and per part and placement the reference
    /// and the plans.
    #[arg(long, value_name = "DIR", default_value = "parts_out")]
    pub out: PathBuf,
    /// The corpus directory (default: the repository's parts/).
    #[arg(long, value_name = "DIR")]
    pub parts: Option<PathBuf>,
    /// Methods, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "optimal,move,gail-sac"
    )]
    pub methods: Vec<PlanMethodArg>,
    /// Only these parts (comma-separated names; default: all).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Planner parameters (default: the repository's params/planner.yaml).
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    #[command(flatten)]
    pub robot: RobotArgs,
}

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub part: String,
    pub placement: &'static str,
    pub expect: &'static str,
    pub method: String,
    /// Reference points.
    pub points: usize,
    /// Print runs of the reference.
    pub print_runs: usize,
    /// Largest TCP position error (FK of the plan against the reference), mm.
    pub max_error_mm: Option<f64>,
    /// Largest error over the print points only, mm.
    pub max_print_error_mm: Option<f64>,
    /// The slowest swath's held speed, mm/s.
    pub print_speed_mm_s: Option<f64>,
    /// Swaths below the requested speed.
    pub slow_swaths: usize,
    /// What limits the first slow swath (print-grade planner).
    pub limited_by: String,
    /// Duration of the plan, s.
    pub job_s: Option<f64>,
    /// Points with a defect (out of reach, no continuous branch, off the path, speed not
    /// held at a print point).
    pub points_with_issues: usize,
    /// The bridge's stream check.
    pub accepted: bool,
    /// Refusal of the planner or the bridge, or the first issue.
    pub reason: String,
    /// Wall time of planning, ms (not compared by the golden test).
    pub plan_ms: f64,
}

impl Row {
    /// Print-grade as issue 17 defines it: ≤ 0.021 mm, no issues, accepted.
    pub fn print_grade(&self) -> bool {
        self.max_error_mm.is_some_and(|e| e <= 0.021)
            && self.points_with_issues == 0
            && self.accepted
    }
}

pub(crate) struct Case {
    pub(crate) part: String,
    pub(crate) program: PathBuf,
    pub(crate) params: ImportParams,
    pub(crate) placement: &'static str,
    pub(crate) expect: Expect,
    stream: StreamConfig,
}

pub(crate) fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The cases: every corpus part (and the windshield) at both placements.
pub(crate) fn cases(parts_dir: &Path, only: &[String]) -> anyhow::Result<Vec<Case>> {
    let mut out = Vec::new();
    let windshield_params = ImportParams::load(&repo().join("params/toolpath.yaml"))?;
    let windshield = repo().join("crates/uv_toolpath/tests/fixtures/windshield/windshield.nc");
    let mut windshield_other = windshield_params.clone();
    windshield_other.base_from_workpiece = PlacementParams {
        position_m: [1.6, 0.3, 0.75],
        rpy_deg: [0.0, 0.0, 70.0],
    };
    for (placement, params) in [("default", windshield_params), ("other", windshield_other)] {
        out.push(Case {
            part: "windshield".into(),
            program: windshield.clone(),
            params,
            placement,
            expect: Expect::Printable,
            stream: StreamConfig::default(),
        });
    }
    for part in corpus() {
        let dir = parts_dir.join(part.name);
        let program = dir.join(format!("{}.{}", part.name, part.file.extension()));
        let stream = {
            let f = dir.join("rsi_stream.yaml");
            if f.is_file() {
                StreamConfig::load(&f)?
            } else {
                StreamConfig::default()
            }
        };
        for (placement, file, expect) in [
            ("default", "toolpath.yaml", Expect::Printable),
            ("other", "toolpath_alt.yaml", part.other_expect),
        ] {
            let params = ImportParams::load(&dir.join(file))?;
            debug_assert!(
                placement != "default" || params.base_from_workpiece == default_placement(&part)
            );
            out.push(Case {
                part: part.name.to_owned(),
                program: program.clone(),
                params,
                placement,
                expect,
                stream: stream.clone(),
            });
        }
    }
    out.retain(|c| only.is_empty() || only.contains(&c.part));
    Ok(out)
}

/// (first, last) of each print run.
fn runs(reference: &ReferencePath) -> Vec<(usize, usize)> {
    let print: Vec<bool> = reference.points.iter().map(|p| p.print).collect();
    uv_planning::timing::swath_ranges(&print)
}

/// The slowest held swath speed and the number of swaths below `requested`.
fn swath_speeds(
    reference: &ReferencePath,
    traj: &JointTrajectory,
    requested_mm_s: f64,
    tolerance: f64,
) -> (Option<f64>, usize) {
    let held: Vec<f64> = uv_planning::swath_speeds(reference, traj)
        .iter()
        .filter_map(|sw| sw.speed_mm_s)
        .collect();
    let slow = held
        .iter()
        .filter(|&&v| v < requested_mm_s * (1.0 - tolerance))
        .count();
    (held.iter().copied().reduce(f64::min), slow)
}

/// Runs `uv_print parts`: every case with every method, then `table.json`, `table.md`
/// and the table on stdout.
pub fn run(a: &PartsArgs) -> anyhow::Result<()> {
    let robot = a.robot.load()?;
    let tcp = robot.frame("tcp")?;
    let cfg_path = a.params.clone().unwrap_or_else(PlannerConfig::default_path);
    let mut cfg = PlannerConfig::from_yaml_file(&cfg_path)?;
    cfg.common.timing = TimingMode::WithinLimits;
    let parts_dir = a.parts.clone().unwrap_or_else(|| repo().join("parts"));
    let cases = cases(&parts_dir, &a.only)?;
    anyhow::ensure!(!cases.is_empty(), "no part matches --only {:?}", a.only);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut rows = Vec::new();
    for case in &cases {
        let dir = a.out.join(&case.part).join(case.placement);
        std::fs::create_dir_all(&dir)?;
        let imported =
            uv_toolpath::import_file(&case.program, None, &case.params, RefFrame::BaseLink)?;
        let reference = imported.reference;
        reference.save(&dir.join("ref.json"))?;
        let (intake, limits) = crate::cmd_stream::robot_intake(&robot, &case.stream)?;
        let case_run = CaseRun {
            robot: &robot,
            tcp,
            cfg: &cfg,
            case,
            reference: &reference,
            intake: &intake,
            limits,
            dir: &dir,
        };
        for &method in &a.methods {
            rows.push(case_run.row(method)?);
        }
    }
    let json = serde_json::to_string_pretty(&rows)?;
    std::fs::write(a.out.join("table.json"), json + "\n")?;
    std::fs::write(a.out.join("table.md"), markdown(&rows, &cfg))?;
    println!("{}", markdown(&rows, &cfg));
    Ok(())
}

/// One case (part and placement), imported, with what its methods are planned and
/// checked with.
struct CaseRun<'a> {
    robot: &'a uv_kinematics::Robot,
    tcp: uv_kinematics::FrameId,
    cfg: &'a PlannerConfig,
    case: &'a Case,
    reference: &'a ReferencePath,
    intake: &'a uv_rsi::Intake,
    limits: uv_rsi::JointLimits,
    /// `OUT/<part>/<placement>/`, where the plans go.
    dir: &'a Path,
}

impl CaseRun<'_> {
    /// The table row of `method`: planned (the plan saved as `<method>.json`), checked
    /// against the reference and by the bridge's stream check, logged on stderr. A
    /// planner's refusal is the row's reason, not an error.
    fn row(&self, method: PlanMethodArg) -> anyhow::Result<Row> {
        let name = method.name();
        let mut row = self.unplanned_row(name.clone());
        let t0 = Instant::now();
        let planned = plan_one(self.robot, self.tcp, self.reference, method, self.cfg);
        row.plan_ms = t0.elapsed().as_secs_f64() * 1e3;
        let (traj, diagnostics, notes) = match planned {
            Ok(p) => p,
            Err(e) => {
                row.reason = format!("{e:#}");
                eprintln!(
                    "parts: {} {} {name}: {}",
                    self.case.part, self.case.placement, row.reason
                );
                return Ok(row);
            }
        };
        traj.save(&self.dir.join(format!("{name}.json")))?;
        self.measure(&mut row, &traj, &notes);
        let defects = uv_planning::summarize_defects(
            self.reference,
            &diagnostics,
            uv_planning::PointIssue::is_defect,
        );
        row.points_with_issues = defects.as_ref().map_or(0, |d| d.count);
        self.stream_check(&mut row, &traj)?;
        if let Some(d) = defects {
            let first = format!("point {}: {}", d.first, d.what);
            row.reason = if row.reason.is_empty() {
                first
            } else {
                format!("{first}; {}", row.reason)
            };
        }
        eprintln!(
            "parts: {} {} {name}: {} points, max error {:.4} mm, print speed {:.1} mm/s, {} issues, {}",
            self.case.part,
            self.case.placement,
            row.points,
            row.max_error_mm.unwrap_or(f64::NAN),
            row.print_speed_mm_s.unwrap_or(f64::NAN),
            row.points_with_issues,
            if row.accepted { "accepted" } else { "refused" }
        );
        Ok(row)
    }

    /// The row of method `method` before planning: the case and the reference's figures,
    /// nothing measured, not accepted.
    fn unplanned_row(&self, method: String) -> Row {
        Row {
            part: self.case.part.clone(),
            placement: self.case.placement,
            expect: match self.case.expect {
                Expect::Printable => "printable",
                Expect::Unreachable => "unreachable",
            },
            method,
            points: self.reference.points.len(),
            print_runs: runs(self.reference).len(),
            max_error_mm: None,
            max_print_error_mm: None,
            print_speed_mm_s: None,
            slow_swaths: 0,
            limited_by: String::new(),
            job_s: None,
            points_with_issues: 0,
            accepted: false,
            reason: String::new(),
            plan_ms: 0.0,
        }
    }

    /// The plan `traj`'s figures into `row`: position errors (all points and print points,
    /// mm), held swath speeds (mm/s), what limited the first slow swath (from the planner's
    /// `notes`) and the job's duration (s).
    fn measure(&self, row: &mut Row, traj: &JointTrajectory, notes: &[String]) {
        // one forward-kinematics pass for both figures
        let errors = uv_planning::position_errors_mm(self.robot, self.tcp, self.reference, traj);
        row.max_error_mm = errors.iter().copied().reduce(f64::max);
        row.max_print_error_mm = errors
            .iter()
            .zip(&self.reference.points)
            .filter(|(_, r)| r.print)
            .map(|(e, _)| *e)
            .reduce(f64::max);
        let (speed, slow) = swath_speeds(
            self.reference,
            traj,
            self.cfg.common.print_speed_mm_s,
            self.cfg.optimal.speed_hold_tolerance,
        );
        row.print_speed_mm_s = speed;
        row.slow_swaths = slow;
        row.limited_by = notes
            .iter()
            .find_map(|n| n.split_once(", limited by ").map(|(_, why)| why.to_owned()))
            .unwrap_or_default();
        row.job_s = traj.points.last().map(|p| p.t_s);
    }

    /// The bridge's stream check of `traj` (with the case's stream parameters) into
    /// `row`: accepted, or the refusal as its reason.
    fn stream_check(&self, row: &mut Row, traj: &JointTrajectory) -> anyhow::Result<()> {
        let session = Session::new(self.case.stream.session_config(self.limits))
            .context("stream parameters")?;
        match crate::cmd_stream::check_trajectory(session, self.intake, traj)? {
            Ok(_) => row.accepted = true,
            Err(reason) => row.reason = format!("stream check: {reason}"),
        }
        Ok(())
    }
}

type Planned = (
    JointTrajectory,
    Vec<uv_planning::PointDiagnostic>,
    Vec<String>,
);

fn plan_one(
    robot: &uv_kinematics::Robot,
    tcp: uv_kinematics::FrameId,
    reference: &ReferencePath,
    method: PlanMethodArg,
    cfg: &PlannerConfig,
) -> anyhow::Result<Planned> {
    let p = match method.planner(None, None)?.plan(robot, tcp, reference, cfg) {
        Ok(p) => p,
        // the table's method column names the method already
        Err(uv_methods::MethodError::Plan { error, .. }) => return Err(error.into()),
        Err(e) => return Err(e.into()),
    };
    Ok((p.trajectory, p.diagnostics, p.notes))
}

fn cell(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.decimals$}"))
}

/// The table as markdown.
pub fn markdown(rows: &[Row], cfg: &PlannerConfig) -> String {
    let mut s = format!(
        "Requested print speed {:.0} mm/s; every method timed within the joint limits; \
         print-grade = max error ≤ 0.021 mm, 0 points with issues, accepted by the stream check.\n\n\
         | part | placement | method | points | print runs | max error mm (print) | print speed mm/s | limited by | job s | issues | accepted | print-grade | plan ms | reason |\n\
         |---|---|---|---:|---:|---|---:|---|---:|---:|---|---|---:|---|\n",
        cfg.common.print_speed_mm_s
    );
    for r in rows {
        let slow = if r.slow_swaths > 0 {
            format!(" ({} slow)", r.slow_swaths)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "| {} | {}{} | {} | {} | {} | {} ({}) | {}{slow} | {} | {} | {} | {} | {} | {:.0} | {} |\n",
            r.part,
            r.placement,
            if r.expect == "unreachable" { " (out of reach)" } else { "" },
            r.method,
            r.points,
            r.print_runs,
            cell(r.max_error_mm, 4),
            cell(r.max_print_error_mm, 4),
            cell(r.print_speed_mm_s, 1),
            if r.limited_by.is_empty() { "—" } else { &r.limited_by },
            cell(r.job_s, 1),
            r.points_with_issues,
            if r.accepted { "yes" } else { "no" },
            if r.print_grade() { "yes" } else { "no" },
            r.plan_ms,
            r.reason.replace('|', "/"),
        ));
    }
    s
}
