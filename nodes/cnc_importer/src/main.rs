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

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context as _;
use ros2_client::Publisher;
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::{ImportCnc, ImportCncRequest, ImportCncResponse, PrintFlags};
use uv_ros_common::node::qos_latched;
use uv_ros_common::{convert, CommonParams, NodeSpec, Params, RosNode, Waiter};
use uv_toolpath::{Format, FrameId, ImportParams};

/// The node's settings.
#[derive(Debug, Clone)]
struct Settings {
    cnc_file: PathBuf,
    format: Option<Format>,
    import: ImportParams,
}

fn parse_format(text: &str) -> Result<Option<Format>, String> {
    match text {
        "" | "auto" => Ok(None),
        "gcode" => Ok(Some(Format::Gcode)),
        "clsf" => Ok(Some(Format::Clsf)),
        "csv" => Ok(Some(Format::Csv)),
        _ => Err("expected auto, gcode, clsf or csv".into()),
    }
}

fn settings(params: &mut Params) -> anyhow::Result<Settings> {
    let cnc_file: PathBuf = params.get("cnc_file", PathBuf::new())?;
    let format_text: String = params.get_checked("format", "auto".to_owned(), |s: &String| {
        parse_format(s).map(|_| ())
    })?;
    let import_file: PathBuf = params.get(
        "import_params_file",
        uv_ros_common::repo_path("params/toolpath.yaml"),
    )?;
    let mut import = if import_file.as_os_str().is_empty() {
        ImportParams::default()
    } else {
        ImportParams::load(&import_file)
            .map_err(|e| params.invalid("import_params_file", e.to_string()))?
    };
    if let Some(standoff_mm) = params.get_opt::<f64>("standoff_mm")? {
        import.standoff_mm = standoff_mm;
        import
            .validate()
            .map_err(|(_, why)| params.invalid("standoff_mm", why))?;
    }
    params.record_default("standoff_mm", &import.standoff_mm);
    let format = parse_format(&format_text).map_err(|why| params.invalid("format", why))?;
    Ok(Settings {
        cnc_file,
        format,
        import,
    })
}

/// The importer's state: publishers and the last import.
struct Importer {
    settings: Settings,
    path_pub: Publisher<PathMsg>,
    flags_pub: Publisher<PrintFlags>,
}

impl Importer {
    /// Imports `file` and publishes it; returns (points, length_m).
    fn import(&self, file: &Path, format: Option<Format>) -> Result<(u32, f64), String> {
        let imported =
            uv_toolpath::import_file(file, format, &self.settings.import, FrameId::BaseLink)
                .map_err(|e| e.to_string())?;
        let (path, flags) = convert::path_to_msgs(
            &imported.reference,
            Time::now(),
            &file.display().to_string(),
        )
        .map_err(|e| e.to_string())?;
        let n = u32::try_from(path.poses.len()).unwrap_or(u32::MAX);
        let length_m = imported.reference.points.last().map_or(0.0, |p| p.s_m);
        // flags first: a subscriber pairing them by stamp then has both when the path lands
        self.flags_pub
            .publish(flags)
            .map_err(|e| format!("publish reference_path_print: {e:?}"))?;
        self.path_pub
            .publish(path)
            .map_err(|e| format!("publish reference_path: {e:?}"))?;
        log::info!(
            "published {} ({n} poses, {:.3} m)",
            file.display(),
            length_m
        );
        Ok((n, length_m))
    }

    fn handle(&self, req: &ImportCncRequest) -> ImportCncResponse {
        let fail = |message: String| {
            log::warn!("import_cnc {:?}: {message}", req.file);
            ImportCncResponse {
                success: false,
                message,
                ..Default::default()
            }
        };
        if req.file.is_empty() {
            return fail("file is empty; give the path of a G-code, CLSF or CSV tool path".into());
        }
        let format = match parse_format(&req.format) {
            Ok(f) => f,
            Err(why) => return fail(format!("format `{}`: {why}", req.format)),
        };
        match self.import(Path::new(&req.file), format) {
            Ok((points, path_length_m)) => ImportCncResponse {
                success: true,
                message: format!(
                    "imported {} ({points} poses, {path_length_m:.3} m)",
                    req.file
                ),
                points,
                path_length_m,
            },
            Err(e) => fail(e),
        }
    }
}

fn run(mut node: RosNode, settings: Settings) -> anyhow::Result<()> {
    let path_pub = node.publisher::<PathMsg>("reference_path", &qos_latched())?;
    let flags_pub = node.publisher::<PrintFlags>("reference_path_print", &qos_latched())?;
    let mut server = node.server::<ImportCnc>("import_cnc")?;
    let importer = Importer {
        settings,
        path_pub,
        flags_pub,
    };
    if !importer.settings.cnc_file.as_os_str().is_empty() {
        let file = importer.settings.cnc_file.clone();
        importer
            .import(&file, importer.settings.format)
            .map_err(|e| anyhow::anyhow!("cnc_file {}: {e}", file.display()))?;
    }
    let mut waiter = Waiter::new(Duration::from_millis(100))?;
    waiter.register(&mut server)?;
    while !node.shutting_down() {
        waiter.wait();
        server.answer_pending("import_cnc", |req| importer.handle(&req));
    }
    log::info!("shutting down");
    Ok(())
}

fn main_inner() -> anyhow::Result<()> {
    let (spec, mut params) = NodeSpec::from_args("cnc_importer", std::env::args().skip(1))?;
    let common = CommonParams::take(&mut params)?;
    let settings = settings(&mut params)?;
    // every parameter is read at start-up: a run-time set is refused with that reason
    let declared = params.finish()?;
    let node = RosNode::start(spec, common, declared).context("start the node")?;
    run(node, settings)
}

fn main() -> std::process::ExitCode {
    uv_ros_common::exit_on_error("cnc_importer", main_inner())
}
