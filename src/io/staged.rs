//! Output folders that appear whole or not at all: built under a temporary name beside the
//! target and renamed into place when complete, so that a refused or failed run leaves the
//! target as it found it (a file's counterpart is [`crate::error::write_file`]).

use std::path::{Path, PathBuf};

use crate::error::{check_output_dir, partial_path, Error, Result};

/// A folder being built for `target`.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts a folder for `target`, which must not exist or be an empty folder: a run
    /// never replaces existing results (the caller removes them first when asked to).
    pub fn new(target: &Path) -> Result<Self> {
        check_output_dir(target)?;
        if target.exists() && !is_empty_dir(target) {
            return Err(Error::Parse {
                path: target.to_owned(),
                reason: "already exists and is not empty; give --force to replace it".into(),
            });
        }
        let partial = partial_path(target);
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(Error::io(&partial))?;
        }
        std::fs::create_dir_all(&partial).map_err(Error::io(&partial))?;
        Ok(StagedDir {
            target: target.to_owned(),
            partial,
            committed: false,
        })
    }

    /// Where to write the folder's contents meanwhile.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Renames the finished folder into place.
    pub fn commit(mut self) -> Result<()> {
        if self.target.exists() {
            // Empty, as `new` checked: rename does not replace a folder on every platform.
            std::fs::remove_dir(&self.target).map_err(Error::io(&self.target))?;
        }
        std::fs::rename(&self.partial, &self.target).map_err(Error::io(&self.target))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}

fn is_empty_dir(path: &Path) -> bool {
    std::fs::read_dir(path).is_ok_and(|mut d| d.next().is_none())
}
