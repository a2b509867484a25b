//! The PC side of one RSI link, shared by `uv_print stream` and the `kuka_bridge` node: which
//! packets are the robot's, what the controller would count as late, when the robot is gone.
//!
//! * **One trusted robot.** With `robot_address` set, only packets from that IP (and port,
//!   if given) are the robot's; without it, the first sender is latched as the robot for the
//!   whole RSI context. A packet from anyone else is never parsed into the session, never
//!   answered, and only counted ([`LinkCounters::foreign_packets`]).
//! * **Late as the controller counts it.** An answer is late when the robot's next packet
//!   reached our socket (kernel timestamp) before our answer's `send` returned, and missing
//!   when a packet could not be answered at all (no IPOC). Gaps in the robot's own sending
//!   (more than 1.5 cycles between its packets) are not our lateness: they are counted
//!   apart, in cycles ([`LinkCounters::robot_gap_cycles`]).
//! * **A robot that stops sending.** After `robot_timeout_cycles` without a packet the
//!   controller has ended its RSI context (it stops after ~100 late cycles): the session
//!   forgets its start pose and trajectory ([`Session::robot_lost`]), and the next packet,
//!   from the robot, starts a new context with zero correction.

use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, SystemTime};

use nix::sys::socket::MsgFlags;
use nix::sys::time::TimeSpec;
use serde::Serialize;

use crate::protocol::Reply;
use crate::session::{CycleStatus, Session};
use crate::sim::{enable_receive_timestamps, receive_stamped, Received};
use crate::stream_config::{RobotAddress, RobotAddressError, StreamConfig};
use crate::RsiError;

/// What one link counted.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LinkCounters {
    /// Packets from senders other than the robot (ignored).
    pub foreign_packets: u64,
    /// The last foreign sender.
    #[serde(skip)]
    pub last_foreign: Option<SocketAddr>,
    /// Answers sent after the robot's next packet had arrived.
    pub late_answers: u64,
    /// Robot packets left unanswered (malformed beyond finding their IPOC).
    pub missing_answers: u64,
    /// Cycles the robot itself did not send in (gaps over 1.5 cycles between its packets).
    pub robot_gap_cycles: u64,
    /// Times the robot went silent for `robot_timeout_cycles` (a lost RSI context).
    pub robot_losses: u64,
}

impl LinkCounters {
    /// What the controller counts as late: answers late or missing.
    pub fn late_replies(&self) -> u64 {
        self.late_answers + self.missing_answers
    }
}

/// What one received packet was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Packet {
    /// The robot's; answered with `reply` (send it to the robot), with the cycle's status.
    Answered(CycleStatus),
    /// The robot's, but not even its IPOC could be read: not answered.
    Unanswerable(RsiError),
    /// Someone else's: ignored.
    Foreign(SocketAddr),
}

/// What [`Bridge::serve_one`] saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A packet (see [`Packet`]); an answered one was sent.
    Packet(Packet),
    /// Nothing within the socket's read timeout; `robot_lost` when that made the robot
    /// count as gone just now.
    Silence { robot_lost: bool },
}

/// A [`Session`] behind one trusted robot address, with the controller's view of timing.
#[derive(Debug)]
pub struct Bridge {
    session: Session,
    robot_address: RobotAddress,
    robot: Option<SocketAddr>,
    link: LinkCounters,
    prev_arrival: Option<SystemTime>,
    last_sent: Option<SystemTime>,
    cycle: Duration,
    timeout: Duration,
    rx: Vec<u8>,
    cmsg: Vec<u8>,
}

impl Bridge {
    /// A bridge for `session` with `config`'s robot address and timeout.
    pub fn new(session: Session, config: &StreamConfig) -> Result<Bridge, RobotAddressError> {
        let robot_address = config.robot()?;
        let cycle = Duration::from_secs_f64(session.config().cycle_s);
        let timeout_cycles = u32::try_from(config.robot_timeout_cycles).unwrap_or(u32::MAX);
        Ok(Bridge {
            session,
            robot_address,
            robot: None,
            link: LinkCounters::default(),
            prev_arrival: None,
            last_sent: None,
            cycle,
            timeout: cycle.saturating_mul(timeout_cycles),
            rx: vec![0; 4096],
            cmsg: nix::cmsg_space!(TimeSpec),
        })
    }

    pub fn session(&self) -> &Session {
        &self.session
    }

    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    /// The robot's address, once known.
    pub fn robot(&self) -> Option<SocketAddr> {
        self.robot
    }

    pub fn link(&self) -> &LinkCounters {
        &self.link
    }

    /// One packet `bytes` from `from`, which reached the socket at `arrived`. For
    /// [`Packet::Answered`], send `reply` to `from`, then call [`Bridge::sent`].
    pub fn handle(
        &mut self,
        bytes: &[u8],
        from: SocketAddr,
        arrived: SystemTime,
        reply: &mut Reply,
    ) -> Packet {
        if !self.robot_address.matches(self.robot, from) {
            self.link.foreign_packets += 1;
            self.link.last_foreign = Some(from);
            reply.clear();
            return Packet::Foreign(from);
        }
        self.robot = Some(from);
        if let Some(prev) = self.prev_arrival {
            if self.last_sent.is_some_and(|sent| sent > arrived) {
                self.link.late_answers += 1;
            }
            let gap = arrived.duration_since(prev).unwrap_or_default();
            if gap > self.cycle.mul_f64(1.5) {
                let cycles = (gap.as_secs_f64() / self.cycle.as_secs_f64()).round() as u64;
                self.link.robot_gap_cycles += cycles.saturating_sub(1);
            }
        }
        self.prev_arrival = Some(arrived);
        self.last_sent = None;
        match self.session.update_packet(bytes, reply) {
            Ok(status) => Packet::Answered(status),
            Err(e) => {
                self.link.missing_answers += 1;
                Packet::Unanswerable(e)
            }
        }
    }

    /// The answer to the last packet left at `at` (when its `send` returned).
    pub fn sent(&mut self, at: SystemTime) {
        self.last_sent = Some(at);
    }

    /// No packet until `now`: is the robot gone? Returns true once when it just went (the
    /// session then forgets its start pose and trajectory).
    pub fn idle(&mut self, now: SystemTime) -> bool {
        let Some(prev) = self.prev_arrival else {
            return false;
        };
        if now.duration_since(prev).unwrap_or_default() <= self.timeout {
            return false;
        }
        self.prev_arrival = None;
        self.last_sent = None;
        if self.robot_address == RobotAddress::FirstSender {
            self.robot = None;
        }
        self.link.robot_losses += 1;
        self.session.robot_lost();
        true
    }

    /// Enable kernel receive timestamps on `socket` (once, before [`Bridge::serve_one`]).
    pub fn prepare_socket(socket: &UdpSocket) -> Result<(), RsiError> {
        enable_receive_timestamps(socket)
    }

    /// Receive one datagram on `socket` (within its read timeout), handle it and send the
    /// answer. IPv4 only (as KUKA's RSI ethernet).
    pub fn serve_one(&mut self, socket: &UdpSocket, reply: &mut Reply) -> Result<Event, RsiError> {
        let got = receive_stamped(
            socket,
            &mut self.rx,
            &mut self.cmsg,
            MsgFlags::empty(),
            "RSI receive",
        )?;
        let Some(Received { len, from, at }) = got else {
            return Ok(Event::Silence {
                robot_lost: self.idle(SystemTime::now()),
            });
        };
        let Some(from) = from else {
            return Ok(Event::Silence { robot_lost: false });
        };
        let packet = std::mem::take(&mut self.rx);
        let outcome = self.handle(packet.get(..len).unwrap_or(&[]), from, at, reply);
        self.rx = packet;
        // a stream of foreign packets must not hide the robot's silence
        if matches!(outcome, Packet::Foreign(_)) && self.idle(SystemTime::now()) {
            return Ok(Event::Silence { robot_lost: true });
        }
        if matches!(outcome, Packet::Answered(_)) && !reply.is_empty() {
            socket
                .send_to(reply.as_bytes(), from)
                .map_err(|e| RsiError::io("RSI send", &e))?;
            self.sent(SystemTime::now());
        }
        Ok(Event::Packet(outcome))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::protocol::write_robot_packet;
    use crate::JointLimits;

    fn bridge(config: &StreamConfig) -> Bridge {
        let limits: JointLimits =
            serde_json::from_str(include_str!("../config/kr210_r2700_2_limits.json")).unwrap();
        Bridge::new(Session::new(config.session_config(limits)).unwrap(), config).unwrap()
    }

    fn packet(q_deg: [f64; 6], ipoc: u64) -> Vec<u8> {
        let mut p = Vec::new();
        write_robot_packet(&mut p, &q_deg, &q_deg, 0, ipoc).unwrap();
        p
    }

    const HOME: [f64; 6] = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0];

    #[test]
    fn a_foreign_sender_is_counted_never_answered_and_never_sets_the_start_pose() {
        let robot: SocketAddr = "127.0.0.1:6008".parse().unwrap();
        let other: SocketAddr = "127.0.0.2:6008".parse().unwrap();
        let t0 = SystemTime::now();
        let mut reply = Reply::default();
        // latched: the first sender is the robot
        let mut b = bridge(&StreamConfig::default());
        let p = b.handle(&packet(HOME, 1), robot, t0, &mut reply);
        assert!(matches!(p, Packet::Answered(_)));
        let p = b.handle(&packet([1.0; 6], 2), other, t0, &mut reply);
        assert_eq!(p, Packet::Foreign(other));
        assert!(reply.is_empty());
        assert_eq!(b.session().start_deg(), Some(HOME));
        assert_eq!(b.session().actual_deg(), HOME);
        assert_eq!(b.link().foreign_packets, 1);
        // configured: a foreign first packet does not become the robot
        let config = StreamConfig {
            robot_address: "127.0.0.1".into(),
            ..StreamConfig::default()
        };
        let mut b = bridge(&config);
        let p = b.handle(&packet([1.0; 6], 2), other, t0, &mut reply);
        assert_eq!(p, Packet::Foreign(other));
        assert_eq!(b.session().start_deg(), None);
        let p = b.handle(&packet(HOME, 3), robot, t0, &mut reply);
        assert!(matches!(p, Packet::Answered(_)));
        assert_eq!(b.session().start_deg(), Some(HOME));
    }

    #[test]
    fn late_missing_and_robot_gaps_are_told_apart() {
        let robot: SocketAddr = "127.0.0.1:6008".parse().unwrap();
        let mut b = bridge(&StreamConfig::default());
        let mut reply = Reply::default();
        let t0 = SystemTime::UNIX_EPOCH + Duration::from_secs(1000);
        let ms = |m: u64| t0 + Duration::from_millis(m);
        b.handle(&packet(HOME, 1), robot, ms(0), &mut reply);
        b.sent(ms(1));
        b.handle(&packet(HOME, 2), robot, ms(4), &mut reply);
        b.sent(ms(9)); // after the next packet (at 8): late
        b.handle(&packet(HOME, 3), robot, ms(8), &mut reply);
        b.sent(ms(9));
        assert_eq!(b.link().late_answers, 1);
        // the robot skips 4 cycles (its own gap, not ours)
        b.handle(&packet(HOME, 4), robot, ms(28), &mut reply);
        b.sent(ms(29));
        assert_eq!(b.link().robot_gap_cycles, 4);
        assert_eq!(b.link().late_answers, 1);
        // garbage without IPOC: missing
        assert!(matches!(
            b.handle(b"garbage", robot, ms(32), &mut reply),
            Packet::Unanswerable(_)
        ));
        assert_eq!(b.link().missing_answers, 1);
        assert_eq!(b.link().late_replies(), 2);
    }

    #[test]
    fn a_silent_robot_is_lost_after_the_timeout_and_the_next_packet_starts_anew() {
        let robot: SocketAddr = "127.0.0.1:6008".parse().unwrap();
        let mut b = bridge(&StreamConfig::default()); // 125 cycles = 0.5 s
        let mut reply = Reply::default();
        let t0 = SystemTime::UNIX_EPOCH + Duration::from_secs(1000);
        b.handle(&packet(HOME, 1), robot, t0, &mut reply);
        assert!(!b.idle(t0 + Duration::from_millis(400)));
        assert!(b.idle(t0 + Duration::from_millis(600)));
        assert!(!b.idle(t0 + Duration::from_millis(700)), "told once");
        assert_eq!(b.session().start_deg(), None);
        assert_eq!(b.link().robot_losses, 1);
        // a new context, from another port (a restarted RSI): its pose is the new start
        let again: SocketAddr = "127.0.0.1:6009".parse().unwrap();
        let moved = [1.0, -80.0, 80.0, 0.0, 40.0, 0.0];
        b.handle(
            &packet(moved, 7),
            again,
            t0 + Duration::from_secs(2),
            &mut reply,
        );
        assert_eq!(b.session().start_deg(), Some(moved));
        assert_eq!(b.session().correction_deg(), [0.0; 6]);
    }
}
