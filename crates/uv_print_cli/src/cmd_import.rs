//! `uv_print import`: a CNC tool path (5-axis G-code, NX CLSF/APT or x,y,z,i,j,k CSV) to
//! the `ref.json` reference path of print-head TCP frames (paper §3.1, Eq. 1–6).

use std::path::PathBuf;

use uv_toolpath::{Format, ImportParams, RefFrame};

/// `--format`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormatArg {
    /// Detect from the content (extension breaks ties).
    Auto,
    /// 5-axis G-code (NX / LinuxCNC posts).
    Gcode,
    /// NX CLSF / APT.
    Clsf,
    /// Plain `x,y,z,i,j,k[,print]` CSV in mm.
    Csv,
}

/// `--frame`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameArg {
    /// The workpiece (CAM) frame.
    Workpiece,
    /// The robot base, through `base_from_workpiece` from the parameters.
    #[value(name = "base_link")]
    BaseLink,
}

/// Arguments of `uv_print import`.
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// Tool path file: G-code, NX CLSF/APT or x,y,z,i,j,k CSV.
    pub file: PathBuf,
    /// Input format.
    #[arg(long, value_enum, default_value_t = FormatArg::Auto)]
    pub format: FormatArg,
    /// Import parameters (YAML, see params/toolpath.yaml); built-in defaults otherwise,
    /// which equal params/toolpath.yaml.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Machine the G-code was posted for: a file of the repository's params/machines/
    /// (xyzbc_table_table, xyzac_table_table, bc_head_head, ac_head_table,
    /// haas_umc_bc_table_table), replacing the parameters' `machine` section.
    #[arg(long, value_name = "NAME")]
    pub machine: Option<String>,
    /// Directory of the machine files (default: the repository's params/machines).
    #[arg(long, value_name = "DIR")]
    pub machines_dir: Option<PathBuf>,
    /// TCP distance from the surface along the normal, mm (overrides the parameters).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub standoff_mm: Option<f64>,
    /// Frame of the output points.
    #[arg(long, value_enum, default_value_t = FrameArg::BaseLink)]
    pub frame: FrameArg,
    /// Where to write ref.json.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print counts, length, bounding box, axis ranges and warnings.
    #[arg(long)]
    pub summary: bool,
}

/// The repository's `params/machines`.
pub fn machines_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../params/machines")
}

/// Runs `uv_print import`.
pub fn run(args: &ImportArgs) -> anyhow::Result<()> {
    if args.out.is_none() && !args.summary {
        anyhow::bail!("import: nothing to do; give --out FILE and/or --summary");
    }
    let mut params = match &args.params {
        Some(path) => ImportParams::load(path)?,
        None => ImportParams::default(),
    };
    if let Some(name) = &args.machine {
        let dir = args.machines_dir.clone().unwrap_or_else(machines_dir);
        params = params.with_machine_file(&dir, name)?;
    }
    if let Some(standoff_mm) = args.standoff_mm {
        params.standoff_mm = standoff_mm;
        if let Err((_, why)) = params.validate() {
            anyhow::bail!("--standoff-mm {standoff_mm}: {why}");
        }
    }
    let format = match args.format {
        FormatArg::Auto => None,
        FormatArg::Gcode => Some(Format::Gcode),
        FormatArg::Clsf => Some(Format::Clsf),
        FormatArg::Csv => Some(Format::Csv),
    };
    let frame = match args.frame {
        FrameArg::Workpiece => RefFrame::Workpiece,
        FrameArg::BaseLink => RefFrame::BaseLink,
    };
    let imported = uv_toolpath::import_file(&args.file, format, &params, frame)?;
    if let Some(out) = &args.out {
        imported.reference.save(out)?;
    }
    if args.summary {
        print!("{}", imported.summary);
        if let Some(out) = &args.out {
            println!("wrote:       {}", out.display());
        }
    } else {
        for w in &imported.summary.warnings {
            log::warn!("{w}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser, Debug)]
    struct TestCli {
        #[command(flatten)]
        args: ImportArgs,
    }

    fn fixture(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../uv_toolpath/tests/fixtures/windshield")
            .join(name)
    }

    #[test]
    fn parses_every_flag() {
        let cli = TestCli::try_parse_from([
            "import",
            "part.nc",
            "--format",
            "gcode",
            "--params",
            "p.yaml",
            "--standoff-mm",
            "3.5",
            "--frame",
            "workpiece",
            "--out",
            "ref.json",
            "--summary",
            "--machine",
            "xyzac_table_table",
        ])
        .unwrap();
        let a = cli.args;
        assert_eq!(a.machine.as_deref(), Some("xyzac_table_table"));
        assert_eq!(a.file, PathBuf::from("part.nc"));
        assert_eq!(a.format, FormatArg::Gcode);
        assert_eq!(a.params, Some(PathBuf::from("p.yaml")));
        assert_eq!(a.standoff_mm, Some(3.5));
        assert_eq!(a.frame, FrameArg::Workpiece);
        assert_eq!(a.out, Some(PathBuf::from("ref.json")));
        assert!(a.summary);
        let a = TestCli::try_parse_from(["import", "p.cls", "--frame", "base_link"])
            .unwrap()
            .args;
        assert_eq!(
            (a.format, a.frame, a.summary),
            (FormatArg::Auto, FrameArg::BaseLink, false)
        );
        assert!(TestCli::try_parse_from(["import", "p.cls", "--format", "step"]).is_err());
    }

    #[test]
    fn machine_by_name_replaces_the_params_machine_and_unknown_names_list_the_known() {
        let mut args = ImportArgs {
            file: PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../parts/door_panel/door_panel.ngc"),
            format: FormatArg::Auto,
            machine: Some("xyzac_table_table".into()),
            machines_dir: None,
            params: None,
            standoff_mm: None,
            frame: FrameArg::Workpiece,
            out: None,
            summary: true,
        };
        // the corpus' AC program imports with the shipped AC machine file (without it the
        // default BC machine refuses the A words)
        run(&args).unwrap();
        args.machine = None;
        assert!(run(&args).is_err());
        args.machine = Some("no_such_machine".into());
        let e = format!("{:#}", run(&args).unwrap_err());
        assert!(
            e.contains("xyzac_table_table") && e.contains("no_such_machine"),
            "{e}"
        );
    }

    #[test]
    fn imports_the_sample_part_and_writes_ref_json() {
        let out = std::env::temp_dir().join(format!("uv_print_import_{}.json", std::process::id()));
        let args = ImportArgs {
            file: fixture("windshield.cls"),
            format: FormatArg::Auto,
            machine: None,
            machines_dir: None,
            params: Some(
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../params/toolpath.yaml"),
            ),
            standoff_mm: Some(2.0),
            frame: FrameArg::BaseLink,
            out: Some(out.clone()),
            summary: true,
        };
        run(&args).unwrap();
        let reference = uv_toolpath::ReferencePath::load(&out).unwrap();
        assert_eq!(reference.frame_id, RefFrame::BaseLink);
        assert!(reference.points.len() > 2000);
        std::fs::remove_file(&out).unwrap();
    }

    #[test]
    fn bad_input_is_one_line_naming_the_file() {
        let dir = std::env::temp_dir();
        let bad = dir.join(format!("uv_print_bad_{}.nc", std::process::id()));
        // an arc without its centre words
        std::fs::write(&bad, "G21 G0 X0 Y0 Z0\nG2 X1 Y1 F100\n").unwrap();
        let args = ImportArgs {
            file: bad.clone(),
            format: FormatArg::Auto,
            machine: None,
            machines_dir: None,
            params: None,
            standoff_mm: None,
            frame: FrameArg::Workpiece,
            out: None,
            summary: true,
        };
        let msg = format!("{:#}", run(&args).unwrap_err());
        assert!(
            msg.starts_with(&format!("{}:2:1: ", bad.display()))
                && msg.contains("`G2`")
                && msg.contains("without centre words")
                && !msg.contains('\n'),
            "{msg}"
        );
        std::fs::remove_file(&bad).unwrap();
        let args = ImportArgs {
            standoff_mm: Some(-1.0),
            ..args
        };
        assert!(format!("{:#}", run(&args).unwrap_err()).starts_with("--standoff-mm -1"));
    }
}
