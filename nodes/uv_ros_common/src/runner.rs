//! The one start-up every node goes through: `--ros-args`, logging, the common parameters,
//! the node's own parameters, the check that nothing unknown was given, the DDS node with
//! its parameter services and SIGINT/SIGTERM, then the node's loop.
//!
//! A node is a [`NodeProgram`]; its `main` is `uv_ros_common::runner::main::<Program>()`.
//! The program's own errors are `anyhow` errors: they end at the process boundary as one
//! line on stderr (`name: error: …` with its causes) and exit code 1.

use anyhow::Context as _;

use crate::node::{CommonParams, NodeSpec, RosNode};
use crate::params::{Declared, Params};

/// What one node brings to the common start-up.
pub trait NodeProgram: Sized {
    /// The node's default name (`__node:=` renames it).
    const NAME: &'static str;

    /// Takes every parameter the node reads (defaults recorded, values checked) before any
    /// DDS entity exists; a bad value is an error naming the parameter.
    fn configure(params: &mut Params) -> anyhow::Result<Self>;

    /// The parameters a run-time `ros2 param set` may change, each with its check; a set of
    /// any other parameter is refused with that reason. None by default.
    fn settable(declared: Declared) -> Declared {
        declared
    }

    /// The node's loop, until SIGINT/SIGTERM ([`RosNode::shutting_down`]) or an error.
    fn run(self, node: RosNode) -> anyhow::Result<()>;
}

/// A node's `main`: [`start`] with the process arguments; an error becomes one line on
/// stderr and exit code 1.
pub fn main<P: NodeProgram>() -> std::process::ExitCode {
    crate::exit_on_error(P::NAME, start::<P, _>(std::env::args().skip(1)))
}

/// Everything before the node's loop, then the loop. `args`: the process arguments after
/// the program name.
pub fn start<P: NodeProgram, I: IntoIterator<Item = String>>(args: I) -> anyhow::Result<()> {
    let (program, spec, common, declared) = configure::<P, I>(args)?;
    let node = RosNode::start(spec, common, declared).context("start the node")?;
    program.run(node)
}

/// The start-up up to, not including, DDS: arguments, logging, the common and the node's
/// own parameters, and the refusal of a parameter nobody reads.
fn configure<P: NodeProgram, I: IntoIterator<Item = String>>(
    args: I,
) -> anyhow::Result<(P, NodeSpec, CommonParams, Declared)> {
    let (spec, mut params) = NodeSpec::from_args(P::NAME, args)?;
    let common = CommonParams::take(&mut params)?;
    let program = P::configure(&mut params)?;
    let declared = P::settable(params.finish()?);
    Ok((program, spec, common, declared))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A node that reads one parameter and may have it set at run time.
    #[derive(Debug)]
    struct Probe {
        speed_mm_s: f64,
    }

    impl NodeProgram for Probe {
        const NAME: &'static str = "probe";

        fn configure(params: &mut Params) -> anyhow::Result<Probe> {
            let speed_mm_s = params.get_checked("speed_mm_s", 200.0, |v: &f64| {
                if *v > 0.0 {
                    Ok(())
                } else {
                    Err("expected > 0".into())
                }
            })?;
            Ok(Probe { speed_mm_s })
        }

        fn settable(declared: Declared) -> Declared {
            declared.settable("speed_mm_s", |_| Ok(()))
        }

        fn run(self, _node: RosNode) -> anyhow::Result<()> {
            unreachable!("the tests stop before DDS")
        }
    }

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn the_node_reads_its_parameters_and_declares_the_settable_ones() {
        let (probe, spec, _, declared) = configure::<Probe, _>(args(&[
            "--ros-args",
            "-r",
            "__node:=probe_2",
            "-p",
            "speed_mm_s:=150.0",
        ]))
        .unwrap();
        assert_eq!(probe.speed_mm_s, 150.0);
        assert_eq!(spec.fully_qualified_name(), "/probe_2");
        assert!(declared.values.contains_key("speed_mm_s"));
        assert!(declared.values.contains_key("service_mapping"));
        assert!(declared.settable.contains_key("speed_mm_s"));
        assert!(!declared.settable.contains_key("service_mapping"));
    }

    #[test]
    fn an_unknown_or_bad_parameter_stops_the_start_naming_it() {
        let e = configure::<Probe, _>(args(&["--ros-args", "-p", "sped_mm_s:=150.0"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("sped_mm_s"), "{e}");
        let e = configure::<Probe, _>(args(&["--ros-args", "-p", "speed_mm_s:=-1.0"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("speed_mm_s") && e.contains("expected > 0"),
            "{e}"
        );
        let e = configure::<Probe, _>(args(&["--ros-args", "-p", "service_mapping:=fast"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("service_mapping"), "{e}");
        // the same error through the whole start, before any DDS entity exists
        let e = start::<Probe, _>(args(&["stray"])).unwrap_err().to_string();
        assert!(e.contains("stray"), "{e}");
    }
}
