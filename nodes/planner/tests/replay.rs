#![allow(clippy::unwrap_used)]
//! The planner's logic by replay, without DDS, fed what the other nodes would send it: the
//! windshield as `cnc_importer` publishes it (both latched messages, its node defaults),
//! `plan_path` requests as a ROS client sends them, a run-time `ros2 param set`; each plan
//! it would publish is then scored by the evaluator's logic, which gets the two topics in
//! either order, as DDS may deliver them.

use std::time::{Duration, Instant};

use cnc_importer::{Imported, Importer};
use evaluator::{EvaluatorNode, Scorer, INFO_WAIT};
use planner::{PlanService, PlannerNode, Publish};
use ros2_client::ParameterValue;
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::{EvaluatePathRequest, PlanPathRequest};
use uv_ros_common::{NodeSpec, Params};

const WINDSHIELD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../crates/uv_toolpath/tests/fixtures/windshield/windshield.nc"
);

/// A node's parameters from `--ros-args -p k:=v …`.
fn params(node: &str, given: &[(&str, &str)]) -> Params {
    let args: Vec<String> = std::iter::once("--ros-args".to_owned())
        .chain(
            given
                .iter()
                .flat_map(|(k, v)| ["-p".to_owned(), format!("{k}:={v}")]),
        )
        .collect();
    NodeSpec::from_args(node, args).unwrap().1
}

fn stamp(sec: i32) -> Time {
    Time { sec, nanosec: 250 }
}

/// The windshield as the importer, started with its defaults, publishes it.
fn windshield(at: Time) -> Imported {
    let settings = cnc_importer::Settings::from_params(&mut params("cnc_importer", &[])).unwrap();
    let importer = Importer { settings };
    importer
        .import(std::path::Path::new(WINDSHIELD), None, at)
        .unwrap()
}

fn request(method: &str) -> PlanPathRequest {
    PlanPathRequest {
        method: method.into(),
        ..Default::default()
    }
}

fn planner_node() -> PlannerNode {
    let mut p = params("planner", &[]);
    let planner = PlanService::from_params(&mut p).unwrap();
    // every parameter was read; the two run-time ones are declared settable
    let declared = planner::settable(p.finish().unwrap());
    assert!(declared.settable.contains_key("default_method"));
    assert!(declared.settable.contains_key("timing"));
    PlannerNode::new(planner)
}

#[test]
fn a_plan_of_the_published_path_is_answered_then_published_and_scored_with_its_method() {
    let mut node = planner_node();
    // before cnc_importer: the reason, nothing to publish
    let (reply, publish) = node.on_plan_request(&request("move"), stamp(1));
    assert!(!reply.success);
    assert!(
        reply.message.contains("no reference path received yet"),
        "{}",
        reply.message
    );
    assert!(publish.is_none());

    // the flags may arrive after the path: they still pair by stamp
    let imported = windshield(stamp(2));
    let poses = imported.path.poses.len();
    node.latest.on_path(imported.path.clone());
    node.latest.on_flags(imported.flags.clone());
    let (reply, publish) = node.on_plan_request(&request("move"), stamp(3));
    assert!(reply.success, "{}", reply.message);
    assert!(reply.message.starts_with("move: "), "{}", reply.message);
    let Publish { info, trajectory } = publish.unwrap();
    // what is published is what was answered, and its info carries the same stamp
    assert_eq!(trajectory, reply.trajectory);
    assert_eq!(info.header.stamp, stamp(3));
    assert_eq!(trajectory.header.stamp, stamp(3));
    assert_eq!(info.method, "move");
    assert_eq!(info.message, reply.message);
    assert_eq!(trajectory.joint_names.len(), 6);
    assert!(
        trajectory.points.len() >= poses,
        "{}",
        trajectory.points.len()
    );

    // the evaluator: the trajectory before its info (DDS keeps no order between topics)
    let mut evaluator =
        EvaluatorNode::new(Scorer::from_params(&mut params("evaluator", &[])).unwrap());
    evaluator.latest.on_flags(imported.flags.clone());
    evaluator.latest.on_path(imported.path.clone());
    let t0 = Instant::now();
    evaluator.on_trajectory(trajectory.clone(), t0);
    assert!(evaluator.due(t0, stamp(4)).is_empty(), "waits for its info");
    evaluator.on_plan_info(info);
    let metrics = evaluator.due(t0 + Duration::from_millis(10), stamp(4));
    assert_eq!(metrics.len(), 1);
    let m = &metrics[0];
    assert_eq!(m.method, "move");
    assert_eq!(m.header.stamp, stamp(4));
    assert!(
        m.compared_points as usize >= poses - 1,
        "{}",
        m.compared_points
    );
    // the planner checked it against the same reference before answering
    assert!(m.max_position_error_mm.is_finite() && m.max_position_error_mm < 1.0);
    assert!(
        evaluator.due(t0 + INFO_WAIT * 2, stamp(5)).is_empty(),
        "scored once"
    );

    // evaluate_path with the same trajectory: the same figures, no method
    let reply = evaluator.on_evaluate_request(
        &EvaluatePathRequest {
            trajectory: trajectory.clone(),
            ..Default::default()
        },
        stamp(6),
    );
    assert!(reply.success, "{}", reply.message);
    assert_eq!(reply.metrics.method, "");
    assert_eq!(reply.metrics.max_position_error_mm, m.max_position_error_mm);
    assert_eq!(reply.metrics.joint_smoothness, m.joint_smoothness);

    // a trajectory whose info never comes is scored without a method after INFO_WAIT
    let mut anonymous = trajectory;
    anonymous.header.stamp = stamp(7);
    evaluator.on_trajectory(anonymous, t0);
    assert!(evaluator.due(t0 + INFO_WAIT / 2, stamp(8)).is_empty());
    let late = evaluator.due(t0 + INFO_WAIT, stamp(8));
    assert_eq!(late.len(), 1);
    assert_eq!(late[0].method, "");
}

#[test]
fn the_default_method_and_a_run_time_set_of_it_choose_the_method() {
    let mut node = planner_node();
    let imported = windshield(stamp(1));
    node.latest.on_path(imported.path);
    node.latest.on_flags(imported.flags);
    // the shipped default: the GAIL-SAC policy, its pure-policy errors in the reply
    let (reply, publish) = node.on_plan_request(&request(""), stamp(2));
    assert!(reply.success, "{}", reply.message);
    assert!(
        reply.message.starts_with("gail-sac: ")
            && reply.message.contains("pure policy max position error"),
        "{}",
        reply.message
    );
    assert_eq!(publish.unwrap().info.method, "gail-sac");
    // `ros2 param set /planner default_method move`: the next plan uses it
    node.planner
        .apply("default_method", &ParameterValue::String("move".into()));
    let (reply, publish) = node.on_plan_request(&request(""), stamp(3));
    assert!(reply.message.starts_with("move: "), "{}", reply.message);
    assert_eq!(publish.unwrap().info.method, "move");
    // an unknown method is refused, naming what there is
    let (reply, publish) = node.on_plan_request(&request("dance"), stamp(4));
    assert!(!reply.success);
    assert!(reply.message.contains("dance"), "{}", reply.message);
    assert!(publish.is_none());
}

#[test]
fn a_request_carrying_its_own_path_is_planned_on_it_not_on_the_latest() {
    let mut node = planner_node();
    let imported = windshield(stamp(1));
    // a short piece of the windshield, sent in the request, while nothing was published
    let mut own = imported.path.clone();
    own.poses.truncate(300);
    let print = imported.flags.print[..300].to_vec();
    let (reply, _) = node.on_plan_request(
        &PlanPathRequest {
            method: "move".into(),
            reference: own,
            print: print.clone(),
        },
        stamp(2),
    );
    assert!(reply.success, "{}", reply.message);
    let short = reply.trajectory.points.len();
    node.latest.on_path(imported.path);
    let (reply, _) = node.on_plan_request(&request("move"), stamp(3));
    assert!(reply.trajectory.points.len() > short * 10, "{short}");
}
