//! `builtin_interfaces`: Time, Duration.

ros_msg! {
    /// `builtin_interfaces/Time`: seconds and nanoseconds since the epoch (ROS time).
    #[derive(Default, Copy)]
    "builtin_interfaces/Time" struct Time {
        sec: i32,
        nanosec: u32,
    }
}

ros_msg! {
    /// `builtin_interfaces/Duration`.
    #[derive(Default, Copy)]
    "builtin_interfaces/Duration" struct Duration {
        sec: i32,
        nanosec: u32,
    }
}

impl Time {
    /// From seconds; negative or non-finite values give the epoch, far ones saturate.
    pub fn from_secs_f64(t_s: f64) -> Time {
        let (sec, nanosec) = split_secs(t_s);
        Time { sec, nanosec }
    }

    /// Seconds as f64.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// The wall clock now.
    pub fn now() -> Time {
        let since = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Time {
            sec: i32::try_from(since.as_secs()).unwrap_or(i32::MAX),
            nanosec: since.subsec_nanos(),
        }
    }
}

impl Duration {
    /// From seconds (non-negative; negative or non-finite give zero, huge ones saturate).
    pub fn from_secs_f64(t_s: f64) -> Duration {
        let (sec, nanosec) = split_secs(t_s);
        Duration { sec, nanosec }
    }

    /// Seconds as f64.
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

fn split_secs(t_s: f64) -> (i32, u32) {
    if !(t_s.is_finite() && t_s > 0.0) {
        return (0, 0);
    }
    if t_s >= f64::from(i32::MAX) {
        return (i32::MAX, 999_999_999);
    }
    let whole = t_s.floor();
    // 0 <= t_s - whole < 1, so the rounded nanoseconds are within 0..=1e9
    let mut nanosec = ((t_s - whole) * 1e9).round() as u32;
    let mut sec = whole as i32;
    if nanosec >= 1_000_000_000 {
        nanosec -= 1_000_000_000;
        sec = sec.saturating_add(1);
    }
    (sec, nanosec)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_round_trip_to_the_nanosecond() {
        for t in [0.0, 0.5, 1.25, 123.456_789_012, 1e6 + 0.999_999_999_9] {
            let d = Duration::from_secs_f64(t);
            assert!((d.as_secs_f64() - t).abs() < 1e-9, "{t} -> {d:?}");
            assert!(d.nanosec < 1_000_000_000);
        }
        assert_eq!(Duration::from_secs_f64(-1.0), Duration::default());
        assert_eq!(Duration::from_secs_f64(f64::NAN), Duration::default());
    }
}
