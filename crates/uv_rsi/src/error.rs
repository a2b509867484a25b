//! The crate's one error type.
//!
//! Every variant is `Copy` and carries only `&'static str`, numbers and byte offsets, so an
//! error can be produced, returned and logged from inside the real-time cycle without
//! allocating. Joint names are the static strings `"A1"` … `"A6"`.

/// Everything that can go wrong in `uv_rsi`: parsing a packet, building a reply, validating a
/// configuration or a trajectory, and the loopback simulator's socket I/O.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RsiError {
    // ---- packet syntax -------------------------------------------------------------------
    /// The bytes are not well-formed in the small XML subset RSI uses.
    #[error("RSI packet: malformed XML at byte {offset}: {reason}")]
    Xml { offset: usize, reason: &'static str },
    /// The root element is not the expected one (`Rob` from the robot, `Sen` from the PC).
    #[error("RSI packet: root element at byte {offset} is not <{expected}>")]
    UnexpectedRoot {
        expected: &'static str,
        offset: usize,
    },
    /// An end tag does not close the element that is open.
    #[error("RSI packet: end tag at byte {offset} does not match the open element")]
    MismatchedEndTag { offset: usize },
    /// Elements nest deeper than the scanner's fixed stack.
    #[error("RSI packet: elements nest deeper than {max_depth} at byte {offset}")]
    TooDeep { offset: usize, max_depth: usize },
    /// Non-whitespace bytes after the root element closed.
    #[error("RSI packet: unexpected content after the root element at byte {offset}")]
    TrailingContent { offset: usize },
    /// The packet ended before the root element closed.
    #[error("RSI packet: truncated, root element not closed at byte {offset}")]
    Truncated { offset: usize },

    // ---- packet content ------------------------------------------------------------------
    /// A required element is absent.
    #[error("RSI packet: required element <{element}> is missing")]
    MissingElement { element: &'static str },
    /// A known element appears twice.
    #[error("RSI packet: element <{element}> at byte {offset} appears twice")]
    DuplicateElement {
        element: &'static str,
        offset: usize,
    },
    /// A required attribute is absent.
    #[error("RSI packet: element <{element}> at byte {offset} lacks attribute {attribute}")]
    MissingAttribute {
        element: &'static str,
        attribute: &'static str,
        offset: usize,
    },
    /// An attribute value or element text is not a finite number (or not an unsigned
    /// integer where one is required). `attribute` is `"text"` for element content.
    #[error("RSI packet: <{element}> {attribute} at byte {offset} is not a valid {expected}")]
    InvalidNumber {
        element: &'static str,
        attribute: &'static str,
        offset: usize,
        expected: &'static str,
    },

    // ---- reply building ------------------------------------------------------------------
    /// The caller's buffer cannot hold the reply.
    #[error("RSI reply needs more than the {capacity_bytes} bytes of the reply buffer")]
    ReplyBufferTooSmall { capacity_bytes: usize },

    // ---- configuration -------------------------------------------------------------------
    /// A configuration value is out of its allowed range.
    #[error("config: {field} = {value} is invalid: {reason}")]
    InvalidConfig {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A configuration name (element or attribute) cannot be written as XML.
    #[error("config: {field} is not a valid XML name or value: {reason}")]
    InvalidName {
        field: &'static str,
        reason: &'static str,
    },
    /// A joint's limits are inconsistent (min ≥ max, non-positive speed or acceleration).
    #[error("config: joint {joint} limits are invalid: {reason}")]
    InvalidLimits {
        joint: &'static str,
        reason: &'static str,
    },

    // ---- trajectory validation (outside the cycle) --------------------------------------
    /// The session has not seen a robot frame yet, so it has no start pose.
    #[error("session has no start pose yet: load a trajectory after the first robot frame")]
    NoStartPose,
    /// A trajectory can only be loaded while the session holds still.
    #[error("session is {state}: a trajectory can only be loaded while holding still")]
    Busy { state: &'static str },
    /// The trajectory has no points.
    #[error("trajectory is empty")]
    EmptyTrajectory,
    /// The trajectory's times are not strictly increasing (or do not start at a finite time).
    #[error("trajectory point {index}: time {t_s} s does not increase over {prev_t_s} s")]
    NonIncreasingTime {
        index: usize,
        t_s: f64,
        prev_t_s: f64,
    },
    /// A trajectory value is NaN or infinite.
    #[error("trajectory point {index}: joint {joint} is not finite")]
    NonFinite { index: usize, joint: &'static str },
    /// The trajectory (or a commanded pose) leaves the joint limits.
    #[error("joint {joint} = {q_deg:.3}° at t = {t_s:.3} s exceeds its limits [{min_deg:.1}°, {max_deg:.1}°]")]
    JointLimit {
        joint: &'static str,
        q_deg: f64,
        min_deg: f64,
        max_deg: f64,
        t_s: f64,
    },
    /// The trajectory needs a correction outside the RSI correction range.
    #[error("{joint} correction {correction_deg:.3}° at t = {t_s:.3} s exceeds the RSI range ±{range_deg:.1}°")]
    CorrectionRange {
        joint: &'static str,
        correction_deg: f64,
        range_deg: f64,
        t_s: f64,
    },
    /// The interpolated trajectory moves a joint faster than allowed.
    #[error("joint {joint} speed {speed_deg_s:.2}°/s at t = {t_s:.3} s exceeds {limit_deg_s:.2}°/s (limit × speed factor)")]
    SpeedLimit {
        joint: &'static str,
        speed_deg_s: f64,
        limit_deg_s: f64,
        t_s: f64,
    },
    /// The interpolated trajectory accelerates a joint harder than allowed.
    #[error("joint {joint} acceleration {accel_deg_s2:.1}°/s² at t = {t_s:.3} s exceeds {limit_deg_s2:.1}°/s² (limit × accel factor)")]
    AccelLimit {
        joint: &'static str,
        accel_deg_s2: f64,
        limit_deg_s2: f64,
        t_s: f64,
    },
    /// The trajectory's first point is too far from the robot's actual pose and the session
    /// is not allowed to approach it.
    #[error("trajectory starts at {joint} = {first_deg:.3}° but the robot is at {actual_deg:.3}° (tolerance {tolerance_deg:.3}°); enable the approach move or start from the actual pose")]
    StartTooFar {
        joint: &'static str,
        first_deg: f64,
        actual_deg: f64,
        tolerance_deg: f64,
    },

    /// The load would stream longer than the session allows.
    #[error("trajectory lasts {duration_s:.1} s (with its approach), more than max_duration_s = {max_s:.1} s")]
    TooLong { duration_s: f64, max_s: f64 },
    /// The session moved between checking a load and committing it.
    #[error("session moved since the trajectory was checked: check it again")]
    StaleLoad,

    // ---- simulator / loopback I/O --------------------------------------------------------
    /// A socket operation failed.
    #[error("RSI loopback I/O: {context}: {kind}")]
    Io {
        context: &'static str,
        kind: std::io::ErrorKind,
    },
    /// The simulator thread panicked or could not be joined.
    #[error("RSI loopback: the simulator thread failed")]
    SimulatorThread,
}

impl RsiError {
    /// Wrap an I/O error, keeping only its kind (so the error stays `Copy`).
    pub(crate) fn io(context: &'static str, err: &std::io::Error) -> Self {
        RsiError::Io {
            context,
            kind: err.kind(),
        }
    }
}

/// The names of the six axes, as RSI spells them.
pub const JOINT_NAMES: [&str; 6] = ["A1", "A2", "A3", "A4", "A5", "A6"];
