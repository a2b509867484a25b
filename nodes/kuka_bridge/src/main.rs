//! `kuka_bridge`: the robot side of the cell.
//!
//! * subscribes `planned_trajectory` (trajectory_msgs/JointTrajectory) and loads each one
//!   into a `uv_rsi` session (validated against the KR210's limits; a far start pose gets
//!   the slow approach move);
//! * runs the RSI cycle on a UDP socket (`rsi_address`) with the connected robot — or, with
//!   `simulator: true`, with uv_rsi's built-in robot simulator on loopback;
//! * publishes `joint_states` (sensor_msgs/JointState, rad) from the robot's actual pose
//!   (`AIPos`) at `publish_rate_hz`.
//!
//! The full RSI integration (ethernet config, stop handling on the pendant) is its own issue.

use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::sensor_msgs::JointState;
use uv_print_msgs::std_msgs::Header;
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_ros_common::node::qos_default;
use uv_ros_common::{CommonParams, NodeSpec, RosNode, Waiter};
use uv_rsi::session::{ApproachConfig, Session, SessionConfig, Trajectory, TrajectoryPoint};
use uv_rsi::JointLimits;

#[derive(Debug, Clone)]
struct Settings {
    rsi_address: SocketAddr,
    simulator: bool,
    start_joints_deg: [f64; 6],
    cycle_s: f64,
    limits: JointLimits,
    publish_period: Duration,
    joint_names: Vec<String>,
}

fn rsi_trajectory(msg: &JointTrajectoryMsg) -> Result<Trajectory, String> {
    let mut points = Vec::with_capacity(msg.points.len());
    for (k, p) in msg.points.iter().enumerate() {
        let q_rad: [f64; 6] = p.positions.as_slice().try_into().map_err(|_| {
            format!(
                "points[{k}].positions has {} values, not 6",
                p.positions.len()
            )
        })?;
        points.push(TrajectoryPoint {
            t_s: p.time_from_start.as_secs_f64(),
            q_rad,
        });
    }
    Ok(Trajectory { points })
}

/// The RSI cycle: answer every robot packet, load trajectories between cycles.
fn rsi_loop(
    socket: &UdpSocket,
    mut session: Session,
    trajectories: &Receiver<Trajectory>,
    actual_deg: &Mutex<Option<[f64; 6]>>,
    done: &AtomicBool,
) -> anyhow::Result<()> {
    socket.set_read_timeout(Some(Duration::from_millis(100)))?;
    let mut reply = uv_rsi::Reply::default();
    let mut rx = [0u8; 4096];
    while !done.load(Ordering::Relaxed) {
        if let Ok(t) = trajectories.try_recv() {
            match session.load_trajectory(&t) {
                Ok(r) => log::info!(
                    "trajectory loaded: {} cycles ({:.2} s), approach {} cycles",
                    r.trajectory_cycles,
                    r.duration_s,
                    r.approach_cycles
                ),
                Err(e) => log::warn!("trajectory refused: {e}"),
            }
        }
        let (n, from) = match socket.recv_from(&mut rx) {
            Ok(v) => v,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(e) => return Err(e).context("RSI receive"),
        };
        let _status = session.update_packet(rx.get(..n).unwrap_or(&[]), &mut reply);
        if !reply.is_empty() {
            socket.send_to(reply.as_bytes(), from).context("RSI send")?;
        }
        if session.start_deg().is_some() {
            let mut a = actual_deg
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            *a = Some(session.actual_deg());
        }
    }
    Ok(())
}

fn run(mut node: RosNode, s: Settings) -> anyhow::Result<()> {
    let mut trajs =
        node.subscription::<JointTrajectoryMsg>("planned_trajectory", &qos_default())?;
    let states = node.publisher::<JointState>("joint_states", &qos_default())?;
    let socket = UdpSocket::bind(s.rsi_address)
        .with_context(|| format!("bind the RSI socket {}", s.rsi_address))?;
    let pc_addr = socket.local_addr()?;
    let mut config = SessionConfig::new(s.limits, s.cycle_s);
    config.approach = Some(ApproachConfig::default());
    let session = Session::new(config).context("RSI session")?;
    let done = Arc::new(AtomicBool::new(false));
    let actual = Arc::new(Mutex::new(None));
    let (tx, rx) = mpsc::channel();
    let sim = if s.simulator {
        let robot = UdpSocket::bind("127.0.0.1:0").context("bind the simulator socket")?;
        let mut cfg = uv_rsi::sim::SimConfig::new(pc_addr, s.start_joints_deg);
        cfg.cycle_s = s.cycle_s;
        cfg.max_cycles = u64::MAX;
        cfg.late_limit = u64::MAX;
        let d = Arc::clone(&done);
        log::info!("RSI simulator on {} → {pc_addr}", robot.local_addr()?);
        Some(std::thread::spawn(move || {
            uv_rsi::sim::run_simulator(&cfg, &robot, &d)
        }))
    } else {
        log::info!("waiting for the robot's RSI packets on {pc_addr}");
        None
    };
    let (d, a) = (Arc::clone(&done), Arc::clone(&actual));
    let rsi = std::thread::spawn(move || rsi_loop(&socket, session, &rx, &a, &d));

    let mut waiter = Waiter::new(s.publish_period.min(Duration::from_millis(100)))?;
    waiter.register(&mut trajs)?;
    let mut next_publish = Instant::now();
    while !node.shutting_down() && !rsi.is_finished() {
        waiter.wait();
        while let Ok(Some((msg, _))) = trajs.take() {
            match rsi_trajectory(&msg) {
                Ok(t) => {
                    let _ = tx.send(t);
                }
                Err(e) => log::warn!("planned_trajectory ignored: {e}"),
            }
        }
        if Instant::now() >= next_publish {
            next_publish += s.publish_period;
            let q = *actual
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if let Some(q_deg) = q {
                let msg = JointState {
                    header: Header {
                        stamp: Time::now(),
                        frame_id: String::new(),
                    },
                    name: s.joint_names.clone(),
                    position: q_deg.iter().map(|v| v.to_radians()).collect(),
                    velocity: Vec::new(),
                    effort: Vec::new(),
                };
                if let Err(e) = states.publish(msg) {
                    log::warn!("publish joint_states: {e:?}");
                }
            }
        }
    }
    done.store(true, Ordering::Relaxed);
    let rsi_result = rsi
        .join()
        .map_err(|_| anyhow::anyhow!("the RSI thread panicked"))?;
    if let Some(sim) = sim {
        match sim.join() {
            Ok(Ok(stats)) => log::info!(
                "simulator: {} cycles, {} late",
                stats.cycles,
                stats.late_replies
            ),
            Ok(Err(e)) => log::warn!("simulator: {e}"),
            Err(_) => log::warn!("the simulator thread panicked"),
        }
    }
    log::info!("shutting down");
    rsi_result
}

fn main_inner() -> anyhow::Result<()> {
    let (spec, mut params) = NodeSpec::from_args("kuka_bridge", std::env::args().skip(1))?;
    let common = CommonParams::take(&mut params)?;
    let addr_text: String = params.get("rsi_address", "127.0.0.1:49152".to_owned())?;
    let rsi_address: SocketAddr = addr_text
        .parse()
        .map_err(|e| params.invalid("rsi_address", format!("{e}; expected IP:PORT")))?;
    let simulator: bool = params.get("simulator", false)?;
    if simulator && !rsi_address.ip().is_loopback() {
        return Err(params
            .invalid(
                "rsi_address",
                "the simulator only runs on a loopback address".into(),
            )
            .into());
    }
    let start: Vec<f64> = params.get("start_joints_deg", vec![0.0, -90.0, 90.0, 0.0, 45.0, 0.0])?;
    let start_joints_deg: [f64; 6] = start.as_slice().try_into().map_err(|_| {
        params.invalid(
            "start_joints_deg",
            format!("{} values; give 6", start.len()),
        )
    })?;
    let cycle_s: f64 = params.get_checked("cycle_s", 0.004, |v: &f64| {
        if *v == 0.004 || *v == 0.012 {
            Ok(())
        } else {
            Err("expected 0.004 (IPO_FAST) or 0.012 (IPO)".into())
        }
    })?;
    let rate: f64 = params.get_checked("publish_rate_hz", 50.0, |v: &f64| {
        if v.is_finite() && *v > 0.0 && *v <= 1000.0 {
            Ok(())
        } else {
            Err("expected 0 < rate ≤ 1000 Hz".into())
        }
    })?;
    let robot = params.robot_model()?;
    // "" (the default): the robot model's limits, the same ones the planners use
    let limits_file: PathBuf = params.get("limits_file", PathBuf::new())?;
    let limits: JointLimits = if limits_file.as_os_str().is_empty() {
        JointLimits::from_robot(&robot)
            .map_err(|e| params.invalid("robot_params", e.to_string()))?
    } else {
        std::fs::read(&limits_file)
            .map_err(|e| e.to_string())
            .and_then(|b| serde_json::from_slice(&b).map_err(|e| e.to_string()))
            .map_err(|e| params.invalid("limits_file", e))?
    };
    params.finish()?;
    let settings = Settings {
        rsi_address,
        simulator,
        start_joints_deg,
        cycle_s,
        limits,
        publish_period: Duration::from_secs_f64(1.0 / rate),
        joint_names: robot.joint_names(),
    };
    let node = RosNode::start(spec, common).context("start the node")?;
    run(node, settings)
}

fn main() -> std::process::ExitCode {
    match main_inner() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kuka_bridge: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
