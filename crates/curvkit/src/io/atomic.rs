//! Writing a file so that nobody ever sees half of it.
//!
//! Every writer of the library streams into an [`AtomicFile`]: a temporary sibling of the target
//! (same folder, so that the final rename stays on one file system) named
//! `.NAME.curvkit-PID.tmp`, renamed over the target only once it is complete. A failed write
//! removes the temporary file; a killed process leaves it behind under that recognisable name,
//! and the next [`AtomicFile::create`] in the same folder removes it
//! ([`remove_stale_temporaries`]).
//!
//! The file is not synced to the disk before the rename. A sync guards only against a power
//! loss or kernel crash in the seconds after the write, which no reader of the file (ParaView,
//! VTK, NumPy) guards against either, and it made every large output wait for the disk: 0.15 s
//! of the 0.7 s the 1M-vertex mesh's 90 MB `.vtp` took to write. Readers and killed processes,
//! which the rename is for, never see half a file either way.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use crate::{Error, Result};

/// What follows the process id in a temporary file's name.
const SUFFIX: &str = ".tmp";
/// What precedes the process id in a temporary file's name (after `.NAME`).
const MARKER: &str = ".curvkit-";
/// A temporary file older than this is stale even where its process cannot be looked up (no
/// `/proc`) or its id was reused: no write of curvkit takes a day.
pub const STALE_AGE: Duration = Duration::from_secs(24 * 3600);

/// A file being written: bytes go to the temporary sibling of the target, and [`commit`]
/// renames it into place. Dropped without a commit (an error, a panic), it removes the
/// temporary file, so the target keeps its old content or stays absent.
///
/// [`commit`]: AtomicFile::commit
pub struct AtomicFile {
    target: PathBuf,
    temporary: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file for `target`, after removing the stale temporaries of killed
    /// runs in its folder.
    pub fn create(target: &Path) -> Result<AtomicFile> {
        let temporary = temporary_path(target, std::process::id())?;
        remove_stale_temporaries(folder_of(target));
        let file = File::create(&temporary).map_err(|e| Error::io(target, e))?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temporary,
            file: Some(BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// Flushes the temporary file and renames it over the target.
    pub fn commit(mut self) -> Result<()> {
        let target = self.target.clone();
        let result = (|| {
            let file = self
                .file
                .take()
                .ok_or_else(|| std::io::Error::other("already committed"))?;
            drop(file.into_inner().map_err(|e| e.into_error())?);
            std::fs::rename(&self.temporary, &self.target)
        })();
        if result.is_err() {
            // the file is closed already, so Drop would not remove it
            let _ = std::fs::remove_file(&self.temporary);
        }
        result.map_err(|e| Error::io(target, e))
    }

    /// The path the file will have once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }
}

impl Write for AtomicFile {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(file) => file.write(bytes),
            None => Err(std::io::Error::other("file already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.file {
            Some(file) => file.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// Writes `bytes` to `path` through an [`AtomicFile`].
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes).map_err(|e| Error::io(path, e))?;
    file.commit()
}

/// Streams `write`'s output to `path` through an [`AtomicFile`]: the target appears complete
/// or not at all. An I/O error inside `write` names `path`.
pub fn write_streaming(
    path: &Path,
    write: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
) -> Result<()> {
    let mut file = AtomicFile::create(path)?;
    write(&mut file).map_err(|e| Error::io(path, e))?;
    file.commit()
}

/// Checks, before any work, that `target` can be written: its folder exists and a file can be
/// created in it (a probe under the temporary name, removed at once), and it is not a folder.
pub fn check_writable(target: &Path) -> Result<()> {
    let folder = folder_of(target);
    if !folder.is_dir() {
        return Err(refused(
            target,
            format!(
                "cannot write here: the folder {} does not exist",
                folder.display()
            ),
        ));
    }
    if target.is_dir() {
        return Err(refused(target, "is a folder, not a file".into()));
    }
    let probe = temporary_path(target, std::process::id())?;
    File::create(&probe).map_err(|e| {
        refused(
            target,
            format!("cannot write in the folder {}: {e}", folder.display()),
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// An I/O error on `target` with a message of our own.
fn refused(target: &Path, message: String) -> Error {
    Error::io(target, std::io::Error::other(message))
}

/// `.NAME.curvkit-PID.tmp` beside `target`.
pub fn temporary_path(target: &Path, pid: u32) -> Result<PathBuf> {
    let name = target
        .file_name()
        .ok_or_else(|| Error::InvalidInput(format!("{} names no file", target.display())))?;
    let mut temporary = std::ffi::OsString::from(".");
    temporary.push(name);
    temporary.push(format!("{MARKER}{pid}{SUFFIX}"));
    Ok(target.with_file_name(temporary))
}

/// The process id in a temporary file's name, `None` for any other name.
fn temporary_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(SUFFIX)?;
    let (stem, pid) = rest.rsplit_once(MARKER)?;
    if stem.is_empty() || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Removes the temporary files of killed runs from `folder`: those whose process is no longer
/// running (looked up in `/proc`, where there is one) and any older than [`STALE_AGE`]. The
/// current process's own files and every other name are left alone; failures are ignored (the
/// folder may be shared, the file gone already).
pub fn remove_stale_temporaries(folder: &Path) {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    let own = std::process::id();
    let processes_visible = Path::new("/proc/self").exists();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temporary_pid) else {
            continue;
        };
        if pid == own {
            continue;
        }
        let dead = processes_visible && !Path::new(&format!("/proc/{pid}")).exists();
        let old = entry
            .metadata()
            .ok()
            .and_then(|m| m.modified().ok())
            .and_then(|t| SystemTime::now().duration_since(t).ok())
            .is_some_and(|age| age > STALE_AGE);
        if dead || old {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The folder `path` is in (`.` for a bare file name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("curvkit-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = scratch("replace");
        let path = dir.join("out.json");
        std::fs::write(&path, "old").unwrap();
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(names.len(), 1, "{names:?}");
        // a directory in the way: an error, the temporary removed
        let blocked = dir.join("sub");
        std::fs::create_dir_all(blocked.join("x")).unwrap();
        assert!(write_atomically(&blocked, b"data").is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_stream_leaves_neither_target_nor_temporary() {
        let dir = scratch("fail");
        let path = dir.join("out.xyz");
        let result = write_streaming(&path, |file| {
            file.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(result.is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporaries_of_dead_processes_are_removed_and_others_kept() {
        let dir = scratch("stale");
        let target = dir.join("out.vtp");
        // no process has an id near u32::MAX (Linux caps them at 2²²): stale where /proc exists
        let dead = temporary_path(&target, u32::MAX - 1).unwrap();
        let running = temporary_path(&target, 1).unwrap();
        let unrelated = dir.join(".out.vtp.tmp");
        for file in [&dead, &running, &unrelated] {
            std::fs::write(file, "x").unwrap();
        }
        write_atomically(&target, b"new").unwrap();
        assert_eq!(dead.exists(), !Path::new("/proc/self").exists());
        assert!(running.exists() && unrelated.exists() && target.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporary_names_round_trip_and_others_do_not_parse() {
        let path = temporary_path(Path::new("a/b.vtp"), 42).unwrap();
        assert_eq!(path, Path::new("a/.b.vtp.curvkit-42.tmp"));
        assert_eq!(temporary_pid(".b.vtp.curvkit-42.tmp"), Some(42));
        for other in [
            ".b.vtp.tmp",
            "b.vtp.curvkit-42.tmp",
            ".curvkit-42.tmp",
            ".b.curvkit-x.tmp",
        ] {
            assert_eq!(temporary_pid(other), None, "{other}");
        }
    }

    #[test]
    fn writability_is_checked_before_work() {
        let dir = scratch("check");
        assert!(check_writable(&dir.join("out.vtp")).is_ok());
        let missing = check_writable(&dir.join("missing/out.vtp")).unwrap_err();
        assert!(missing.to_string().contains("does not exist"), "{missing}");
        assert!(check_writable(&dir).is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
