//! Scaling of the evaluator (issue 19 item 5): time and peak memory of
//! [`Evaluator::new`] + [`Evaluator::evaluate`] at 10k, 100k and 400k points, on-path and
//! off-path.
//!
//! `cargo run --release -p uv_metrics --example scale [-- SIZES] [--write DIR]`
//! (SIZES: comma-separated point counts, default `10000,100000,400000`).
//!
//! The reference is the sample windshield's surface ([`WindshieldSpec`]) rastered with
//! swaths 2.6 mm apart (one-way, each with its lead-in, lead-out and link over the part),
//! imported with `params/toolpath.yaml` (3 mm resampling, 0.5° rotation steps): the
//! 600 × 400 mm part (154 swaths) gives about 160k points; for SIZE points the part is
//! narrowed (fewer swaths) or lengthened (longer swaths). The *on-path* trajectory is IK point by point (the solution
//! nearest to the previous one, one sample per reference point, `ref_index` set); the
//! *off-path* one is the same with every joint perturbed by 2 mrad
//! (`0.002·sin(0.37 k + 1.3 j)`, 2–5 mm off the path: every nearest-point query then
//! needs the full search), the *far-off* one by 0.1 rad (up to 220–270 mm off: the case
//! that was quadratic, see [`uv_metrics::polyline`]). Each case runs in a child process of its own, so that the
//! reported peak (VmHWM of /proc/self/status) is that case's: the reference, the
//! trajectory, the evaluator and the evaluation together. With `--write DIR` the
//! reference and the trajectories are also written as `ref_SIZE.json`, `on_SIZE.json`,
//! `off_SIZE.json` and `far_SIZE.json` (for `uv_print evaluate` / `plan`).

#[path = "common/ik_path.rs"]
mod ik_path;

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use uv_kinematics::{default_robot_params_path, load_robot};
use uv_metrics::{Evaluator, JointTrajectory, TrajectoryPoint};
use uv_toolpath::params::SwathParams;
use uv_toolpath::reference::ReferencePath;
use uv_toolpath::windshield::{sample_files, WindshieldSpec};
use uv_toolpath::{import_bytes, Format, ImportParams, RefFrame};

type Error = Box<dyn std::error::Error>;

/// Swath spacing of the raster, mm.
const SWATH_SPACING_MM: f64 = 2.6;

fn status_kib(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn reference_with(
    root: &std::path::Path,
    length_mm: f64,
    width_mm: f64,
) -> Result<ReferencePath, Error> {
    let mut params = ImportParams::load(&root.join("params/toolpath.yaml"))?;
    params.swath = SwathParams {
        print_width_mm: SWATH_SPACING_MM,
        overlap_mm: 0.0,
    };
    let spec = WindshieldSpec {
        length_mm,
        width_mm,
        // the same slope at the ends of a longer part
        radius_x_mm: length_mm.max(600.0),
        ..WindshieldSpec::default()
    };
    let files = sample_files(&spec, &params)?;
    let imported = import_bytes(
        "raster.nc",
        files.gcode.as_bytes(),
        Some(Format::Gcode),
        &params,
        RefFrame::BaseLink,
    )?;
    Ok(imported.reference)
}

/// A raster reference of about `n` points: the default part (600 × 400 mm, about 160k
/// points at 3 mm) narrowed for fewer points, lengthened for more; one correction.
fn raster_reference(root: &std::path::Path, n: usize) -> Result<ReferencePath, Error> {
    let dims = |scale: f64| {
        if scale <= 1.0 {
            (600.0, (400.0 * scale).max(2.0 * SWATH_SPACING_MM))
        } else {
            (600.0 * scale, 400.0)
        }
    };
    let n0 = reference_with(root, 600.0, 400.0)?.points.len() as f64;
    let mut scale = n as f64 / n0;
    let (l, w) = dims(scale);
    let first = reference_with(root, l, w)?;
    let n1 = first.points.len() as f64;
    if (n1 - n as f64).abs() < 0.02 * n as f64 {
        return Ok(first);
    }
    scale *= n as f64 / n1;
    let (l, w) = dims(scale);
    reference_with(root, l, w)
}

fn run_one(root: &std::path::Path, n: usize, write: Option<&PathBuf>) -> Result<(), Error> {
    let t0 = Instant::now();
    let reference = raster_reference(root, n)?;
    let robot = load_robot(default_robot_params_path())?;
    let tcp = robot.frame("tcp")?;
    let qs = ik_path::nearest_ik_path(&robot, tcp, &reference, [0.0, -1.2, 1.6, 0.0, 1.0, 0.0])?;
    let make = |perturb: f64| JointTrajectory {
        joint_names: robot.joint_names(),
        points: qs
            .iter()
            .enumerate()
            .map(|(k, q)| TrajectoryPoint {
                t_s: k as f64 * 0.004,
                positions_rad: std::array::from_fn(|j| {
                    q[j] + perturb * (0.37 * k as f64 + 1.3 * j as f64).sin()
                }),
                velocities_rad_s: None,
                ref_index: Some(k),
            })
            .collect(),
    };
    let on = make(0.0);
    let off = make(0.002);
    let far = make(0.1);
    let prepared_s = t0.elapsed().as_secs_f64();
    if let Some(dir) = write {
        std::fs::create_dir_all(dir)?;
        reference.save(&dir.join(format!("ref_{n}.json")))?;
        on.save(&dir.join(format!("on_{n}.json")))?;
        off.save(&dir.join(format!("off_{n}.json")))?;
        far.save(&dir.join(format!("far_{n}.json")))?;
    }
    let rss_before = status_kib("VmHWM:").unwrap_or(0);
    for (name, traj) in [("on-path", &on), ("off-path", &off), ("far-off", &far)] {
        let t = Instant::now();
        let evaluator = Evaluator::new(&robot, tcp, &reference)?;
        let t_new = t.elapsed().as_secs_f64();
        let evaluation = evaluator.evaluate(traj, name)?;
        let t_all = t.elapsed().as_secs_f64();
        let m = &evaluation.metrics;
        println!(
            "{:>7} points  {name:<8}  new {:>7.1} ms  evaluate {:>7.1} ms  total {:>7.1} ms  \
             max dev {:>6.3} mm  peak {:>4} MiB (before evaluating {} MiB; setup {:.1} s)",
            m.reference_points,
            t_new * 1e3,
            (t_all - t_new) * 1e3,
            t_all * 1e3,
            m.max_path_deviation_mm,
            status_kib("VmHWM:").unwrap_or(0) / 1024,
            rss_before / 1024,
            prepared_s,
        );
    }
    Ok(())
}

fn main() -> Result<(), Error> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut write: Option<PathBuf> = None;
    let mut sizes = vec![10_000usize, 100_000, 400_000];
    let mut child = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--write" => write = it.next().map(PathBuf::from),
            "--child" => child = true,
            s => sizes = s.split(',').map(str::parse).collect::<Result<_, _>>()?,
        }
    }
    if child {
        for &n in &sizes {
            run_one(&root, n, write.as_ref())?;
        }
        return Ok(());
    }
    let exe = std::env::current_exe()?;
    for n in sizes {
        let mut cmd = Command::new(&exe);
        cmd.arg("--child").arg(n.to_string());
        if let Some(dir) = &write {
            cmd.arg("--write").arg(dir);
        }
        let status = cmd.status()?;
        if !status.success() {
            return Err(format!("the {n}-point case failed: {status}").into());
        }
    }
    Ok(())
}
