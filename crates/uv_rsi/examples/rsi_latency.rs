//! Loopback latency of the session over UDP on 127.0.0.1: the simulator sends `<Rob>` every
//! cycle on a real clock, the session answers; measures, on the PC side, the time from
//! `recv` returning to `send` returning, and the late cycles the simulator counted.
//!
//! ```text
//! cargo run --release -p uv_rsi --example rsi_latency -- --cycles 100000   # 400 s at 4 ms
//! chrt -f 50 target/release/examples/rsi_latency --cycles 100000           # real-time priority
//! ```
//! Prints one JSON object.

mod common;

use uv_rsi::sim::{latency_percentiles_us, run_loopback};
use uv_rsi::{LoopbackConfig, Session, SessionConfig};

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
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
    );
    Ok(())
}
