//! `kuka_bridge`: the robot side of the cell.
//!
//! * subscribes `planned_trajectory` (trajectory_msgs/JointTrajectory): each message goes
//!   through the bridge's intake (joints by name, `max_points`, `max_duration_s`, finite
//!   values, increasing times, joint limits) and then the session's load check against the
//!   robot's pose (start tolerance or approach, correction range, speed and acceleration as
//!   streamed), off the RSI thread; refusals name the point, joint and limit;
//! * runs the RSI cycle on a UDP socket (`rsi_address`) with the robot at `robot_address`
//!   (or the first sender) — or, with `simulator: true`, with uv_rsi's robot simulator on
//!   loopback — on a thread placed by `rt_priority` / `rt_cpu`;
//! * serves `~/stop` (std_srvs/Trigger): ramp down within the acceleration limits and hold;
//!   a new trajectory while one streams is refused or, with `on_new_trajectory:
//!   replace_after_stop`, loaded after such a stop;
//! * publishes `joint_states` (sensor_msgs/JointState, rad) from the robot's actual pose at
//!   `publish_rate_hz`, and `/diagnostics` (diagnostic_msgs/DiagnosticArray) on every
//!   refusal and state change and once a second.
//!
//! The stream parameters are params/rsi_stream.yaml's keys (same defaults and checks as
//! `uv_print stream`); see [`uv_rsi::StreamConfig`].

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use kuka_bridge::{diagnostic_status, Level, Report, RsiSettings, RsiSide, Snapshot, Supervisor};
use ros2_client::Publisher;
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::diagnostic_msgs::DiagnosticArray;
use uv_print_msgs::sensor_msgs::JointState;
use uv_print_msgs::std_msgs::Header;
use uv_print_msgs::std_srvs::{Trigger, TriggerResponse};
use uv_print_msgs::trajectory_msgs::JointTrajectory as JointTrajectoryMsg;
use uv_ros_common::node::qos_default;
use uv_ros_common::runner::NodeProgram;
use uv_ros_common::{RosNode, Waiter};
use uv_rsi::{JointLimits, StreamConfig, StreamConfigError};

#[derive(Debug, Clone)]
struct Settings {
    rsi: RsiSettings,
    publish_period: Duration,
}

/// A report at its level in the log.
fn log_report(r: &Report) {
    match r.level {
        Level::Ok => log::info!("{}", r.message),
        Level::Warn => log::warn!("{}", r.message),
        Level::Error => log::error!("{}", r.message),
    }
}

/// Packets from senders that are not the robot: a log line at most every 5 s, with the
/// count since the last one (`logged`: the count and time of that line).
fn log_foreign_senders(snap: &Snapshot, logged: &mut (u64, Instant)) {
    let foreign = snap.link.foreign_packets;
    if foreign > logged.0 && logged.1.elapsed() >= Duration::from_secs(5) {
        log::warn!(
            "{} RSI packets from a sender that is not the robot ignored (last from {})",
            foreign - logged.0,
            snap.link
                .last_foreign
                .map_or_else(|| "?".to_owned(), |a| a.to_string())
        );
        *logged = (foreign, Instant::now());
    }
}

/// /joint_states from the robot's actual axes (degrees in RSI, radians in ROS).
fn joint_state(names: &[String], q_deg: &[f64; 6]) -> JointState {
    JointState {
        header: Header {
            stamp: Time::now(),
            frame_id: String::new(),
        },
        name: names.to_vec(),
        position: q_deg.iter().map(|v| v.to_radians()).collect(),
        velocity: Vec::new(),
        effort: Vec::new(),
    }
}

/// What the node publishes, and when its periodic messages are next due.
struct Outputs {
    states: Publisher<JointState>,
    diagnostics: Publisher<DiagnosticArray>,
    diag_name: String,
    joint_names: [String; 6],
    publish_period: Duration,
    next_publish: Instant,
    next_diag: Instant,
    /// The foreign-packet count and time of the last log line about them.
    foreign_logged: (u64, Instant),
}

impl Outputs {
    /// `/diagnostics` now: the RSI state and the supervisor's, with `report` when given.
    fn diagnostics(&self, rsi: &RsiSide, report: Option<&Report>, supervisor: &Supervisor) {
        let msg = DiagnosticArray {
            header: Header {
                stamp: Time::now(),
                frame_id: String::new(),
            },
            status: vec![diagnostic_status(
                &self.diag_name,
                &rsi.snapshot(),
                report,
                supervisor,
            )],
        };
        if let Err(e) = self.diagnostics.publish(msg) {
            log::warn!("publish /diagnostics: {e:?}");
        }
    }

    /// A report in the log and on `/diagnostics`.
    fn report(&self, r: &Report, rsi: &RsiSide, supervisor: &Supervisor) {
        log_report(r);
        self.diagnostics(rsi, Some(r), supervisor);
    }

    /// The RSI side's events, each reported as the supervisor sees it.
    fn report_events(&self, rsi: &RsiSide, supervisor: &mut Supervisor) {
        while let Some(event) = rsi.try_event() {
            if let Some(r) = event.report(supervisor) {
                self.report(&r, rsi, supervisor);
            }
        }
    }

    /// What is due at each wake-up: foreign senders in the log, `/diagnostics` once a
    /// second, `joint_states` at `publish_rate_hz` from the robot's actual axes.
    fn periodic(&mut self, snap: &Snapshot, rsi: &RsiSide, supervisor: &Supervisor) {
        log_foreign_senders(snap, &mut self.foreign_logged);
        let now = Instant::now();
        if now >= self.next_diag {
            self.next_diag = now + Duration::from_secs(1);
            self.diagnostics(rsi, None, supervisor);
        }
        if now >= self.next_publish {
            self.next_publish += self.publish_period;
            if let Some(q_deg) = snap.actual_deg {
                if let Err(e) = self.states.publish(joint_state(&self.joint_names, &q_deg)) {
                    log::warn!("publish joint_states: {e:?}");
                }
            }
        }
    }
}

fn run(mut node: RosNode, s: Settings) -> anyhow::Result<()> {
    let mut trajs =
        node.subscription::<JointTrajectoryMsg>("planned_trajectory", &qos_default())?;
    let mut outputs = Outputs {
        states: node.publisher::<JointState>("joint_states", &qos_default())?,
        diagnostics: node.publisher::<DiagnosticArray>("/diagnostics", &qos_default())?,
        diag_name: format!("{}: RSI", node.spec.fully_qualified_name()),
        joint_names: s.rsi.joint_names.clone(),
        publish_period: s.publish_period,
        next_publish: Instant::now(),
        next_diag: Instant::now(),
        foreign_logged: (0, Instant::now()),
    };
    let mut stop_server = node.server::<Trigger>("~/stop")?;
    let mut waiter = Waiter::new(s.publish_period.min(Duration::from_millis(50)))?;
    waiter.register(&mut trajs)?;
    waiter.register(&mut stop_server)?;
    let (rsi, mut supervisor) = RsiSide::start(&s.rsi)?;
    while !node.shutting_down() && !rsi.is_finished() {
        waiter.wait();
        stop_server.answer_pending("~/stop", |_req| {
            let (commands, success, message) = supervisor.on_stop(&rsi.snapshot());
            rsi.send(commands);
            log::warn!("~/stop: {message}");
            TriggerResponse { success, message }
        });
        while let Ok(Some((msg, _))) = trajs.take() {
            let (commands, report) = supervisor.on_trajectory(&msg, &rsi.snapshot());
            rsi.send(commands);
            outputs.report(&report, &rsi, &supervisor);
        }
        outputs.report_events(&rsi, &mut supervisor);
        let snap = rsi.snapshot();
        let (commands, reports) = supervisor.on_tick(&snap);
        rsi.send(commands);
        for r in &reports {
            outputs.report(r, &rsi, &supervisor);
        }
        outputs.periodic(&snap, &rsi, &supervisor);
    }
    // why a thread ended, if it did: on /diagnostics before the node goes
    outputs.report_events(&rsi, &mut supervisor);
    let result = rsi.stop();
    log::info!("shutting down");
    Ok(result?)
}

/// The stream parameters: params/rsi_stream.yaml's keys, taken from the node's parameters
/// with the same defaults and checks as `uv_print stream --params`.
fn stream_config(params: &mut uv_ros_common::Params) -> anyhow::Result<StreamConfig> {
    let mut given = serde_yaml::Mapping::new();
    for key in StreamConfig::keys() {
        if let Some(v) = params.get_opt::<serde_yaml::Value>(&key)? {
            given.insert(serde_yaml::Value::String(key), v);
        }
    }
    let invalid = |params: &uv_ros_common::Params, e: StreamConfigError, key: Option<&str>| match e
    {
        StreamConfigError::Invalid { field, reason, .. } => params.invalid(field, reason),
        StreamConfigError::Yaml(uv_core::YamlError::Decode { why, .. }) => {
            params.invalid(key.unwrap_or("stream parameters"), why)
        }
        other => params.invalid(key.unwrap_or("stream parameters"), other.to_string()),
    };
    // a value of the wrong type: find the key it belongs to, to name it
    for (key, value) in &given {
        let mut one = serde_yaml::Mapping::new();
        one.insert(key.clone(), value.clone());
        if let Err(e @ StreamConfigError::Yaml(_)) =
            StreamConfig::from_yaml_value(serde_yaml::Value::Mapping(one), "parameters")
        {
            return Err(invalid(params, e, key.as_str()).into());
        }
    }
    let config = StreamConfig::from_yaml_value(serde_yaml::Value::Mapping(given), "parameters")
        .map_err(|e| invalid(params, e, None))?;
    // every key with the value the bridge runs with (typed, defaults included), for the
    // parameter services
    if let Ok(serde_yaml::Value::Mapping(all)) = serde_yaml::to_value(&config) {
        for (key, value) in all {
            if let Some(key) = key.as_str() {
                params.record(key, &value);
            }
        }
    }
    Ok(config)
}

impl Settings {
    /// `rsi_address`, `simulator`, `start_joints_deg`, the stream parameters,
    /// `publish_rate_hz`, `robot_params` and `limits_file`, each checked.
    fn from_params(params: &mut uv_ros_common::Params) -> anyhow::Result<Settings> {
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
        let start: Vec<f64> =
            params.get("start_joints_deg", vec![0.0, -90.0, 90.0, 0.0, 45.0, 0.0])?;
        let start_joints_deg: [f64; 6] = start.as_slice().try_into().map_err(|_| {
            params.invalid(
                "start_joints_deg",
                format!("{} values; give 6", start.len()),
            )
        })?;
        let stream = stream_config(params)?;
        let rate: f64 = params.get_checked("publish_rate_hz", 50.0, |v: &f64| {
            if v.is_finite() && *v > 0.0 && *v <= 1000.0 {
                Ok(())
            } else {
                Err("expected 0 < rate ≤ 1000 Hz".into())
            }
        })?;
        let robot = params.robot_model()?;
        let limits = joint_limits(params, &robot)?;
        let joint_names: [String; 6] =
            robot.joint_names().try_into().map_err(|n: Vec<String>| {
                params.invalid(
                    "robot_params",
                    format!("the robot model has {} joints, not 6", n.len()),
                )
            })?;
        Ok(Settings {
            rsi: RsiSettings {
                rsi_address,
                simulator,
                start_joints_deg,
                stream,
                limits,
                joint_names,
            },
            publish_period: Duration::from_secs_f64(1.0 / rate),
        })
    }
}

/// `limits_file`; "" (the default): the robot model's limits, the same ones the planners
/// use.
fn joint_limits(
    params: &mut uv_ros_common::Params,
    robot: &uv_kinematics::Robot,
) -> anyhow::Result<JointLimits> {
    let limits_file: PathBuf = params.get("limits_file", PathBuf::new())?;
    let limits = if limits_file.as_os_str().is_empty() {
        JointLimits::from_robot(robot).map_err(|e| params.invalid("robot_params", e.to_string()))?
    } else {
        JointLimits::read_json(&limits_file)
            .map_err(|e| params.invalid("limits_file", e.to_string()))?
    };
    Ok(limits)
}

struct Program(Settings);

impl NodeProgram for Program {
    const NAME: &'static str = "kuka_bridge";

    fn configure(params: &mut uv_ros_common::Params) -> anyhow::Result<Program> {
        Settings::from_params(params).map(Program)
    }

    fn run(self, node: RosNode) -> anyhow::Result<()> {
        run(node, self.0)
    }
}

fn main() -> std::process::ExitCode {
    uv_ros_common::runner::main::<Program>()
}
