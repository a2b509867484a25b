//! `cnc_importer`: imports a 5-axis CNC tool path (uv_toolpath) and publishes the print-head
//! TCP reference path, latched (reliable, transient local, depth 1), so late joiners get it:
//!
//! * `reference_path` (nav_msgs/Path, frame `base_link`)
//! * `reference_path_print` (uv_print_msgs/PrintFlags, same stamp: print/link per pose)
//! * service `import_cnc` (uv_print_msgs/srv/ImportCnc) loads another file.
//!
//! Parameters: `cnc_file` (empty: publish nothing until `import_cnc`), `format`
//! (auto|gcode|clsf|csv), `import_params_file` (uv_toolpath YAML; empty = built-in
//! defaults), `standoff_mm` (overrides the file), plus `service_mapping`.
//!
//! The logic is the library's [`cnc_importer::Importer`]; this loop only moves its requests
//! and messages over DDS.

use std::time::Duration;

use anyhow::Context as _;

use cnc_importer::{Imported, Importer, Settings};
use ros2_client::Publisher;
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::{ImportCnc, ImportCncResponse, PrintFlags};
use uv_ros_common::node::qos_latched;
use uv_ros_common::runner::NodeProgram;
use uv_ros_common::{Params, RosNode, Waiter};

/// The two latched topics.
struct Publishers {
    path: Publisher<PathMsg>,
    flags: Publisher<PrintFlags>,
}

impl Publishers {
    /// Both messages of one import, the flags first: a subscriber pairing them by stamp
    /// then has both when the path lands.
    fn publish(&self, imported: Imported, what: &str) -> anyhow::Result<()> {
        let (n, length_m) = (imported.points, imported.path_length_m);
        self.flags
            .publish(imported.flags)
            .map_err(|e| anyhow::anyhow!("publish reference_path_print: {e:?}"))?;
        self.path
            .publish(imported.path)
            .map_err(|e| anyhow::anyhow!("publish reference_path: {e:?}"))?;
        log::info!("published {what} ({n} poses, {length_m:.3} m)");
        Ok(())
    }
}

struct Program(Importer);

impl NodeProgram for Program {
    const NAME: &'static str = "cnc_importer";

    fn configure(params: &mut Params) -> anyhow::Result<Program> {
        Ok(Program(Importer {
            settings: Settings::from_params(params)?,
        }))
    }

    fn run(self, mut node: RosNode) -> anyhow::Result<()> {
        let importer = self.0;
        let publishers = Publishers {
            path: node.publisher::<PathMsg>("reference_path", &qos_latched())?,
            flags: node.publisher::<PrintFlags>("reference_path_print", &qos_latched())?,
        };
        let mut server = node.server::<ImportCnc>("import_cnc")?;
        let file = &importer.settings.cnc_file;
        if !file.as_os_str().is_empty() {
            let imported = importer
                .import(file, importer.settings.format, Time::now())
                .map_err(|e| anyhow::anyhow!("cnc_file {}: {e}", file.display()))?;
            publishers
                .publish(imported, &file.display().to_string())
                .with_context(|| format!("cnc_file {}", file.display()))?;
        }
        let mut waiter = Waiter::new(Duration::from_millis(100))?;
        waiter.register(&mut server)?;
        while !node.shutting_down() {
            waiter.wait();
            server.answer_pending("import_cnc", |req| {
                let (response, imported) = importer.handle(&req, Time::now());
                match imported.map(|i| publishers.publish(i, &req.file)) {
                    Some(Err(e)) => {
                        let message = format!("{e:#}");
                        log::warn!("import_cnc {:?}: {message}", req.file);
                        ImportCncResponse {
                            success: false,
                            message,
                            ..Default::default()
                        }
                    }
                    _ => response,
                }
            });
        }
        log::info!("shutting down");
        Ok(())
    }
}

fn main() -> std::process::ExitCode {
    uv_ros_common::runner::main::<Program>()
}
