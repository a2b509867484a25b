//! Real-time placement of the RSI thread: SCHED_FIFO priority and a CPU of its own, from the
//! stream parameters `rt_priority` and `rt_cpu` (docs/realtime.md says how to set up the
//! host: PREEMPT_RT kernel, `isolcpus`, the RSI NIC's IRQs on the same core).
//!
//! Call [`apply_to_current_thread`] at the start of the thread that runs the cycle.

use crate::stream_config::StreamConfig;

/// Why the thread could not be placed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RtError {
    #[error("rt_cpu = {cpu}: cannot pin the RSI thread to it: {reason}")]
    Pin { cpu: i64, reason: String },
    #[error("rt_priority = {priority}: cannot set SCHED_FIFO: {reason} (needs root or CAP_SYS_NICE, e.g. `setcap cap_sys_nice+ep`, or an rtprio limit in /etc/security/limits.conf)")]
    Priority { priority: u32, reason: String },
}

/// What was applied (for the log).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RtPlacement {
    pub priority: Option<u32>,
    pub cpu: Option<usize>,
}

/// Pin the calling thread to `config.rt_cpu` (≥ 0) and give it SCHED_FIFO at
/// `config.rt_priority` (> 0); leave either alone when not set.
pub fn apply_to_current_thread(config: &StreamConfig) -> Result<RtPlacement, RtError> {
    let mut placed = RtPlacement {
        priority: None,
        cpu: None,
    };
    if let Ok(cpu) = usize::try_from(config.rt_cpu) {
        let mut set = nix::sched::CpuSet::new();
        set.set(cpu).map_err(|e| RtError::Pin {
            cpu: config.rt_cpu,
            reason: e.desc().to_owned(),
        })?;
        nix::sched::sched_setaffinity(nix::unistd::Pid::from_raw(0), &set).map_err(|e| {
            RtError::Pin {
                cpu: config.rt_cpu,
                reason: e.desc().to_owned(),
            }
        })?;
        placed.cpu = Some(cpu);
    }
    if config.rt_priority > 0 {
        set_fifo(config.rt_priority).map_err(|e| RtError::Priority {
            priority: config.rt_priority,
            reason: e.to_string(),
        })?;
        placed.priority = Some(config.rt_priority);
    }
    Ok(placed)
}

/// SCHED_FIFO at `priority` for the calling thread (pid 0 = the caller).
#[allow(unsafe_code)]
fn set_fifo(priority: u32) -> Result<(), std::io::Error> {
    let param = libc::sched_param {
        sched_priority: i32::try_from(priority).unwrap_or(99),
    };
    // SAFETY: `param` is a valid, initialised sched_param on this stack frame that outlives
    // the call; sched_setscheduler only reads it. Pid 0 names the calling thread.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_set_changes_nothing() {
        let placed = apply_to_current_thread(&StreamConfig::default());
        assert_eq!(
            placed,
            Ok(RtPlacement {
                priority: None,
                cpu: None
            })
        );
    }

    #[test]
    fn a_cpu_that_does_not_exist_is_named() {
        let config = StreamConfig {
            rt_cpu: 100_000,
            ..StreamConfig::default()
        };
        let e = apply_to_current_thread(&config).unwrap_err();
        assert!(e.to_string().starts_with("rt_cpu = 100000"), "{e}");
    }
}
