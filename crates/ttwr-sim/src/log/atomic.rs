//! Outputs that appear whole or not at all: a file is written under a temporary name in its
//! own folder (`<stem>.incomplete.<ext>`, the Python package's spelling too) and renamed into
//! place once complete, so that an interrupted re-run never replaces an earlier complete output
//! with a partial one. The extension stays last so that a tool that opens files by it (Foxglove
//! for a killed run's `.mcap`) still does.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::SimError;

/// The tag of a file being written (`temp_path`).
pub const INCOMPLETE_TAG: &str = "incomplete";

/// The temporary name of `dest` while it is written: `<stem>.incomplete.<ext>` (`run.mcap` →
/// `run.incomplete.mcap`), same folder.
pub fn temp_path(dest: &Path) -> PathBuf {
    tagged_path(dest, INCOMPLETE_TAG)
}

/// Whether a file name is a file being written (or left by a killed run): `temp_path`'s
/// spelling, `<stem>.incomplete.<ext>` or `<stem>.incomplete`.
pub fn is_temp_name(name: &str) -> bool {
    let tag = format!(".{INCOMPLETE_TAG}");
    name.ends_with(&tag) || name.contains(&format!("{tag}."))
}

/// `dest` with `tag` before its extension: `run.mcap` → `run.<tag>.mcap`.
pub fn tagged_path(dest: &Path, tag: &str) -> PathBuf {
    let stem = dest.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    match dest.extension() {
        Some(ext) => dest.with_file_name(format!("{stem}.{tag}.{}", ext.to_string_lossy())),
        None => dest.with_file_name(format!("{stem}.{tag}")),
    }
}

/// Creates `temp_path(dest)` (and `dest`'s folder) for writing.
///
/// # Errors
/// I/O errors, naming the file.
pub fn create_temp(dest: &Path) -> Result<(File, PathBuf), SimError> {
    if let Some(dir) = dest.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| SimError::file(dir, e))?;
    }
    let tmp = temp_path(dest);
    let f = File::create(&tmp).map_err(|e| SimError::file(&tmp, e))?;
    Ok((f, tmp))
}

/// Moves the finished temporary file `tmp` to `dest`: its data reach the disk first, so that
/// `dest` is always either the old file or the new one, whole.
///
/// An earlier file at `dest` is released after the rename, off the caller's thread (Linux): a
/// rename over a file makes the kernel free the old file's pages and blocks inside the rename,
/// which for a log of tens of MB costs the writer thread milliseconds (docs/performance.md,
/// "Why the log writer is as it is"). Held open across the rename, the old file is freed when a
/// short-lived thread closes it; the rename itself stays the one atomic step.
///
/// # Errors
/// I/O errors, naming the file.
pub fn place(tmp: &Path, dest: &Path) -> Result<(), SimError> {
    File::open(tmp).and_then(|f| f.sync_all()).map_err(|e| SimError::file(tmp, e))?;
    let replaced = held_for_release(dest);
    std::fs::rename(tmp, dest).map_err(|e| SimError::file(dest, e))?;
    release(replaced);
    Ok(())
}

/// Below this size a replaced file is freed by the rename itself: starting a thread costs more
/// than freeing a few pages (a run's summary, a small log).
const RELEASE_APART_BYTES: u64 = 1 << 20;

/// The file at `dest`, if any, opened so that replacing its name does not free it yet (Linux;
/// elsewhere nothing is held, and the rename frees it as before). Only a regular file of at
/// least [`RELEASE_APART_BYTES`] is held:
/// the one open neither blocks (`O_NONBLOCK`: a named pipe there would wait for a writer) nor
/// follows a link (`O_NOFOLLOW`: the rename replaces the link, not its target), so nothing
/// swapped in between a check and the open can stall the writer.
#[cfg(target_os = "linux")]
fn held_for_release(dest: &Path) -> Option<File> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOFOLLOW)
        .open(dest)
        .ok()?;
    file.metadata().is_ok_and(|m| m.is_file() && m.len() >= RELEASE_APART_BYTES).then_some(file)
}

#[cfg(not(target_os = "linux"))]
fn held_for_release(_dest: &Path) -> Option<File> {
    None
}

/// Closes a replaced file on a thread of its own, so that the kernel frees it there; where no
/// thread can be started, here.
fn release(replaced: Option<File>) {
    let Some(file) = replaced else { return };
    // A thread that cannot start drops its closure, and the file with it, here.
    let _ = std::thread::Builder::new().name("ttwr-release".into()).spawn(move || drop(file));
}

/// Writes `bytes` to `dest` through a temporary file.
///
/// # Errors
/// I/O errors, naming the file; the temporary file is then removed.
pub fn write_atomically(dest: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let (mut f, tmp) = create_temp(dest)?;
    let r = f.write_all(bytes).map_err(|e| SimError::file(&tmp, e));
    drop(f);
    let r = r.and_then(|()| place(&tmp, dest));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn names_and_replacement() {
        assert_eq!(temp_path(Path::new("o/a.mcap")), Path::new("o/a.incomplete.mcap"));
        assert_eq!(temp_path(Path::new("o/summary.json")), Path::new("o/summary.incomplete.json"));
        assert!(is_temp_name("a.incomplete.mcap") && is_temp_name("a.incomplete"));
        assert!(
            !is_temp_name("a.mcap") && !is_temp_name("incomplete.mcap") && !is_temp_name("a.partial.mcap")
        );
        assert_eq!(tagged_path(Path::new("o/a.mcap"), "partial"), Path::new("o/a.partial.mcap"));
        assert_eq!(tagged_path(Path::new("o/a"), "partial"), Path::new("o/a.partial"));
        let dir = std::env::temp_dir().join(format!("ttwr-atomic-{}", std::process::id()));
        let dest = dir.join("s.json");
        write_atomically(&dest, b"one").unwrap();
        write_atomically(&dest, b"two").unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"two");
        assert!(!temp_path(&dest).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Each replacement is at `dest` whole as soon as `place` returns, while the file it
    /// replaced is released elsewhere: a reader that had the old one open still reads it whole;
    /// a folder in the way is an error naming it and stays.
    #[test]
    fn a_replaced_file_is_released_and_the_new_one_is_whole_at_once() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("run.mcap");
        let mut reader: Option<(File, Vec<u8>)> = None;
        for k in 0..20u8 {
            // Sizes on both sides of RELEASE_APART_BYTES: freed by the rename, and apart.
            let bytes = vec![k; 200_000 + 600_000 * usize::from(k % 5)];
            write_atomically(&dest, &bytes).unwrap();
            assert_eq!(std::fs::read(&dest).unwrap(), bytes, "replacement {k}");
            if let Some((mut old, want)) = reader.take() {
                let mut got = Vec::new();
                std::io::Read::read_to_end(&mut old, &mut got).unwrap();
                assert_eq!(got, want, "an open reader of the replaced file reads it whole");
            }
            reader = Some((File::open(&dest).unwrap(), bytes));
        }
        // A link in the way is replaced itself; its target stays as it was.
        let target = dir.path().join("target.bin");
        std::fs::write(&target, b"kept").unwrap();
        #[cfg(unix)]
        {
            let link = dir.path().join("link.mcap");
            std::os::unix::fs::symlink(&target, &link).unwrap();
            write_atomically(&link, b"new").unwrap();
            assert_eq!(std::fs::read(&link).unwrap(), b"new");
            assert!(!std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
            assert_eq!(std::fs::read(&target).unwrap(), b"kept");
        }
        // A named pipe in the way is replaced without being opened (an open would wait for a
        // writer forever).
        #[cfg(target_os = "linux")]
        {
            let fifo = dir.path().join("pipe.mcap");
            let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
            // SAFETY: mkfifo reads the NUL-terminated path `c` and nothing else.
            #[allow(unsafe_code)]
            let made = unsafe { libc::mkfifo(c.as_ptr(), 0o600) } == 0;
            assert!(made);
            let (tx, rx) = std::sync::mpsc::channel();
            let path = fifo.clone();
            std::thread::spawn(move || {
                let _ = tx.send(write_atomically(&path, b"log").map_err(|e| e.to_string()));
            });
            let placed = rx.recv_timeout(std::time::Duration::from_secs(10));
            assert_eq!(placed, Ok(Ok(())), "placing over a pipe must not wait");
            assert_eq!(std::fs::read(&fifo).unwrap(), b"log");
        }
        let folder = dir.path().join("taken");
        std::fs::create_dir(&folder).unwrap();
        let e = write_atomically(&folder, b"x").unwrap_err().to_string();
        assert!(e.contains("taken"), "{e}");
        assert!(folder.is_dir());
    }
}
