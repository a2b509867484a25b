#![allow(clippy::unwrap_used)]
//! The importer's logic by replay, without DDS: `import_cnc` requests as a ROS client sends
//! them, and the messages the node would publish for each.

use cnc_importer::{Importer, Settings};
use uv_print_msgs::builtin_interfaces::Time;
use uv_print_msgs::ImportCncRequest;
use uv_ros_common::Params;
use uv_toolpath::ImportParams;

const FIXTURES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../crates/uv_toolpath/tests/fixtures/windshield"
);

fn importer() -> Importer {
    Importer {
        settings: Settings {
            cnc_file: Default::default(),
            format: None,
            import: ImportParams::default(),
        },
    }
}

fn request(file: &str, format: &str) -> ImportCncRequest {
    ImportCncRequest {
        file: file.into(),
        format: format.into(),
    }
}

#[test]
fn the_same_part_in_three_formats_publishes_the_same_path_stamped_as_asked() {
    let importer = importer();
    let stamp = Time {
        sec: 7,
        nanosec: 11,
    };
    let mut lengths_m = Vec::new();
    for (file, format) in [
        ("windshield.nc", "auto"),
        ("windshield.cls", "clsf"),
        ("windshield.csv", ""),
    ] {
        let path = format!("{FIXTURES}/{file}");
        let (response, imported) = importer.handle(&request(&path, format), stamp);
        assert!(response.success, "{file}: {}", response.message);
        let imported = imported.unwrap();
        assert_eq!(response.points as usize, imported.path.poses.len());
        assert_eq!(imported.points, response.points);
        assert!(response.message.contains(&path), "{}", response.message);
        // the flags belong to the path: the same stamp, one flag per pose
        assert_eq!(imported.path.header.stamp, stamp);
        assert_eq!(imported.flags.header.stamp, stamp);
        assert_eq!(imported.flags.print.len(), imported.path.poses.len());
        assert!(imported.flags.print.iter().any(|p| *p));
        assert_eq!(imported.path.header.frame_id, "base_link");
        lengths_m.push(response.path_length_m);
    }
    for l in &lengths_m[1..] {
        assert!((l - lengths_m[0]).abs() < 1e-3, "{lengths_m:?}");
    }
}

#[test]
fn a_bad_request_is_answered_with_the_reason_and_publishes_nothing() {
    let importer = importer();
    let cases = [
        (request("", ""), "file is empty"),
        (
            request(&format!("{FIXTURES}/windshield.nc"), "step"),
            "format `step`: expected auto, gcode, clsf or csv",
        ),
        (request("/no/such/part.nc", ""), "/no/such/part.nc"),
        (
            // a G-code program read as CSV: refused, never silently imported
            request(&format!("{FIXTURES}/windshield.nc"), "csv"),
            "windshield.nc",
        ),
    ];
    for (req, why) in cases {
        let (response, imported) = importer.handle(&req, Time { sec: 0, nanosec: 0 });
        assert!(!response.success, "{req:?}");
        assert!(response.message.contains(why), "{}", response.message);
        assert!(imported.is_none());
        assert_eq!(response.points, 0);
    }
}

#[test]
fn the_parameters_are_checked_at_start_up() {
    let params = |given: &[(&str, &str)]| {
        let args: Vec<String> = std::iter::once("--ros-args".to_owned())
            .chain(
                given
                    .iter()
                    .flat_map(|(k, v)| ["-p".to_owned(), format!("{k}:={v}")]),
            )
            .collect();
        uv_ros_common::NodeSpec::from_args("cnc_importer", args)
            .unwrap()
            .1
    };
    let mut p: Params = params(&[("standoff_mm", "3.5"), ("format", "clsf")]);
    let s = Settings::from_params(&mut p).unwrap();
    assert_eq!(s.import.standoff_mm, 3.5);
    assert_eq!(s.format, Some(uv_toolpath::Format::Clsf));
    p.finish().unwrap();
    let e = Settings::from_params(&mut params(&[("format", "step")]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("format") && e.contains("expected auto"), "{e}");
    let e = Settings::from_params(&mut params(&[("standoff_mm", "-2.0")]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("standoff_mm"), "{e}");
}
