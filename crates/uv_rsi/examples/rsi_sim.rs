//! The robot side of RSI on 127.0.0.1: sends `<Rob>` every cycle to `--pc`, integrates the
//! corrections, counts late answers, prints the simulator's statistics as JSON.
//!
//! ```text
//! cargo run -p uv_rsi --example rsi_sim -- --pc 127.0.0.1:49152 --cycles 2500
//! cargo run -p uv_rsi --example rsi_sim -- --loopback      # simulator + session, demo move
//! ```
//! Options: `--cycle-ms 4|12`, `--start "0,-90,90,0,45,0"`, `--bind 127.0.0.1:0`,
//! `--correction AK`, `--late-limit 100`.

mod common;

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::AtomicBool;

use anyhow::Context as _;
use uv_rsi::sim::{run_loopback, run_simulator};
use uv_rsi::{LoopbackConfig, Session, SessionConfig, SimConfig};

fn main() {
    if let Err(e) = run() {
        eprintln!("rsi_sim: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> anyhow::Result<()> {
    let cycle_ms: f64 = common::arg("--cycle-ms", 4.0)?;
    let start_deg = common::pose(&common::arg("--start", "0,-90,90,0,45,0".to_owned())?)?;
    let cycles: u64 = common::arg("--cycles", 2500)?;
    if common::flag("--loopback") {
        let mut config = SessionConfig::new(common::kr210()?, cycle_ms / 1000.0);
        config.start_tolerance_deg = 0.5;
        let mut session = Session::new(config)?;
        let trajectory = common::waves(
            (cycles as f64 * cycle_ms / 1000.0 - 0.5).max(2.0),
            2.0,
            10.0,
        );
        let mut lb = LoopbackConfig::new(start_deg);
        lb.max_cycles = cycles;
        let report = run_loopback(&mut session, Some(&trajectory), &lb)?;
        println!("{}", serde_json::to_string_pretty(&report.summary)?);
        return Ok(());
    }
    let pc: SocketAddr = common::arg("--pc", "127.0.0.1:49152".parse()?)?;
    let bind: SocketAddr = common::arg("--bind", "127.0.0.1:0".parse()?)?;
    if !pc.ip().is_loopback() || !bind.ip().is_loopback() {
        anyhow::bail!("this simulator only talks to loopback addresses (127.0.0.1)");
    }
    let socket = UdpSocket::bind(bind).with_context(|| format!("bind {bind}"))?;
    let mut config = SimConfig::new(pc, start_deg);
    config.cycle_s = cycle_ms / 1000.0;
    config.max_cycles = cycles;
    config.correction_element = common::arg("--correction", "AK".to_owned())?;
    config.late_limit = common::arg("--late-limit", 100)?;
    eprintln!(
        "rsi_sim: {} → {pc}, {cycles} cycles of {cycle_ms} ms",
        socket.local_addr()?
    );
    let stats = run_simulator(&config, &socket, &AtomicBool::new(false))?;
    println!("{}", serde_json::to_string_pretty(&stats)?);
    Ok(())
}
