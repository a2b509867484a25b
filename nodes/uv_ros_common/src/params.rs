//! Typed parameters: each node declares what it takes with a default; whatever is left
//! over is an unknown parameter and stops the node at start-up, named with its source.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use serde_yaml::Value;

use crate::error::RosError;

/// Conversion of a parameter value.
pub trait FromParam: Sized {
    /// What the value must be, for the message.
    const EXPECTED: &'static str;
    /// `None`: wrong type.
    fn from_param(value: &Value) -> Option<Self>;
}

impl FromParam for String {
    const EXPECTED: &'static str = "a string";
    fn from_param(value: &Value) -> Option<Self> {
        match value {
            Value::String(s) => Some(s.clone()),
            // `-p name:=` (empty) reads as null in YAML
            Value::Null => Some(String::new()),
            _ => None,
        }
    }
}

impl FromParam for PathBuf {
    const EXPECTED: &'static str = "a file path";
    fn from_param(value: &Value) -> Option<Self> {
        String::from_param(value).map(PathBuf::from)
    }
}

impl FromParam for bool {
    const EXPECTED: &'static str = "true or false";
    fn from_param(value: &Value) -> Option<Self> {
        value.as_bool()
    }
}

impl FromParam for f64 {
    const EXPECTED: &'static str = "a number";
    fn from_param(value: &Value) -> Option<Self> {
        value.as_f64()
    }
}

impl FromParam for i64 {
    const EXPECTED: &'static str = "an integer";
    fn from_param(value: &Value) -> Option<Self> {
        value.as_i64()
    }
}

impl FromParam for Value {
    const EXPECTED: &'static str = "a value";
    fn from_param(value: &Value) -> Option<Self> {
        Some(value.clone())
    }
}

impl FromParam for Vec<f64> {
    const EXPECTED: &'static str = "a list of numbers";
    fn from_param(value: &Value) -> Option<Self> {
        value.as_sequence()?.iter().map(Value::as_f64).collect()
    }
}

fn show(value: &Value) -> String {
    serde_yaml::to_string(value)
        .map(|s| s.trim().to_owned())
        .unwrap_or_else(|_| "?".into())
}

/// The parameters given to one node, consumed by typed look-ups.
#[derive(Debug)]
pub struct Params {
    node: String,
    given: BTreeMap<String, (Value, String)>,
    declared: BTreeSet<String>,
}

impl Params {
    /// Wraps the merged parameters of node `node` (fully qualified name, for messages).
    pub fn new(node: String, given: BTreeMap<String, (Value, String)>) -> Params {
        Params {
            node,
            given,
            declared: BTreeSet::new(),
        }
    }

    /// The value of `name`, or `default`.
    pub fn get<T: FromParam>(&mut self, name: &str, default: T) -> Result<T, RosError> {
        Ok(self.get_opt(name)?.unwrap_or(default))
    }

    /// The value of `name` if given.
    pub fn get_opt<T: FromParam>(&mut self, name: &str) -> Result<Option<T>, RosError> {
        self.declared.insert(name.to_owned());
        let Some((value, source)) = self.given.get(name) else {
            return Ok(None);
        };
        T::from_param(value)
            .map(Some)
            .ok_or_else(|| RosError::InvalidParameter {
                name: name.to_owned(),
                value: show(value),
                source_of: source.clone(),
                why: format!("expected {}", T::EXPECTED),
            })
    }

    /// The value of `name` checked by `check` (`Err(why)`), or `default` unchecked.
    pub fn get_checked<T: FromParam + Clone>(
        &mut self,
        name: &str,
        default: T,
        check: impl FnOnce(&T) -> Result<(), String>,
    ) -> Result<T, RosError> {
        match self.get_opt::<T>(name)? {
            None => Ok(default),
            Some(v) => {
                check(&v).map_err(|why| self.invalid(name, why))?;
                Ok(v)
            }
        }
    }

    /// The robot model from `robot_params` (default: the repository's params/robot.yaml);
    /// a file that does not load is an invalid `robot_params`.
    pub fn robot_model(&mut self) -> Result<uv_kinematics::Robot, RosError> {
        let path: std::path::PathBuf =
            self.get("robot_params", uv_kinematics::default_robot_params_path())?;
        uv_kinematics::load_robot(&path).map_err(|e| self.invalid("robot_params", e.to_string()))
    }

    /// The frame the node works in, `tcp_frame` (default `tcp`), checked against `robot`.
    pub fn tcp_frame(
        &mut self,
        robot: &uv_kinematics::Robot,
    ) -> Result<uv_kinematics::FrameId, RosError> {
        let name: String = self.get("tcp_frame", "tcp".to_owned())?;
        robot
            .frame(&name)
            .map_err(|e| self.invalid("tcp_frame", e.to_string()))
    }

    /// An [`RosError::InvalidParameter`] for a given parameter (for checks made later).
    pub fn invalid(&self, name: &str, why: String) -> RosError {
        let (value, source) = self
            .given
            .get(name)
            .map_or(("(default)".to_owned(), "default".to_owned()), |(v, s)| {
                (show(v), s.clone())
            });
        RosError::InvalidParameter {
            name: name.to_owned(),
            value,
            source_of: source,
            why,
        }
    }

    /// Errors on the first parameter nobody declared.
    pub fn finish(self) -> Result<(), RosError> {
        match self.given.iter().find(|(k, _)| !self.declared.contains(*k)) {
            None => Ok(()),
            Some((name, (_, source))) => Err(RosError::UnknownParameter {
                name: name.clone(),
                source_of: source.clone(),
                node: self.node.clone(),
                known: self.declared.iter().cloned().collect::<Vec<_>>().join(", "),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn params(items: &[(&str, &str)]) -> Params {
        Params::new(
            "/planner".into(),
            items
                .iter()
                .map(|(k, v)| {
                    (
                        (*k).to_owned(),
                        (crate::args::parse_value(v), "-p".to_owned()),
                    )
                })
                .collect(),
        )
    }

    #[test]
    fn typed_values_defaults_and_leftovers() {
        let mut p = params(&[("a", "1.5"), ("b", "true"), ("c", "abc"), ("zzz", "1")]);
        assert_eq!(p.get("a", 0.0).unwrap(), 1.5);
        assert!(p.get("b", false).unwrap());
        assert_eq!(p.get("c", String::new()).unwrap(), "abc");
        assert_eq!(p.get("d", 7_i64).unwrap(), 7);
        let e = p.finish().unwrap_err().to_string();
        assert!(
            e.contains("unknown parameter `zzz`") && e.contains("a, b, c, d"),
            "{e}"
        );
    }

    #[test]
    fn wrong_types_name_the_parameter_and_the_expectation() {
        let mut p = params(&[("a", "abc")]);
        let e = p.get("a", 0.0).unwrap_err().to_string();
        assert_eq!(e, "parameter `a` = abc (from -p): expected a number");
        let mut p = params(&[("speed", "-3")]);
        let e = p
            .get_checked("speed", 1.0, |v: &f64| {
                if *v > 0.0 {
                    Ok(())
                } else {
                    Err("must be > 0".into())
                }
            })
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`speed` = -3") && e.contains("must be > 0"),
            "{e}"
        );
    }

    #[test]
    fn integers_are_numbers_too() {
        let mut p = params(&[("a", "2")]);
        assert_eq!(p.get("a", 0.0).unwrap(), 2.0);
    }
}
