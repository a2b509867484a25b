//! `uv_print stream`: one RSI streaming session against the robot (or a simulator) that
//! talks to the bound UDP port, without DDS. Exits when the trajectory is done and held,
//! printing a JSON summary (`cycles`, `late_replies`, `malformed_frames`, `max_step_deg`,
//! `final_error_deg`, plus `ignored_packets`).

use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use uv_metrics::trajectory::JointTrajectory;
use uv_rsi::{JointLimits, Reply, Session, SessionConfig, SessionState};

use crate::robot_args::RobotArgs;

#[derive(clap::Args, Debug)]
pub struct StreamArgs {
    /// Trajectory to stream (`traj.json`).
    #[arg(long, value_name = "FILE")]
    pub trajectory: PathBuf,
    /// Streaming parameters (YAML, see params/rsi_stream.yaml); defaults otherwise.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// UDP address to listen on for the robot's packets.
    #[arg(long, default_value = "127.0.0.1:49152")]
    pub bind: SocketAddr,
    /// Only accept packets from this robot address (others are ignored and counted).
    #[arg(long, value_name = "IP")]
    pub robot: Option<IpAddr>,
    /// Seconds to wait for the robot's first packet.
    #[arg(long, default_value_t = 30.0)]
    pub wait_s: f64,
    /// Only check the trajectory, without a robot: load it into a session whose robot stands
    /// at the trajectory's first point, print `{"accepted": true, "cycles": …,
    /// "duration_s": …}` or the refusal (exit status 1), and exit.
    #[arg(long)]
    pub check: bool,
    #[command(flatten)]
    pub robot_model: RobotArgs,
}

/// `params/rsi_stream.yaml`: everything of the RSI session but the joint limits, which
/// come from the robot model (URDF + params/robot.yaml).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StreamParams {
    /// 0.004 (IPO_FAST) or 0.012 (IPO).
    pub cycle_s: f64,
    pub speed_factor: f64,
    pub accel_factor: f64,
    pub correction_range_deg: [f64; 6],
    pub start_tolerance_deg: f64,
    /// Cycles to hold at the last point before exiting.
    pub settle_cycles: u64,
    /// Allow the slow explicit approach to a far first point.
    pub allow_approach: bool,
}

impl Default for StreamParams {
    fn default() -> Self {
        StreamParams {
            cycle_s: 0.004,
            speed_factor: 1.0,
            accel_factor: 1.0,
            correction_range_deg: [90.0; 6],
            start_tolerance_deg: 0.5,
            settle_cycles: 25,
            allow_approach: false,
        }
    }
}

#[derive(Serialize)]
struct Summary {
    cycles: u64,
    late_replies: u64,
    malformed_frames: u64,
    max_step_deg: [f64; 6],
    final_error_deg: [f64; 6],
    ignored_packets: u64,
    /// Late replies the controller itself reported (its `Delay D=` counter); each was
    /// replayed from the pose the robot held, so `max_step_deg` is what the axes saw.
    late_reported_by_robot: u64,
    state: String,
}

pub fn run(a: &StreamArgs) -> anyhow::Result<()> {
    let p: StreamParams = match &a.params {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            serde_yaml::from_str(&text).with_context(|| format!("{}", f.display()))?
        }
        None => StreamParams::default(),
    };
    let robot = a.robot_model.load()?;
    let limits = JointLimits::from_robot(&robot).context("joint limits of the robot model")?;
    let mut cfg = SessionConfig::new(limits, p.cycle_s);
    cfg.speed_factor = p.speed_factor;
    cfg.accel_factor = p.accel_factor;
    cfg.correction_range_deg = p.correction_range_deg;
    cfg.start_tolerance_deg = p.start_tolerance_deg;
    if p.allow_approach {
        cfg.approach = Some(Default::default());
    }
    cfg.validate().context("stream parameters")?;
    let traj = JointTrajectory::load(&a.trajectory)?;
    traj.check_joint_names(&a.trajectory.display().to_string(), &robot)?;
    let rsi_traj = uv_rsi::Trajectory {
        points: traj
            .points
            .iter()
            .map(|pt| uv_rsi::TrajectoryPoint {
                t_s: pt.t_s,
                q_rad: pt.positions_rad,
            })
            .collect(),
    };
    let last_deg = match rsi_traj.points.last() {
        Some(pt) => pt.q_rad.map(f64::to_degrees),
        None => bail!("{}: the trajectory has no points", a.trajectory.display()),
    };

    let mut session = Session::new(cfg)?;
    if a.check {
        return check_only(&mut session, &rsi_traj, &a.trajectory);
    }
    let sock = UdpSocket::bind(a.bind).with_context(|| format!("binding {}", a.bind))?;
    sock.set_read_timeout(Some(Duration::from_secs_f64(a.wait_s.max(0.01))))?;
    let mut rx = [0u8; 4096];
    let mut reply = Reply::default();
    let mut loaded = false;
    let mut settled = 0u64;
    let mut late = 0u64;
    let mut ignored = 0u64;
    let mut last_rx: Option<Instant> = None;
    let cycle = Duration::from_secs_f64(p.cycle_s);
    loop {
        let (n, from) = match sock.recv_from(&mut rx) {
            Ok(v) => v,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                if last_rx.is_none() {
                    bail!("no RSI packet on {} within {} s", a.bind, a.wait_s);
                }
                bail!(
                    "the robot stopped sending (no packet for 0.5 s) in state {}",
                    session.state().name()
                );
            }
            Err(e) => return Err(e).context("receiving RSI packets"),
        };
        if a.robot.is_some_and(|ip| ip != from.ip()) {
            ignored += 1;
            continue;
        }
        let now = Instant::now();
        if let Some(prev) = last_rx {
            // a gap of more than 1.5 cycles means the controller saw a cycle unanswered
            let gap = now.duration_since(prev);
            if gap > cycle.mul_f64(1.5) {
                late += (gap.as_secs_f64() / p.cycle_s).round() as u64 - 1;
            }
        } else {
            sock.set_read_timeout(Some(Duration::from_millis(500)))?;
        }
        last_rx = Some(now);
        let status = session.update_packet(&rx[..n], &mut reply);
        if !reply.is_empty() {
            sock.send_to(reply.as_bytes(), from)
                .context("answering the robot")?;
        }
        if let Err(e) = status {
            log::warn!("RSI frame from {from}: {e}");
        }
        if !loaded && session.start_deg().is_some() {
            session
                .load_trajectory(&rsi_traj)
                .with_context(|| format!("loading {}", a.trajectory.display()))?;
            loaded = true;
        }
        match session.state() {
            SessionState::Finished | SessionState::Stopped => {
                settled += 1;
                if settled >= p.settle_cycles {
                    break;
                }
            }
            _ => settled = 0,
        }
    }
    let actual = session.actual_deg();
    let summary = Summary {
        cycles: session.counters().cycles,
        late_replies: late,
        malformed_frames: session.counters().malformed_frames,
        max_step_deg: session.counters().max_step_deg,
        final_error_deg: std::array::from_fn(|i| actual[i] - last_deg[i]),
        ignored_packets: ignored,
        late_reported_by_robot: session.counters().late_reported,
        state: session.state().name().to_string(),
    };
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}

/// `--check`: the session's load checks with the robot standing at the first point.
fn check_only(
    session: &mut Session,
    trajectory: &uv_rsi::Trajectory,
    file: &std::path::Path,
) -> anyhow::Result<()> {
    let first_deg = match trajectory.points.first() {
        Some(pt) => pt.q_rad.map(f64::to_degrees),
        None => bail!("{}: the trajectory has no points", file.display()),
    };
    let mut packet = Vec::with_capacity(1024);
    uv_rsi::protocol::write_robot_packet(&mut packet, &first_deg, &first_deg, 0, 1)?;
    let mut reply = Reply::default();
    session
        .update_packet(&packet, &mut reply)
        .context("the session refused the start frame")?;
    match session.load_trajectory(trajectory) {
        Ok(report) => {
            println!(
                "{}",
                serde_json::json!({
                    "accepted": true,
                    "cycles": report.approach_cycles + report.trajectory_cycles,
                    "duration_s": report.duration_s,
                })
            );
            Ok(())
        }
        Err(e) => {
            println!(
                "{}",
                serde_json::json!({ "accepted": false, "reason": e.to_string() })
            );
            bail!("{}: refused: {e}", file.display())
        }
    }
}
