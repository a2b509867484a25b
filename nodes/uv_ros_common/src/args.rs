//! `--ros-args` as rcl reads them: `-p name:=value`, `--params-file FILE`,
//! `-r from:=to` (`__node`, `__ns` and name remapping), `--log-level LEVEL`; then the
//! parameters of this node from the files (keys `node`, `/ns/node`, `/**`, `/**/node`,
//! each with `ros__parameters`) overridden by `-p`, in that order.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_yaml::Value;

use crate::error::RosError;

/// A `-r from:=to` rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remap {
    /// Name as the node uses it (relative or absolute).
    pub from: String,
    /// Name it is replaced by.
    pub to: String,
}

/// The parsed `--ros-args` of a node.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosArgs {
    /// `-r __node:=…`.
    pub node_name: Option<String>,
    /// `-r __ns:=…`.
    pub namespace: Option<String>,
    /// Name remapping rules in order.
    pub remaps: Vec<Remap>,
    /// `--params-file` in order.
    pub params_files: Vec<PathBuf>,
    /// `-p name:=value` in order (value as YAML).
    pub params: Vec<(String, Value)>,
    /// `--log-level`.
    pub log_level: Option<log::LevelFilter>,
    /// Arguments outside `--ros-args … --` (after the program name).
    pub other: Vec<String>,
}

fn split_assign<'a>(arg: &'a str, flag: &str) -> Result<(&'a str, &'a str), RosError> {
    arg.split_once(":=")
        .filter(|(a, _)| !a.is_empty())
        .ok_or_else(|| RosError::Args {
            arg: format!("{flag} {arg}"),
            why: "expected NAME:=VALUE".into(),
        })
}

/// A `-p` / params-file value: YAML scalars and lists, as rcl parses them.
pub fn parse_value(text: &str) -> Value {
    serde_yaml::from_str::<Value>(text).unwrap_or_else(|_| Value::String(text.to_owned()))
}

/// `debug`, `info`, `warn`, `error`, `fatal` (= error), `unset` / `none` (= off).
pub fn parse_level(text: &str) -> Option<log::LevelFilter> {
    Some(match text.to_ascii_lowercase().as_str() {
        "debug" => log::LevelFilter::Debug,
        "info" => log::LevelFilter::Info,
        "warn" | "warning" => log::LevelFilter::Warn,
        "error" | "fatal" => log::LevelFilter::Error,
        "none" | "unset" | "off" => log::LevelFilter::Off,
        "trace" => log::LevelFilter::Trace,
        _ => return None,
    })
}

impl RosArgs {
    /// Parses the process arguments after the program name.
    pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<RosArgs, RosError> {
        let mut out = RosArgs::default();
        let mut it = args.into_iter();
        let mut in_ros = false;
        while let Some(arg) = it.next() {
            if !in_ros {
                if arg == "--ros-args" {
                    in_ros = true;
                } else {
                    out.other.push(arg);
                }
                continue;
            }
            let mut value_of = |flag: &str| {
                it.next().ok_or_else(|| RosError::Args {
                    arg: flag.to_owned(),
                    why: "needs a value".into(),
                })
            };
            match arg.as_str() {
                "--" => in_ros = false,
                "--ros-args" => {}
                "-p" | "--param" => {
                    let v = value_of(&arg)?;
                    let (name, value) = split_assign(&v, &arg)?;
                    out.params.push((name.to_owned(), parse_value(value)));
                }
                "-r" | "--remap" => {
                    let v = value_of(&arg)?;
                    let (from, to) = split_assign(&v, &arg)?;
                    // `node_name:from:=to` applies to one node only; this process has one
                    let from = from.rsplit_once(':').map_or(from, |(_, f)| f);
                    match from {
                        "__node" | "__name" => out.node_name = Some(to.to_owned()),
                        "__ns" => out.namespace = Some(to.to_owned()),
                        _ => out.remaps.push(Remap {
                            from: from.to_owned(),
                            to: to.to_owned(),
                        }),
                    }
                }
                "--params-file" => out.params_files.push(PathBuf::from(value_of(&arg)?)),
                "--log-level" => {
                    let v = value_of(&arg)?;
                    // `--log-level LEVEL` or `--log-level logger:=LEVEL` (applied to all)
                    let level_text = v.split_once(":=").map_or(v.as_str(), |(_, l)| l);
                    out.log_level =
                        Some(parse_level(level_text).ok_or_else(|| RosError::Args {
                            arg: format!("--log-level {v}"),
                            why: "expected debug, info, warn, error or fatal".into(),
                        })?);
                }
                "-e" | "--enclave" => {
                    value_of(&arg)?;
                    return Err(RosError::Args {
                        arg,
                        why: "security enclaves are not supported".into(),
                    });
                }
                "--disable-rosout-logs"
                | "--disable-stdout-logs"
                | "--enable-stdout-logs"
                | "--enable-rosout-logs"
                | "--disable-external-lib-logs" => {}
                other => {
                    return Err(RosError::Args {
                        arg: other.to_owned(),
                        why: "unknown --ros-args flag".into(),
                    })
                }
            }
        }
        Ok(out)
    }

    /// The node's final name.
    pub fn node_name(&self, default: &str) -> String {
        self.node_name.clone().unwrap_or_else(|| default.to_owned())
    }

    /// The node's final namespace (always absolute, no trailing `/` except the root).
    pub fn namespace(&self) -> String {
        let ns = self.namespace.clone().unwrap_or_else(|| "/".to_owned());
        let ns = if ns.starts_with('/') {
            ns
        } else {
            format!("/{ns}")
        };
        if ns.len() > 1 {
            ns.trim_end_matches('/').to_owned()
        } else {
            ns
        }
    }

    /// Parameters of node `name` in `namespace`: files in order, then `-p` in order.
    pub fn parameters(
        &self,
        name: &str,
        namespace: &str,
    ) -> Result<BTreeMap<String, (Value, String)>, RosError> {
        let mut out = BTreeMap::new();
        for file in &self.params_files {
            for (k, v) in params_from_file(file, name, namespace)? {
                out.insert(k, (v, file.display().to_string()));
            }
        }
        for (k, v) in &self.params {
            out.insert(k.clone(), (v.clone(), "-p".to_owned()));
        }
        Ok(out)
    }
}

fn node_key_matches(key: &str, name: &str, namespace: &str) -> bool {
    let fq = if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{namespace}/{name}")
    };
    let key = key.trim_end_matches('/');
    key == name
        || key == fq
        || key == "/**"
        || key == format!("/**/{name}")
        || key == format!("{namespace}/*")
}

fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, Value)>) {
    match value {
        Value::Mapping(m) => {
            for (k, v) in m {
                let k = match k {
                    Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_owned(),
                };
                let name = if prefix.is_empty() {
                    k
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&name, v, out);
            }
        }
        v => out.push((prefix.to_owned(), v.clone())),
    }
}

/// The parameters for one node from a ROS 2 parameter file.
pub fn params_from_file(
    file: &Path,
    name: &str,
    namespace: &str,
) -> Result<Vec<(String, Value)>, RosError> {
    let err = |why: String| RosError::ParamsFile {
        file: file.display().to_string(),
        why,
    };
    let doc: Value = uv_core::yaml::read(file)?;
    let Value::Mapping(nodes) = doc else {
        return Err(err(
            "expected `node_name: {ros__parameters: {...}}` at the top level".into(),
        ));
    };
    let mut out = Vec::new();
    for (key, body) in &nodes {
        let Value::String(key) = key else {
            return Err(err(format!("node key {key:?} is not a string")));
        };
        if !node_key_matches(key, name, namespace) {
            continue;
        }
        let Some(params) = body.get("ros__parameters") else {
            return Err(err(format!("`{key}` has no `ros__parameters` section")));
        };
        if let Value::Mapping(m) = body {
            if let Some(extra) = m.keys().find(|k| k.as_str() != Some("ros__parameters")) {
                return Err(err(format!(
                    "`{key}` has `{}` next to `ros__parameters`",
                    extra.as_str().unwrap_or("?")
                )));
            }
        }
        flatten("", params, &mut out);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_owned).collect()
    }

    #[test]
    fn parses_the_rcl_flags() {
        let a = RosArgs::parse(args(
            "x --ros-args -p a:=1.5 --param b:=hello -r __ns:=/cell1 -r __node:=p2 -r chatter:=/talk \
             --params-file f.yaml --log-level debug -- y",
        ))
        .unwrap();
        assert_eq!(a.other, ["x", "y"]);
        assert_eq!(
            a.params,
            [
                ("a".to_owned(), Value::from(1.5)),
                ("b".to_owned(), Value::from("hello"))
            ]
        );
        assert_eq!(a.namespace(), "/cell1");
        assert_eq!(a.node_name("planner"), "p2");
        assert_eq!(
            a.remaps,
            [Remap {
                from: "chatter".into(),
                to: "/talk".into()
            }]
        );
        assert_eq!(a.params_files, [PathBuf::from("f.yaml")]);
        assert_eq!(a.log_level, Some(log::LevelFilter::Debug));
    }

    #[test]
    fn rejects_bad_flags_naming_them() {
        let e = RosArgs::parse(args("--ros-args --bogus"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--bogus"), "{e}");
        let e = RosArgs::parse(args("--ros-args -p novalue"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("novalue") && e.contains(":="), "{e}");
        let e = RosArgs::parse(args("--ros-args --log-level loud"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("loud"), "{e}");
        assert!(RosArgs::parse(args("--ros-args -p")).is_err());
    }

    #[test]
    fn files_then_overrides_for_this_node_only() {
        let dir = std::env::temp_dir().join(format!("uv_ros_args_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("p.yaml");
        std::fs::write(
            &f,
            "planner:\n  ros__parameters:\n    a: 1\n    nested:\n      b: true\n\
             /cell1/planner:\n  ros__parameters:\n    c: [1.0, 2.0]\n\
             evaluator:\n  ros__parameters:\n    a: 99\n\
             /**:\n  ros__parameters:\n    d: x\n",
        )
        .unwrap();
        let a = RosArgs::parse(args(&format!(
            "--ros-args --params-file {} -p a:=2",
            f.display()
        )))
        .unwrap();
        let p = a.parameters("planner", "/cell1").unwrap();
        let keys: Vec<_> = p.keys().cloned().collect();
        assert_eq!(keys, ["a", "c", "d", "nested.b"]);
        assert_eq!(p["a"].0, Value::from(2));
        assert_eq!(p["nested.b"].0, Value::from(true));
        let p = a.parameters("planner", "/").unwrap();
        assert!(!p.contains_key("c"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
