//! The `cnc_importer` node's logic, without DDS, so that it is tested by replay (requests
//! fed in-process, the messages it would publish checked):
//!
//! * [`Settings::from_params`]: the node's parameters, checked at start-up;
//! * [`Importer`]: imports a tool path into the two latched messages
//!   (`reference_path`, `reference_path_print`) and answers `import_cnc`.

use std::path::{Path, PathBuf};

use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::nav_msgs::Path as PathMsg;
use uv_print_msgs::{ImportCncRequest, ImportCncResponse, PrintFlags};
use uv_ros_common::{convert, Params};
use uv_toolpath::{Format, ImportParams, RefFrame};

/// The node's settings.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Imported and published at start-up; empty: nothing until `import_cnc`.
    pub cnc_file: PathBuf,
    /// `None`: detected from the file.
    pub format: Option<Format>,
    /// uv_toolpath's import parameters (`import_params_file`, `standoff_mm`).
    pub import: ImportParams,
}

/// `format` (parameter and request field): `""`/`auto` detects it.
pub fn parse_format(text: &str) -> Result<Option<Format>, String> {
    match text {
        "" | "auto" => Ok(None),
        "gcode" => Ok(Some(Format::Gcode)),
        "clsf" => Ok(Some(Format::Clsf)),
        "csv" => Ok(Some(Format::Csv)),
        _ => Err("expected auto, gcode, clsf or csv".into()),
    }
}

impl Settings {
    /// `cnc_file`, `format`, `import_params_file` (default params/toolpath.yaml; empty: the
    /// built-in defaults) and `standoff_mm` (overrides the file's).
    pub fn from_params(params: &mut Params) -> anyhow::Result<Settings> {
        let cnc_file: PathBuf = params.get("cnc_file", PathBuf::new())?;
        let format_text: String =
            params.get_checked("format", "auto".to_owned(), |s: &String| {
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
}

/// Why a file is not imported; its text is the reply's `message`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportRefusal {
    /// The request names no file.
    #[error("file is empty; give the path of a G-code, CLSF or CSV tool path")]
    NoFile,
    /// The request's `format` is not one of auto, gcode, clsf, csv.
    #[error("format `{given}`: {why}")]
    Format {
        /// What the request gave.
        given: String,
        /// What is expected.
        why: String,
    },
    /// uv_toolpath refused the file (it names the file, line and field).
    #[error(transparent)]
    Toolpath(#[from] uv_toolpath::ToolpathError),
    /// The imported path does not fit a nav_msgs/Path.
    #[error(transparent)]
    Message(#[from] convert::ConvertError),
}

/// One import, as the node publishes it.
#[derive(Debug, Clone)]
pub struct Imported {
    /// `reference_path`.
    pub path: PathMsg,
    /// `reference_path_print`, the same stamp.
    pub flags: PrintFlags,
    /// Poses in the path.
    pub points: u32,
    /// Arc length of the TCP path, m.
    pub path_length_m: f64,
}

/// The importer's logic: settings in, messages out.
#[derive(Debug, Clone)]
pub struct Importer {
    /// What the node started with.
    pub settings: Settings,
}

impl Importer {
    /// Imports `file` (`format` `None`: detected) into the two messages, stamped `stamp`.
    pub fn import(
        &self,
        file: &Path,
        format: Option<Format>,
        stamp: Time,
    ) -> Result<Imported, ImportRefusal> {
        let imported =
            uv_toolpath::import_file(file, format, &self.settings.import, RefFrame::BaseLink)?;
        let (path, flags) =
            convert::path_to_msgs(&imported.reference, stamp, &file.display().to_string())?;
        let points = u32::try_from(path.poses.len()).unwrap_or(u32::MAX);
        let path_length_m = imported.reference.points.last().map_or(0.0, |p| p.s_m);
        Ok(Imported {
            path,
            flags,
            points,
            path_length_m,
        })
    }

    /// Answers `import_cnc`; on success also the messages to publish.
    pub fn handle(
        &self,
        req: &ImportCncRequest,
        stamp: Time,
    ) -> (ImportCncResponse, Option<Imported>) {
        let fail = |refusal: ImportRefusal| {
            let message = refusal.to_string();
            log::warn!("import_cnc {:?}: {message}", req.file);
            let response = ImportCncResponse {
                success: false,
                message,
                ..Default::default()
            };
            (response, None)
        };
        if req.file.is_empty() {
            return fail(ImportRefusal::NoFile);
        }
        let format = match parse_format(&req.format) {
            Ok(f) => f,
            Err(why) => {
                return fail(ImportRefusal::Format {
                    given: req.format.clone(),
                    why,
                })
            }
        };
        match self.import(Path::new(&req.file), format, stamp) {
            Ok(imported) => {
                let response = ImportCncResponse {
                    success: true,
                    message: format!(
                        "imported {} ({} poses, {:.3} m)",
                        req.file, imported.points, imported.path_length_m
                    ),
                    points: imported.points,
                    path_length_m: imported.path_length_m,
                };
                (response, Some(imported))
            }
            Err(e) => fail(e),
        }
    }
}
