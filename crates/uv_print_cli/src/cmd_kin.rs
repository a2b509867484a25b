//! `uv_print fk`, `uv_print ik`, `uv_print roundtrip`.

use anyhow::{bail, Context};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::Serialize;
use uv_core::SplitMix64;
use uv_kinematics::{
    rotation_from_rows, rotation_rows, FrameId, IkOptions, IkSolutions, Kinematics, Robot,
};

use crate::robot_args::RobotArgs;

/// Frames a user may ask for on the command line.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameArg {
    Tool0,
    Flange,
    Tcp,
}

impl FrameArg {
    fn name(self) -> &'static str {
        match self {
            FrameArg::Tool0 => "tool0",
            FrameArg::Flange => "flange",
            FrameArg::Tcp => "tcp",
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct FkArgs {
    /// Joint angles A1..A6 in degrees (KUKA-native).
    #[arg(
        long,
        num_args = 6,
        allow_negative_numbers = true,
        required = true,
        value_name = "DEG"
    )]
    pub joints_deg: Vec<f64>,
    /// Frame whose pose is printed.
    #[arg(long, value_enum, default_value = "tool0")]
    pub frame: FrameArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub robot: RobotArgs,
}

#[derive(clap::Args, Debug)]
pub struct IkArgs {
    /// Position of the frame in base_link, metres.
    #[arg(
        long,
        num_args = 3,
        allow_negative_numbers = true,
        required = true,
        value_name = "M"
    )]
    pub position_m: Vec<f64>,
    /// Rotation of the frame in base_link, row-major R00 R01 R02 R10 … R22.
    #[arg(
        long,
        num_args = 9,
        allow_negative_numbers = true,
        required = true,
        value_name = "R"
    )]
    pub rotation: Vec<f64>,
    /// Frame the pose is given for.
    #[arg(long, value_enum, default_value = "tool0")]
    pub frame: FrameArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Tolerance on the orthonormality of --rotation.
    #[arg(long, default_value_t = 1e-6)]
    pub rotation_tolerance: f64,
    #[command(flatten)]
    pub robot: RobotArgs,
}

#[derive(clap::Args, Debug)]
pub struct RoundtripArgs {
    /// Number of random joint vectors inside the limits.
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// Seed of the joint-vector generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Frame used for the round trip.
    #[arg(long, value_enum, default_value = "tcp")]
    pub frame: FrameArg,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub robot: RobotArgs,
}

#[derive(Serialize)]
struct PoseJson {
    frame: String,
    position_m: [f64; 3],
    rotation: [[f64; 3]; 3],
}

fn finite_joints(joints_deg: &[f64]) -> anyhow::Result<[f64; 6]> {
    if joints_deg.len() != 6 {
        bail!(
            "--joints-deg needs 6 values (A1..A6), got {}",
            joints_deg.len()
        );
    }
    let mut q = [0.0; 6];
    for (i, v) in joints_deg.iter().enumerate() {
        if !v.is_finite() {
            bail!("--joints-deg: A{} = {v} is not a finite number", i + 1);
        }
        q[i] = v.to_radians();
    }
    Ok(q)
}

pub fn fk(a: &FkArgs) -> anyhow::Result<()> {
    let q_rad = finite_joints(&a.joints_deg)?;
    let robot = a.robot.load()?;
    robot.check_limits(&q_rad)?;
    let frame = robot.frame(a.frame.name())?;
    let pose = robot.fk(&q_rad, frame);
    let out = PoseJson {
        frame: a.frame.name().into(),
        position_m: pose.translation.vector.into(),
        rotation: rotation_rows(&pose.rotation),
    };
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        println!("frame {} in {}", out.frame, robot.root_frame());
        println!(
            "position_m  {:12.6} {:12.6} {:12.6}",
            out.position_m[0], out.position_m[1], out.position_m[2]
        );
        for (i, r) in out.rotation.iter().enumerate() {
            let label = if i == 0 { "rotation   " } else { "           " };
            println!("{label} {:12.9} {:12.9} {:12.9}", r[0], r[1], r[2]);
        }
    }
    Ok(())
}

#[derive(Serialize)]
struct IkSolutionJson {
    joints_deg: [f64; 6],
    config: String,
    /// KUKA Status bits of the configuration.
    status: u8,
    /// Whole turns added to each joint relative to the (−180°, 180°] solution.
    turns: [i8; 6],
}

#[derive(Serialize)]
struct IkJson {
    solutions: Vec<IkSolutionJson>,
}

pub fn ik(a: &IkArgs) -> anyhow::Result<()> {
    if a.position_m.len() != 3 || a.rotation.len() != 9 {
        bail!("--position-m needs 3 values and --rotation 9");
    }
    for (i, v) in a.position_m.iter().enumerate() {
        if !v.is_finite() {
            bail!(
                "--position-m: {} = {v} is not a finite number",
                ["X", "Y", "Z"][i]
            );
        }
    }
    let r = &a.rotation;
    let rows = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
    let rot = rotation_from_rows(rows, a.rotation_tolerance).context("--rotation")?;
    let robot = a.robot.load()?;
    let frame = robot.frame(a.frame.name())?;
    let target = Isometry3::from_parts(
        Translation3::new(a.position_m[0], a.position_m[1], a.position_m[2]),
        UnitQuaternion::from_rotation_matrix(&rot),
    );
    let sols = Kinematics::new(&robot)?
        .solve_within_limits(frame, &target, &IkOptions::default())
        .context("no solution")?;
    let out = IkJson {
        solutions: sols
            .iter()
            .map(|s| IkSolutionJson {
                joints_deg: s.q_rad.map(f64::to_degrees),
                config: s.config.to_string(),
                status: s.config.kuka_status(),
                turns: s.turns,
            })
            .collect(),
    };
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        println!(
            "{} solution(s) inside the joint limits for {}:",
            out.solutions.len(),
            a.frame.name()
        );
        println!(
            "{:>18} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
            "config", "S", "A1", "A2", "A3", "A4", "A5", "A6"
        );
        for s in &out.solutions {
            let j = s.joints_deg;
            println!(
                "{:>18} {:>3} {:9.3} {:9.3} {:9.3} {:9.3} {:9.3} {:9.3}",
                s.config, s.status, j[0], j[1], j[2], j[3], j[4], j[5]
            );
        }
    }
    Ok(())
}

#[derive(Serialize, Default)]
struct RoundtripJson {
    robot: String,
    frame: String,
    samples: usize,
    solved: usize,
    singular: usize,
    solutions_total: usize,
    original_found: usize,
    max_position_error_m: f64,
    max_rotation_error_rad: f64,
    ik_time_per_pose_us: f64,
}

/// Runs `uv_print roundtrip`: FK of random joint vectors inside the limits, IK of each
/// pose, FK of every solution; prints the figures and fails when an original configuration
/// (other than at a singular pose) was not among the solutions.
pub fn roundtrip(a: &RoundtripArgs) -> anyhow::Result<()> {
    let robot: Robot = a.robot.load()?;
    let frame = robot.frame(a.frame.name())?;
    let kin = Kinematics::new(&robot)?;
    let mut out = RoundtripJson {
        robot: robot.name().into(),
        frame: a.frame.name().into(),
        samples: a.samples,
        ..Default::default()
    };
    let ik_time = out.sample(&robot, &kin, frame, a.seed)?;
    out.ik_time_per_pose_us = ik_time.as_secs_f64() * 1e6 / a.samples.max(1) as f64;
    if a.json {
        println!("{}", serde_json::to_string(&out)?);
    } else {
        out.print_table(a.seed);
    }
    if out.original_found + out.singular < out.samples {
        bail!(
            "{} of {} configurations were not recovered by IK",
            out.samples - out.original_found - out.singular,
            out.samples
        );
    }
    Ok(())
}

impl RoundtripJson {
    /// Round-trips `self.samples` joint vectors drawn from `seed` in `frame`, counting
    /// into `self`; the time spent in IK alone.
    fn sample(
        &mut self,
        robot: &Robot,
        kin: &Kinematics<'_>,
        frame: FrameId,
        seed: u64,
    ) -> anyhow::Result<std::time::Duration> {
        let opts = IkOptions::default();
        let mut rng = SplitMix64::new(seed);
        let mut ik_time = std::time::Duration::ZERO;
        for _ in 0..self.samples {
            let q_rad: [f64; 6] = std::array::from_fn(|i| {
                let j = &robot.joints()[i];
                j.lower_rad + rng.uniform() * (j.upper_rad - j.lower_rad)
            });
            let target = robot.fk(&q_rad, frame);
            let t0 = std::time::Instant::now();
            let res = kin.solve(frame, &target, &opts);
            ik_time += t0.elapsed();
            let sols = match res {
                Ok(s) => s,
                Err(uv_kinematics::KinematicsError::Singular { .. }) => {
                    self.singular += 1;
                    continue;
                }
                Err(e) => return Err(e).context("IK of a pose produced by FK"),
            };
            self.check_solutions(robot, frame, &q_rad, &target, &sols);
        }
        Ok(ik_time)
    }

    /// Counts the IK solutions `sols` of `target` (the FK of `q_rad`): their FK errors
    /// against it (m, rad) and whether `q_rad` itself is among them (modulo whole turns).
    fn check_solutions(
        &mut self,
        robot: &Robot,
        frame: FrameId,
        q_rad: &[f64; 6],
        target: &Isometry3<f64>,
        sols: &IkSolutions,
    ) {
        self.solved += 1;
        self.solutions_total += sols.len();
        let mut found = false;
        for s in sols.iter() {
            let back = robot.fk(&s.q_rad, frame);
            self.max_position_error_m = self
                .max_position_error_m
                .max((back.translation.vector - target.translation.vector).norm());
            self.max_rotation_error_rad = self
                .max_rotation_error_rad
                .max(back.rotation.angle_to(&target.rotation));
            found |= (0..6).all(|i| uv_kinematics::ik::wrap_pi(s.q_rad[i] - q_rad[i]).abs() < 1e-7);
        }
        self.original_found += usize::from(found);
    }

    /// The figures as the human-readable table on stdout.
    fn print_table(&self, seed: u64) {
        println!(
            "kinematics round trip on {} ({} frame), seed {}",
            self.robot, self.frame, seed
        );
        println!(
            "  random joint vectors inside the limits : {}",
            self.samples
        );
        println!(
            "  solved / singular                      : {} / {}",
            self.solved, self.singular
        );
        println!(
            "  IK solutions checked by FK             : {}",
            self.solutions_total
        );
        println!(
            "  original configuration recovered       : {}",
            self.original_found
        );
        println!(
            "  max position error                     : {:.3e} m",
            self.max_position_error_m
        );
        println!(
            "  max rotation error                     : {:.3e} rad",
            self.max_rotation_error_rad
        );
        println!(
            "  IK time per pose (all solutions)       : {:.2} µs",
            self.ik_time_per_pose_us
        );
    }
}
