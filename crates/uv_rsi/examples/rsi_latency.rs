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

use uv_rsi::rt::RtPlacement;
use uv_rsi::sim::{latency_percentiles_us, run_loopback};
use uv_rsi::{LoopbackConfig, LoopbackReport, Session, SessionConfig, StreamConfig};

fn main() {
    if let Err(e) = run() {
        eprintln!("rsi_latency: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> anyhow::Result<()> {
    let cycles: u64 = common::arg("--cycles", 10_000)?;
    let cycle_ms: f64 = common::arg("--cycle-ms", 4.0)?;
    let cycle_s = cycle_ms / 1000.0;
    let params = common::arg("--params", String::new())?;
    let stream = if params.is_empty() {
        StreamConfig::default()
    } else {
        StreamConfig::load(std::path::Path::new(&params))?
    };
    let placed = uv_rsi::rt::apply_to_current_thread(&stream)?;
    let sim_cpu: i64 = common::arg("--sim-cpu", -1)?;
    let mut session = Session::new(SessionConfig::new(common::kr210()?, cycle_s))?;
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
    let report = run_loopback(&mut session, Some(&trajectory), &lb)?;
    let latency = PcLatency::of(&report, cycle_s);
    let out = summary_json(&report, &latency, cycle_ms, started, &placed);
    println!("{}", serde_json::to_string_pretty(&out)?);
    print_verdict(&report, &latency, cycle_ms);
    Ok(())
}

/// The PC side's answer latencies of a run: percentiles (µs) and answers over a threshold.
struct PcLatency {
    /// From `recv` returning to `send` returning: p50, p99, p99.9, max, µs.
    p50_us: f64,
    p99_us: f64,
    p999_us: f64,
    max_us: f64,
    /// Answers that took longer than 1 ms.
    over_1ms: usize,
    /// Answers that took the PC longer than a cycle.
    over_cycle: usize,
    /// From the packet's arrival at the PC's socket: p50, p99, p99.9, max, µs.
    arrival_p50_us: f64,
    arrival_p99_us: f64,
    arrival_p999_us: f64,
    arrival_max_us: f64,
    /// Answers that left more than a cycle after their packet arrived.
    arrival_over_cycle: usize,
}

impl PcLatency {
    /// The figures of `report`, a run at `cycle_s` seconds per cycle.
    fn of(report: &LoopbackReport, cycle_s: f64) -> PcLatency {
        let (p50_us, p99_us, p999_us, max_us) = latency_percentiles_us(&report.latency_ns);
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
        // the same from the packet's arrival at the PC's socket (kernel timestamp): includes
        // the time the packet waited for the bridge thread to be scheduled
        let (arrival_p50_us, arrival_p99_us, arrival_p999_us, arrival_max_us) =
            latency_percentiles_us(&report.arrival_to_send_ns);
        let arrival_over_cycle = report
            .arrival_to_send_ns
            .iter()
            .filter(|&&ns| ns > cycle_ns)
            .count();
        PcLatency {
            p50_us,
            p99_us,
            p999_us,
            max_us,
            over_1ms,
            over_cycle,
            arrival_p50_us,
            arrival_p99_us,
            arrival_p999_us,
            arrival_max_us,
            arrival_over_cycle,
        }
    }
}

/// The JSON object the example prints: the run's counts, the PC's latencies, the robot's
/// round trip and the simulator's own clock, the motion's result and the thread placement.
fn summary_json(
    report: &LoopbackReport,
    latency: &PcLatency,
    cycle_ms: f64,
    started: std::time::Instant,
    placed: &RtPlacement,
) -> serde_json::Value {
    serde_json::json!({
        "cycles": report.summary.cycles,
        "cycle_ms": cycle_ms,
        "wall_s": started.elapsed().as_secs_f64(),
        "late_replies": report.summary.late_replies,
        "stale_replies": report.sim.stale_replies,
        "malformed_frames": report.summary.malformed_frames,
        "answered": report.latency_ns.len(),
        "latency_us": {
            "p50": latency.p50_us,
            "p99": latency.p99_us,
            "p99_9": latency.p999_us,
            "max": latency.max_us,
        },
        "answers_over_1ms": latency.over_1ms,
        "answers_over_cycle": latency.over_cycle,
        "from_arrival_us": {
            "p50": latency.arrival_p50_us,
            "p99": latency.arrival_p99_us,
            "p99_9": latency.arrival_p999_us,
            "max": latency.arrival_max_us,
        },
        "answers_over_cycle_from_arrival": latency.arrival_over_cycle,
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
    })
}

/// The acceptance test (module docs): print `PASS: …` or `FAIL: …`, and with
/// `--acceptance` exit with status 2 on a FAIL.
fn print_verdict(report: &LoopbackReport, latency: &PcLatency, cycle_ms: f64) {
    // acceptance: what a controller would see, and headroom on the PC
    let quarter_cycle_us = cycle_ms * 250.0;
    let (arrival_over_cycle, a999, amax) = (
        latency.arrival_over_cycle,
        latency.arrival_p999_us,
        latency.arrival_max_us,
    );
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
}
