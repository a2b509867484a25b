//! `uv_print`: the command line of the UV print-path planner.
//!
//! Every subcommand is a thin layer over the domain crates; errors become one short line
//! on stderr and a non-zero exit code.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd_cell;
mod cmd_demo;
mod cmd_evaluate;
mod cmd_experiment;
mod cmd_import;
mod cmd_kin;
mod cmd_parts;
mod cmd_plan;
mod cmd_stream;
mod cmd_train;
mod demo_compare;
mod plan_rl;
mod robot_args;
mod train_common;

#[derive(Parser, Debug)]
#[command(
    name = "uv_print",
    version,
    about = "Robot path planning for UV inkjet printing on curved parts (KUKA KR210)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Forward kinematics: pose of a frame for given joint angles.
    Fk(cmd_kin::FkArgs),
    /// Inverse kinematics: every joint solution (inside the limits) of a frame pose.
    Ik(cmd_kin::IkArgs),
    /// Import a CNC tool path (G-code, CLSF/APT, CSV) as print-head TCP frames (ref.json).
    Import(cmd_import::ImportArgs),
    /// Plan a reference path: timed joint trajectory (traj.json).
    Plan(cmd_plan::PlanArgs),
    /// The chain over the parts corpus (parts/ and the windshield, two placements each):
    /// import → plan → check → stream check, one row per part and method (table.md/json).
    Parts(cmd_parts::PartsArgs),
    /// Evaluate trajectories against a reference path: the paper's accuracy and smoothness metrics.
    Evaluate(cmd_evaluate::EvaluateArgs),
    /// Stream a trajectory to a KUKA controller (or simulator) over RSI, without DDS.
    Stream(cmd_stream::StreamArgs),
    /// The paper's experiment end to end on the shipped part: every method, one table, a report.
    Demo(cmd_demo::DemoArgs),
    /// The whole print cell: four nodes + RSI simulator, until Ctrl-C.
    Cell(cmd_cell::CellArgs),
    /// Train SAC / GAIL-SAC / BC-SAC / HER-SAC, or overlay runs (--plot).
    Train(cmd_train::TrainArgs),
    /// Kinematics round trip on the robot: random joint vectors → FK → all IK solutions → FK.
    Roundtrip(cmd_kin::RoundtripArgs),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Fk(a) => cmd_kin::fk(&a),
        Command::Ik(a) => cmd_kin::ik(&a),
        Command::Roundtrip(a) => cmd_kin::roundtrip(&a),
        Command::Import(a) => cmd_import::run(&a),
        Command::Plan(a) => cmd_plan::run(&a),
        Command::Parts(a) => cmd_parts::run(&a),
        Command::Evaluate(a) => cmd_evaluate::run(&a),
        Command::Stream(a) => cmd_stream::run(&a),
        Command::Demo(a) => cmd_demo::run(&a),
        Command::Cell(a) => cmd_cell::run(&a),
        Command::Train(a) => cmd_train::run(&a),
    }
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return ExitCode::SUCCESS;
            }
            // one line: clap's first line, without the usage block
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            eprintln!("uv_print: {}", first.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("uv_print: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_fk_with_negative_angles() {
        let cli = Cli::try_parse_from([
            "uv_print",
            "fk",
            "--joints-deg",
            "0",
            "-90",
            "90",
            "0",
            "-45",
            "0",
            "--frame",
            "tcp",
            "--json",
        ])
        .unwrap();
        match cli.command {
            Command::Fk(a) => {
                assert_eq!(a.joints_deg, vec![0.0, -90.0, 90.0, 0.0, -45.0, 0.0]);
                assert!(a.json);
            }
            _ => panic!("wrong subcommand"),
        }
    }

    #[test]
    fn rejects_wrong_joint_count() {
        assert!(Cli::try_parse_from(["uv_print", "fk", "--joints-deg", "0", "1", "2"]).is_err());
    }

    #[test]
    fn parses_ik() {
        let cli = Cli::try_parse_from([
            "uv_print",
            "ik",
            "--position-m",
            "1.8",
            "0",
            "0.5",
            "--rotation",
            "-1",
            "0",
            "0",
            "0",
            "1",
            "0",
            "0",
            "0",
            "-1",
        ])
        .unwrap();
        assert!(matches!(cli.command, Command::Ik(_)));
    }
}
