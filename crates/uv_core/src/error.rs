//! The crate's one error type. Each variant names the file, the point and the field at
//! fault; the two documents keep the message layouts they had before they moved here
//! (`ref.json` errors as `file:line:col: `field`: why`, `traj.json` errors as
//! `file: field: why`), which the CLI's contract tests read.

/// Errors of reading, writing and checking `ref.json` and `traj.json`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CoreError {
    /// `ref.json` could not be read or written.
    #[error("{file}:0:0: cannot {action}: {os_error}")]
    ReferenceIo {
        /// File name.
        file: String,
        /// "read the reference path", …
        action: &'static str,
        /// The operating system's error (in the message, not a `source()`, so that `{:#}`
        /// chains do not print it twice).
        os_error: std::io::Error,
    },
    /// `ref.json` does not decode, or a value in it breaks a rule.
    #[error("{file}:{line}:{col}: `{field}`: {why}")]
    Reference {
        /// File name.
        file: String,
        /// 1-based line (0 when the decoder could not tell or the rule is not textual).
        line: u32,
        /// 1-based column (0 as for `line`).
        col: u32,
        /// The field concerned, e.g. `points[12].rotation`, or `ref.json` for the document.
        field: String,
        /// What is wrong.
        why: String,
    },
    /// `traj.json` could not be read or written. The OS error is part of the message (and
    /// not a `source()`, so that `{:#}` chains do not print it twice).
    #[error("{file}: cannot {action}: {os_error}")]
    TrajectoryIo {
        /// File name.
        file: String,
        /// "read the trajectory", …
        action: &'static str,
        /// The operating system's error.
        os_error: std::io::Error,
    },
    /// `traj.json` is not valid JSON of the documented layout.
    #[error("{file}:{line}:{col}: not a trajectory (traj.json): {why}")]
    TrajectoryDocument {
        /// File name.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// The decoder's message.
        why: String,
    },
    /// A value of the trajectory breaks a rule (NaN, wrong count, time not increasing …).
    #[error("{file}: {field}: {why}")]
    TrajectoryValue {
        /// File name.
        file: String,
        /// e.g. `points[12].positions_rad[3]`.
        field: String,
        /// What is wrong, with the value.
        why: String,
    },
    /// A trajectory point's `ref_index` breaks the contract (not increasing, out of range).
    #[error("{file}: points[{point}].ref_index = {ref_index}: {why}")]
    RefIndex {
        /// File name.
        file: String,
        /// Index of the trajectory point.
        point: usize,
        /// Its `ref_index`.
        ref_index: usize,
        /// What is wrong.
        why: String,
    },
    /// The trajectory's joints are not the robot's.
    #[error("{file}: joint_names {found:?} do not match the robot's {expected:?}")]
    JointNames {
        /// File name.
        file: String,
        /// The trajectory's names.
        found: Vec<String>,
        /// The robot's names, in chain order.
        expected: Vec<String>,
    },
}

/// Results of this crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;

/// A parameter outside its range, as the parameter files' checks report it:
/// `{field} = {value} must be {rule}`. The loader wraps it with the file's name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field} = {value} must be {rule}")]
pub struct OutOfRange {
    /// Dotted field path, e.g. `sac.gamma` or `joint_weights[2]`.
    pub field: String,
    /// The value given, as written by `Display` (`Debug` for lists).
    pub value: String,
    /// The rule it breaks, e.g. "in [0, 1)".
    pub rule: String,
}

impl OutOfRange {
    /// `field = value must be rule`.
    pub fn new(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> Self {
        OutOfRange {
            field: field.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }
}

/// serde_json's message for `e` without the ` at line L column C` it ends with: the errors
/// that carry it give the location in front (`file:line:col: …`), once.
pub fn json_why(e: &serde_json::Error) -> String {
    let why = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    match why.strip_suffix(&suffix) {
        Some(bare) => bare.to_owned(),
        None => why,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn json_why_drops_only_the_trailing_location() {
        let e = serde_json::from_str::<Vec<u8>>("[1,\n x]").unwrap_err();
        assert!(e.to_string().ends_with(" at line 2 column 2"), "{e}");
        let why = super::json_why(&e);
        assert!(!why.contains(" at line "), "{why}");
        assert!(e.to_string().starts_with(&why), "{why}");
    }
}
