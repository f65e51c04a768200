//! A results directory written in full or not at all: the files go into a
//! hidden sibling `.<name>.partial-<pid>`, which [`Staged::finish`] renames
//! to the final name once everything is written; a job that fails drops the
//! stage and its partial files with it. An existing, non-empty results
//! directory is refused up front (nothing a user has is overwritten).

use std::path::{Path, PathBuf};

use miette::{IntoDiagnostic, Result, WrapErr, miette};

/// A directory being written.
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    partial: PathBuf,
    finished: bool,
}

impl Staged {
    /// Stages `target`, which must not exist or be an empty directory.
    pub fn new(target: &Path) -> Result<Staged> {
        if target.exists() {
            let empty = std::fs::read_dir(target)
                .map(|mut d| d.next().is_none())
                .unwrap_or(false);
            if !empty {
                return Err(miette!(
                    "{} already exists: choose another --out (results are never overwritten)",
                    target.display()
                ));
            }
        }
        let name = target
            .file_name()
            .map_or("results".into(), |n| n.to_string_lossy().into_owned());
        let parent = target.parent().unwrap_or(Path::new("."));
        let partial = parent.join(format!(".{name}.partial-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&partial);
        std::fs::create_dir_all(&partial)
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot create {}", partial.display()))?;
        Ok(Staged {
            target: target.to_path_buf(),
            partial,
            finished: false,
        })
    }

    /// Where the files go while the job runs.
    pub fn dir(&self) -> &Path {
        &self.partial
    }

    /// Moves the complete results into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        if self.target.exists() {
            // An empty directory (checked in `new`); rename cannot replace it.
            std::fs::remove_dir(&self.target)
                .into_diagnostic()
                .wrap_err_with(|| {
                    format!(
                        "{} appeared while the job ran (results are never overwritten)",
                        self.target.display()
                    )
                })?;
        }
        std::fs::rename(&self.partial, &self.target)
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot move the results to {}", self.target.display()))?;
        self.finished = true;
        Ok(self.target.clone())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}
