//! The one error type of the node plumbing.

/// Start-up and runtime errors of a node, each naming what it is about.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RosError {
    /// A bad `--ros-args` argument.
    #[error("argument `{arg}`: {why}")]
    Args { arg: String, why: String },
    /// A parameter file that cannot be used.
    #[error("parameter file {file}: {why}")]
    ParamsFile { file: String, why: String },
    /// A YAML file that cannot be read or decoded (file, line, column, field).
    #[error(transparent)]
    Yaml(#[from] uv_core::YamlError),
    /// A parameter this node does not have.
    #[error("unknown parameter `{name}` (from {source_of}) for node {node}; it takes: {known}")]
    UnknownParameter {
        name: String,
        source_of: String,
        node: String,
        known: String,
    },
    /// A parameter with an unusable value.
    #[error("parameter `{name}` = {value} (from {source_of}): {why}")]
    InvalidParameter {
        name: String,
        value: String,
        source_of: String,
        why: String,
    },
    /// An invalid topic / service / node name.
    #[error("name `{name}`: {why}")]
    Name { name: String, why: String },
    /// An environment variable with an unusable value.
    #[error("environment variable {var}={value}: {why}")]
    Env {
        var: &'static str,
        value: String,
        why: String,
    },
    /// DDS / ros2-client failed.
    #[error("{what}: {why}")]
    Dds { what: String, why: String },
}

impl RosError {
    /// A DDS error with context.
    pub fn dds(what: impl Into<String>, why: impl std::fmt::Display) -> RosError {
        RosError::Dds {
            what: what.into(),
            why: why.to_string(),
        }
    }
}
