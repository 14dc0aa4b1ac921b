//! One run per output folder: an advisory lock on `<folder>/.ttwr-sim.lock`, held while the
//! lock value lives and released by the system when the process ends, however it ends. The
//! file is removed when the lock is dropped, so a finished run leaves no trace of it; a run
//! that opened the file just before it was removed finds, once it holds the lock, that the
//! path no longer names its file, and starts over.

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
        loop {
            let file = OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .map_err(|e| SimError::file(&path, e))?;
            match file.try_lock() {
                Ok(()) if names_file(&path, &file) => return Ok(Self { _file: file, path }),
                Ok(()) => {} // the holder before removed the file between our open and lock
                Err(TryLockError::WouldBlock) => return Err(SimError::FolderInUse(dir.to_owned())),
                Err(TryLockError::Error(e)) => return Err(SimError::file(&path, e)),
            }
        }
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still held (the file closes after this body), so no other run can
        // hold a file that is then removed under it. A failure leaves an empty file, harmless.
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether `path` still names the open `file`.
#[cfg(unix)]
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether `path` still names the open `file` (where files have no identity to compare, that
/// the path exists: a file that is open cannot be removed there).
#[cfg(not(unix))]
fn names_file(path: &Path, _file: &File) -> bool {
    path.exists()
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
        assert!(!dir.join(LOCK_FILE).exists(), "a released lock leaves no file behind");
        let b = FolderLock::acquire(&dir).unwrap();
        assert!(b.path().exists());
        drop(b);
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
