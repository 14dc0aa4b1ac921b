//! One run per output folder: an advisory lock on `<folder>/.ttwr-sim.lock`, held while the
//! lock value lives and released by the system when the process ends, however it ends.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use crate::error::SimError;

/// Name of the lock file inside an output folder.
pub const LOCK_FILE: &str = ".ttwr-sim.lock";

/// A held lock on an output folder.
#[derive(Debug)]
pub struct FolderLock {
    _file: File,
    path: PathBuf,
}

impl FolderLock {
    /// Locks `dir` (created if missing) for this process.
    ///
    /// # Errors
    /// [`SimError::FolderInUse`] when another run holds it; I/O errors naming the file.
    pub fn acquire(dir: &Path) -> Result<Self, SimError> {
        std::fs::create_dir_all(dir).map_err(|e| SimError::file(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| SimError::file(&path, e))?;
        match file.try_lock() {
            Ok(()) => Ok(Self { _file: file, path }),
            Err(TryLockError::WouldBlock) => Err(SimError::FolderInUse(dir.to_owned())),
            Err(TryLockError::Error(e)) => Err(SimError::file(&path, e)),
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_second_lock_is_refused_until_the_first_is_dropped() {
        let dir = std::env::temp_dir().join(format!("ttwr-lock-{}", std::process::id()));
        let a = FolderLock::acquire(&dir).unwrap();
        let e = FolderLock::acquire(&dir).unwrap_err();
        assert!(e.to_string().contains("in use by another"), "{e}");
        assert!(a.path().ends_with(LOCK_FILE));
        drop(a);
        drop(FolderLock::acquire(&dir).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
