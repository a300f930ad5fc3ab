//! Atomic file writing: a reader never sees a half-written report.
//!
//! The bytes go to a temporary file in the destination's folder (same file system), which is
//! flushed to disk and then renamed over the destination; the folder is then flushed too, so
//! that a crash leaves the old file or the new one, never a torn one. The temporary is
//! `.NAME.tmp-PID.EXT` (hidden, named after the writer's process); one left by a killed run is
//! removed by the next write of the same file (`qftr_scenarios::remove_leftovers`).

use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A file could not be written.
#[derive(Debug, Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The destination.
    pub path: PathBuf,
    /// What the file system said.
    #[source]
    pub source: std::io::Error,
}

impl WriteError {
    fn new(path: &Path, source: std::io::Error) -> Self {
        Self {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// The temporary path used while `path` is being written: a hidden file in the same folder
/// that keeps the extension (plotters picks the image format from it).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_owned());
    let tmp = match path.extension() {
        Some(ext) => format!(
            ".{}.tmp-{}.{}",
            name,
            std::process::id(),
            ext.to_string_lossy()
        ),
        None => format!(".{}.tmp-{}", name, std::process::id()),
    };
    path.with_file_name(tmp)
}

/// Removes the temporaries that killed runs left while writing `path`.
fn remove_leftovers_of(path: &Path) {
    if let Some(name) = path.file_name() {
        let dir = path.parent().unwrap_or(Path::new("."));
        qftr_scenarios::remove_leftovers(dir, &name.to_string_lossy());
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
/// Creates the parent folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| WriteError::new(path, e))?;
    }
    remove_leftovers_of(path);
    let tmp = temp_path(path);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| WriteError::new(path, e))?;
    qftr_scenarios::sync_dir(path.parent().unwrap_or(Path::new(".")));
    Ok(())
}

/// Produces `path` atomically with `produce`, which must write the whole file at the path
/// it is given (a temporary path with the same extension), then renames it into place.
pub fn produce_atomic<E>(
    path: &Path,
    produce: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), AtomicProduceError<E>> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| AtomicProduceError::Io(WriteError::new(path, e)))?;
    }
    remove_leftovers_of(path);
    let tmp = temp_path(path);
    if let Err(e) = produce(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(AtomicProduceError::Produce(e));
    }
    // The producer closed its file; flush it to disk before it replaces the old one.
    std::fs::File::open(&tmp)
        .and_then(|f| f.sync_all())
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            AtomicProduceError::Io(WriteError::new(path, e))
        })?;
    qftr_scenarios::sync_dir(path.parent().unwrap_or(Path::new(".")));
    Ok(())
}

/// Why [`produce_atomic`] failed.
#[derive(Debug, Error)]
pub enum AtomicProduceError<E> {
    /// The producer failed.
    #[error("{0}")]
    Produce(E),
    /// The folder or the rename failed.
    #[error(transparent)]
    Io(WriteError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces_without_leaving_temporaries() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub").join("report.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn temp_path_keeps_folder_and_extension() {
        let t = temp_path(Path::new("out/fig.png"));
        assert_eq!(t.parent(), Some(Path::new("out")));
        assert_eq!(t.extension().unwrap(), "png");
    }

    #[test]
    fn failing_producer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        let r = produce_atomic(&p, |tmp| {
            std::fs::write(tmp, b"partial").unwrap();
            Err::<(), _>("boom")
        });
        assert!(matches!(r, Err(AtomicProduceError::Produce("boom"))));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn unwritable_destination_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("plain");
        std::fs::write(&file, b"x").unwrap();
        // A path under a regular file cannot be created.
        let p = file.join("report.json");
        let e = write_atomic(&p, b"y").unwrap_err();
        assert!(e.to_string().contains("report.json"), "{e}");
    }
}
