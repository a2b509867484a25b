//! The latest `/reference_path` with its `/reference_path_print` flags, paired by stamp,
//! converted once per new path.

use std::sync::Arc;

use ros2_client::Subscription;
use uv_core::reference::ReferencePath;
use uv_print_msgs::nav_msgs::Path;
use uv_print_msgs::PrintFlags;

use crate::convert::{self, ConvertError};

/// Why there is no reference path to plan or score against.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// Nothing arrived on `reference_path`, and the request carried no path.
    #[error("no reference path received yet on reference_path; start cnc_importer or send the path in the request")]
    NoneReceived,
    /// The latest `reference_path` message cannot be used (kept, converted once).
    #[error("latest reference_path: {0}")]
    Latest(Arc<ConvertError>),
    /// The request's own path cannot be used.
    #[error(transparent)]
    Request(#[from] ConvertError),
}

/// What the node knows of the reference path.
#[derive(Debug, Default)]
pub struct LatestReference {
    path: Option<Path>,
    flags: Option<PrintFlags>,
    converted: Option<Result<ReferencePath, Arc<ConvertError>>>,
}

impl LatestReference {
    /// Takes whatever arrived on the two subscriptions; true when the reference changed.
    pub fn poll(&mut self, paths: &Subscription<Path>, flags: &Subscription<PrintFlags>) -> bool {
        let mut changed = false;
        while let Ok(Some((f, _))) = flags.take() {
            self.on_flags(f);
            changed = true;
        }
        while let Ok(Some((p, _))) = paths.take() {
            self.on_path(p);
            changed = true;
        }
        changed
    }

    /// A `reference_path` message arrived: it is the latest path from now on.
    pub fn on_path(&mut self, path: Path) {
        log::info!("reference_path: {} poses", path.poses.len());
        self.path = Some(path);
        self.converted = None;
    }

    /// A `reference_path_print` message arrived: its flags apply to the path of its stamp.
    pub fn on_flags(&mut self, flags: PrintFlags) {
        self.flags = Some(flags);
        self.converted = None;
    }

    /// The reference path (print flags applied when they belong to this path).
    pub fn get(&mut self) -> Result<&ReferencePath, ReferenceError> {
        if self.converted.is_none() {
            let Some(path) = &self.path else {
                return Err(ReferenceError::NoneReceived);
            };
            let (print, lines): (&[bool], &[u32]) = match &self.flags {
                Some(f)
                    if f.header.stamp == path.header.stamp && f.print.len() == path.poses.len() =>
                {
                    (
                        &f.print,
                        if f.source_line.len() == path.poses.len() {
                            &f.source_line
                        } else {
                            &[]
                        },
                    )
                }
                _ => (&[], &[]),
            };
            self.converted =
                Some(convert::reference_from_msg(path, print, lines).map_err(Arc::new));
        }
        match &self.converted {
            Some(Ok(r)) => Ok(r),
            Some(Err(e)) => Err(ReferenceError::Latest(Arc::clone(e))),
            // set just above
            None => Err(ReferenceError::NoneReceived),
        }
    }

    /// The reference of a request: its own path when it has poses, else the latest one.
    pub fn for_request(
        &mut self,
        path: &Path,
        print: &[bool],
    ) -> Result<ReferencePath, ReferenceError> {
        if path.poses.is_empty() {
            self.get().cloned()
        } else {
            Ok(convert::reference_from_msg(path, print, &[])?)
        }
    }
}
