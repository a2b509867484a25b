#![allow(clippy::unwrap_used)]
//! A reduced `uv_print demo` (small GA/PSO budgets): the report files exist and the table
//! has every method that ran, with finite figures.

use std::process::Command;

#[test]
fn reduced_demo_writes_a_complete_report() {
    let out = std::env::temp_dir().join(format!("uv_print_demo_{}", std::process::id()));
    let res = Command::new(env!("CARGO_BIN_EXE_uv_print"))
        .args(["demo", "--quick", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    for f in [
        "report.md",
        "report.html",
        "table.csv",
        "table.json",
        "compare.json",
        "ref.json",
        "figures/fig10_path_projections.png",
        "figures/fig11_error_along_path.png",
        "figures/fig12_joint_velocities.png",
        "figures/fig16_tcp_velocity.png",
    ] {
        let p = out.join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{} missing or empty",
            p.display()
        );
    }
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table.json")).unwrap()).unwrap();
    let methods: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["method"].as_str().unwrap())
        .collect();
    assert_eq!(methods[..4], ["move", "ga", "pso", "optimal"]);
    // the learned methods appear when a (shipped or experimental) policy exists
    let policies = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../policies");
    if policies
        .join("experimental/windshield_gail_sac_v0.safetensors")
        .exists()
        || policies.join("windshield_gail_sac.safetensors").exists()
    {
        assert!(
            methods.iter().any(|m| m.starts_with("gail-sac")),
            "{methods:?}"
        );
    }
    for r in rows.as_array().unwrap() {
        for key in [
            "max_position_error_mm",
            "max_orientation_error_deg",
            "max_joint_speed_ratio",
            "plan_ms",
        ] {
            let v = r[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "{key} of {} is {v}", r["method"]);
        }
        for v in r["mse_mm2"].as_array().unwrap() {
            assert!(v.as_f64().unwrap().is_finite());
        }
    }
    // the printed table names every method
    let stdout = String::from_utf8_lossy(&res.stdout);
    for m in methods {
        assert!(stdout.contains(m), "{stdout}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("<img src=\"figures/fig10_path_projections.png\""),
        "figures inline"
    );
    // the algorithm comparison (paper Table 3, Figs. 7 and 9 with bands) from the shipped
    // comparison logs, when there are any
    let compare = policies.join("compare");
    let shipped = |prefix: &str| {
        std::fs::read_dir(&compare)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .any(|e| e.file_name().to_string_lossy().starts_with(prefix))
            })
            .unwrap_or(false)
    };
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for (prefix, fig) in [
        ("reacher_", "figures/fig07_reacher_compare.png"),
        ("print_", "figures/fig09_print_compare.png"),
    ] {
        if shipped(prefix) {
            assert!(out.join(fig).exists(), "{fig} missing");
            assert!(md.contains(fig), "{fig} not in report.md");
            assert!(md.contains("## Algorithm comparison (paper Table 3)"));
            assert!(md.contains(&format!("| {} |", prefix.trim_end_matches('_'))));
        }
    }
    // 20 MB of report and figures per run: not left behind in the shared temp directory
    std::fs::remove_dir_all(&out).unwrap();
}
