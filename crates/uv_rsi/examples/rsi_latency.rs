//! Loopback latency of the session over UDP on 127.0.0.1: the simulator sends `<Rob>` every
//! cycle on a real clock, the session answers; measures, on the PC side, the time from
//! `recv` returning to `send` returning, and the late cycles the simulator counted.
//!
//! ```text
//! cargo run --release -p uv_rsi --example rsi_latency -- --cycles 100000   # 400 s at 4 ms
//! chrt -f 50 target/release/examples/rsi_latency --cycles 100000           # real-time priority
//! ```
//! Prints one JSON object, then one line `PASS: …` or `FAIL: …`: the acceptance test of a
//! cell PC (docs/realtime.md). It passes when the simulated controller counted no late
//! cycle, no answer left the PC later than a cycle after its packet arrived, and p99.9
//! from arrival is under a quarter of the cycle. `--acceptance` makes a FAIL exit with
//! status 2. `--params FILE` (params/rsi_stream.yaml's keys) places the answering thread
//! by its `rt_priority` / `rt_cpu`, as the kuka_bridge node does; `--sim-cpu N` pins the
//! simulator thread elsewhere.
//!
//! ```text
//! sudo target/release/examples/rsi_latency --cycles 100000 --params cell_rt.yaml --sim-cpu 1 --acceptance
//! ```

mod common;

use uv_rsi::sim::{latency_percentiles_us, run_loopback};
use uv_rsi::{LoopbackConfig, Session, SessionConfig, StreamConfig};

fn main() {
    if let Err(e) = run() {
        eprintln!("rsi_latency: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let cycles: u64 = common::arg("--cycles", 10_000)?;
    let cycle_ms: f64 = common::arg("--cycle-ms", 4.0)?;
    let cycle_s = cycle_ms / 1000.0;
    let params = common::arg("--params", String::new())?;
    let stream = if params.is_empty() {
        StreamConfig::default()
    } else {
        StreamConfig::load(std::path::Path::new(&params)).map_err(|e| e.to_string())?
    };
    let placed = uv_rsi::rt::apply_to_current_thread(&stream).map_err(|e| e.to_string())?;
    let sim_cpu: i64 = common::arg("--sim-cpu", -1)?;
    let mut session =
        Session::new(SessionConfig::new(common::kr210()?, cycle_s)).map_err(|e| e.to_string())?;
    // Stream smooth waves for (almost) the whole run so every cycle does real work.
    let duration_s = (cycles as f64 * cycle_s - 1.0).max(1.0);
    let trajectory = common::waves(duration_s, duration_s.min(4.0), 20.0);
    let mut lb = LoopbackConfig::new(common::HOME_DEG);
    lb.max_cycles = cycles;
    lb.settle_cycles = cycles;
    // Keep running past the controller's usual limit of ~100 late cycles, to measure them all.
    lb.late_limit = u64::MAX;
    lb.sim_cpu = usize::try_from(sim_cpu).ok();
    let started = std::time::Instant::now();
    let report = run_loopback(&mut session, Some(&trajectory), &lb).map_err(|e| e.to_string())?;
    let (p50, p99, p999, max) = latency_percentiles_us(&report.latency_ns);
    let over_1ms = report
        .latency_ns
        .iter()
        .filter(|&&ns| ns > 1_000_000)
        .count();
    // answers that took the PC longer than a cycle: late cycles the bridge caused; the
    // simulator's own stalls are `sim_clock_overruns`, not late replies (uv_rsi::sim docs)
    let cycle_ns = (cycle_s * 1e9) as u32;
    let over_cycle = report
        .latency_ns
        .iter()
        .filter(|&&ns| ns > cycle_ns)
        .count();
    // the same from the packet's arrival at the PC's socket (kernel timestamp): includes the
    // time the packet waited for the bridge thread to be scheduled
    let (a50, a99, a999, amax) = latency_percentiles_us(&report.arrival_to_send_ns);
    let arrival_over_cycle = report
        .arrival_to_send_ns
        .iter()
        .filter(|&&ns| ns > cycle_ns)
        .count();
    let out = serde_json::json!({
        "cycles": report.summary.cycles,
        "cycle_ms": cycle_ms,
        "wall_s": started.elapsed().as_secs_f64(),
        "late_replies": report.summary.late_replies,
        "stale_replies": report.sim.stale_replies,
        "malformed_frames": report.summary.malformed_frames,
        "answered": report.latency_ns.len(),
        "latency_us": { "p50": p50, "p99": p99, "p99_9": p999, "max": max },
        "answers_over_1ms": over_1ms,
        "answers_over_cycle": over_cycle,
        "from_arrival_us": { "p50": a50, "p99": a99, "p99_9": a999, "max": amax },
        "answers_over_cycle_from_arrival": arrival_over_cycle,
        "robot_round_trip_us": {
            "p50": report.sim.rtt_p50_us,
            "p99": report.sim.rtt_p99_us,
            "p99_9": report.sim.rtt_p999_us,
            "max": report.sim.rtt_max_us,
        },
        "sim_max_send_lag_us": report.sim.max_send_lag_us,
        "sim_clock_overruns": report.sim.clock_overruns,
        "late_at_sim_clock_overruns": report.sim.late_at_clock_overruns,
        "late_while_sim_kept_time": report.sim.late_replies - report.sim.late_at_clock_overruns,
        "max_step_deg": report.summary.max_step_deg,
        "final_error_deg": report.summary.final_error_deg,
        "final_state": report.final_state.name(),
        "rsi_thread": { "rt_priority": placed.priority, "rt_cpu": placed.cpu },
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
    );
    // acceptance: what a controller would see, and headroom on the PC
    let quarter_cycle_us = cycle_ms * 250.0;
    let mut failed = Vec::new();
    if report.summary.late_replies > 0 {
        failed.push(format!("{} late cycles", report.summary.late_replies));
    }
    if arrival_over_cycle > 0 {
        failed.push(format!(
            "{arrival_over_cycle} answers over a cycle from the packet's arrival"
        ));
    }
    if a999 > quarter_cycle_us {
        failed.push(format!(
            "p99.9 from arrival {a999:.0} µs > {quarter_cycle_us:.0} µs (a quarter cycle)"
        ));
    }
    let cycles_run = report.summary.cycles;
    if failed.is_empty() {
        println!(
            "PASS: {cycles_run} cycles, 0 late, p99.9 {a999:.0} µs from arrival (max {amax:.0} µs)"
        );
    } else {
        println!("FAIL: {cycles_run} cycles: {}", failed.join("; "));
        if common::flag("--acceptance") {
            std::process::exit(2);
        }
    }
    Ok(())
}
