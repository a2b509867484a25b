//! The one way YAML files are read (issue 22): every parameter file of the project
//! (`params/robot.yaml`, `params/planner.yaml`, `params/rsi_stream.yaml`, import
//! parameters and machine files, RL recipes, DH tables, experiments, ROS 2 parameter
//! files) goes through [`read`] or [`from_str`], and a document that does not decode
//! gives a [`YamlError`] naming the file, line, column and the field path, e.g.
//! `params/planner.yaml:4:3: common.print_speed_mm_s: invalid type: string "fast", expected f64`.
//!
//! What the decoder cannot see (a value out of its range) each crate checks after
//! decoding and reports with the field and the limit ([`YamlError::Invalid`] or the
//! crate's own variant).

use std::path::Path;

use serde::de::DeserializeOwned;

/// A YAML document that cannot be read, decoded or accepted. (`Clone` and `PartialEq`, so
/// that the errors of configurations that are compared, such as the RSI stream's, can wrap
/// it: the OS error is kept as its message.)
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum YamlError {
    /// The file cannot be read.
    #[error("{file}: cannot read it: {os_error}")]
    Read {
        /// File name.
        file: String,
        /// The operating system's error message.
        os_error: String,
    },
    /// The text is not YAML, or not of the expected shape (unknown key, wrong type,
    /// missing field). The location is left out of the message when the decoder cannot
    /// tell it (values not from text).
    #[error("{file}{}: {why}", location(*line, *column))]
    Decode {
        /// File name (or where the values came from).
        file: String,
        /// 1-based line, 0 when the decoder cannot tell (values not from text).
        line: usize,
        /// 1-based column, 0 as for `line`.
        column: usize,
        /// The decoder's message, which starts with the field path (`sac.lr_actor: …`)
        /// when the fault is inside a mapping.
        why: String,
    },
    /// A decoded value breaks a rule of the document.
    #[error("{file}: {field}: {why}")]
    Invalid {
        /// File name.
        file: String,
        /// Dotted field path, e.g. `tool.xyz_m`.
        field: String,
        /// What is wrong, with the value and the limit.
        why: String,
    },
}

/// `:line:column`, or nothing when unknown (0).
fn location(line: usize, column: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}:{column}")
    }
}

impl YamlError {
    /// The decoder's error `e` of the document `file`.
    pub fn decode(file: &str, e: &serde_yaml::Error) -> Self {
        let (line, column) = e.location().map_or((0, 0), |l| (l.line(), l.column()));
        let mut why = e.to_string().replace('\n', " ");
        // serde_yaml ends its message with the location, which the error gives already
        let suffix = format!(" at line {line} column {column}");
        if line > 0 && why.ends_with(&suffix) {
            why.truncate(why.len() - suffix.len());
        }
        YamlError::Decode {
            file: file.to_owned(),
            line,
            column,
            why,
        }
    }

    /// The file named in the error.
    pub fn file(&self) -> &str {
        match self {
            YamlError::Read { file, .. }
            | YamlError::Decode { file, .. }
            | YamlError::Invalid { file, .. } => file,
        }
    }
}

/// Read and decode the YAML file `path`.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, YamlError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| YamlError::Read {
        file: file.clone(),
        os_error: e.to_string(),
    })?;
    from_str(&file, &text)
}

/// Decode YAML `text`; `file` names it in errors.
pub fn from_str<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, YamlError> {
    serde_yaml::from_str(text).map_err(|e| YamlError::decode(file, &e))
}

/// Decode a YAML value (e.g. a document merged from several files, or a node's
/// parameters); `file` says where the values came from.
pub fn from_value<T: DeserializeOwned>(
    file: &str,
    value: serde_yaml::Value,
) -> Result<T, YamlError> {
    serde_yaml::from_value(value).map_err(|e| YamlError::decode(file, &e))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        speed_mm_s: f64,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        name: String,
        inner: Inner,
    }

    #[test]
    fn errors_name_file_line_column_and_field() {
        let e = from_str::<Doc>("p.yaml", "name: a\ninner:\n  speed_mm_s: fast\n").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("p.yaml:3:"), "{msg}");
        assert!(msg.contains("inner.speed_mm_s: invalid type"), "{msg}");
        assert!(!msg.contains(" at line "), "location given twice: {msg}");
        let e = from_str::<Doc>("p.yaml", "name: a\ninner: {speed_mm_s: 1}\nbogus: 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `bogus`"), "{e}");
        let e = read::<Doc>(Path::new("/nonexistent/p.yaml")).unwrap_err();
        assert!(matches!(e, YamlError::Read { .. }));
        assert_eq!(e.file(), "/nonexistent/p.yaml");
        let v: serde_yaml::Value = serde_yaml::from_str("name: 3").unwrap();
        let e = from_value::<Doc>("node parameters", v)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("node parameters: invalid type"), "{e}");
    }

    #[test]
    fn a_good_document_decodes() {
        let d: Doc = from_str("p.yaml", "name: a\ninner: {speed_mm_s: 2.5}\n").unwrap();
        assert_eq!(d.inner.speed_mm_s, 2.5);
        assert_eq!(d.name, "a");
    }
}
