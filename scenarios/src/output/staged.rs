//! Output folders written whole or not at all (`qftr simulate`, `qftr paper`, `qftr sweep`,
//! `qftr merge`), and the cleaning of what killed runs left behind.
//!
//! A run writes every file into a hidden staging folder beside the destination,
//! `.NAME.partial-PID` (`NAME` the destination's name, `PID` the writer's process id), and
//! [`StagedDir::commit`] puts it in place in one step: on Linux by exchanging the two folders
//! with `renameat2(RENAME_EXCHANGE)` (atomic: a reader, or a crash, sees the old folder or the
//! new one), then deleting the old one; elsewhere, or on a file system without the exchange,
//! by renaming the old folder aside (`.NAME.partial-PID.old`) and the new one into place. This
//! is the pattern of the POSIX "write a temporary, fsync, rename" recipe applied to a folder
//! (as `git` and `rsync --delay-updates` do for trees).
//!
//! A run killed with SIGKILL leaves its hidden staging folder (and, in the instant after the
//! exchange, the old folder under the staging name). The next run into the same destination
//! removes every `.NAME.partial-PID*` and every `.FILE.tmp-PID*` (the per-file temporaries of
//! `qftr_bench::atomic`) whose process is gone ([`remove_leftovers`]; Linux, where `/proc`
//! says which processes live; elsewhere they stay and are harmless, being hidden). On shared
//! storage a process is judged by the local `/proc`: two runs into the same destination at once
//! from two machines are not supported (the cluster examples give each shard its own folder).

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::error::{ScenarioError, werr};

/// `out` as a folder path with a name of its own, so that the folder can be written beside
/// itself and renamed into place: `.` components dropped (`d/.` is `d`), and a path that names
/// no folder (`.`, `..`, `d/..`) resolved to an absolute one.
pub fn folder_path(out: &Path) -> PathBuf {
    // `components` drops every `.` but a leading one.
    let cleaned: PathBuf = out
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect();
    if cleaned.file_name().is_some() {
        return cleaned;
    }
    let base = if cleaned.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        cleaned
    };
    std::fs::canonicalize(&base)
        .or_else(|_| std::path::absolute(&base))
        .unwrap_or(base)
}

/// Flushes a folder's entries to disk (after a rename into it), so that a crash does not undo
/// the rename. Best effort: where a folder cannot be opened as a file (not on Unix), nothing
/// happens.
pub fn sync_dir(dir: &Path) {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Whether process `pid` may still be running (always `true` where this cannot be known).
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// The process id in a leftover's name after `marker` (`.x.partial-123`, `.x.partial-123.old`,
/// `.x.json.tmp-123.json`), if any.
fn leftover_pid(name: &str, prefix: &str, marker: &str) -> Option<u32> {
    let rest = name.strip_prefix(prefix)?.strip_prefix(marker)?;
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

/// Removes, in `dir`, the leftovers of killed runs that wrote `name` there: hidden staging
/// folders `.NAME.partial-PID*` and temporary files `.NAME.tmp-PID*` whose process `PID` is
/// gone. Returns how many were removed. Best effort: what cannot be removed stays.
pub fn remove_leftovers(dir: &Path, name: &str) -> usize {
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let prefix = format!(".{name}.");
    let mut removed = 0;
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let pid = leftover_pid(&file, &prefix, "partial-")
            .or_else(|| leftover_pid(&file, &prefix, "tmp-"));
        if pid.is_none_or(alive) {
            continue;
        }
        let p = e.path();
        let ok = if p.is_dir() && !p.is_symlink() {
            std::fs::remove_dir_all(&p).is_ok()
        } else {
            std::fs::remove_file(&p).is_ok()
        };
        removed += usize::from(ok);
    }
    removed
}

/// Exchanges two paths atomically (Linux `renameat2` with `RENAME_EXCHANGE`); `Ok(false)` when
/// the system or file system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    let cb = CString::new(b.as_os_str().as_bytes()).map_err(std::io::Error::other)?;
    // SAFETY: both paths are NUL-terminated strings that live across the call; the syscall
    // reads them and touches no other memory.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EINVAL) | Some(libc::ENOSYS) | Some(libc::EOPNOTSUPP) => Ok(false),
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<bool> {
    Ok(false)
}

/// A folder being written: files go to [`StagedDir::path`], and [`StagedDir::commit`] puts the
/// whole folder in place of the destination. Dropped without a commit (an error), it removes
/// what it wrote.
#[derive(Debug)]
pub struct StagedDir {
    out: PathBuf,
    tmp: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts writing the folder `out` (see [`folder_path`] for `.` and `..`).
    ///
    /// An existing `out` is replaced only if it is empty or holds `marker` (the file every
    /// output of this kind has: `manifest.json`, `report.json`, `sweep.json`); anything else
    /// is refused as bad input, so that a user's folder is never swept away. Leftovers of
    /// killed runs into `out` are removed first.
    pub fn new(out: &Path, marker: &str) -> Result<Self, ScenarioError> {
        let out = folder_path(out);
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let parent = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if out.exists() || out.is_symlink() {
            check_replaceable(&out, marker)?;
        }
        std::fs::create_dir_all(&parent).map_err(|e| ScenarioError::Write {
            path: out.clone(),
            source: std::io::Error::new(
                e.kind(),
                format!("cannot create its folder {}: {e}", parent.display()),
            ),
        })?;
        remove_leftovers(&parent, &name);
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(werr(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(werr(&tmp))?;
        Ok(Self {
            out,
            tmp,
            committed: false,
        })
    }

    /// The folder to write into (hidden, beside the destination).
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The destination.
    pub fn destination(&self) -> &Path {
        &self.out
    }

    /// `e` with a path inside the staging folder said as the destination's (`d/scans.clf`,
    /// not `.d.partial-123/scans.clf`): what the user asked for.
    pub fn public_error(&self, e: ScenarioError) -> ScenarioError {
        let public = |p: PathBuf| match p.strip_prefix(&self.tmp) {
            Ok(rest) => self.out.join(rest),
            Err(_) => p,
        };
        match e {
            ScenarioError::Write { path, source } => ScenarioError::Write {
                path: public(path),
                source,
            },
            ScenarioError::Mcap { path, message } => ScenarioError::Mcap {
                path: public(path),
                message,
            },
            other => other,
        }
    }

    /// Flushes every file written to disk, then puts the folder in place of the destination
    /// (replacing an earlier output) and flushes the parent folder.
    pub fn commit(mut self) -> Result<PathBuf, ScenarioError> {
        sync_tree(&self.tmp).map_err(|e| self.public_error(e))?;
        let (tmp, out) = (&self.tmp, &self.out);
        if out.exists() {
            if exchange(tmp, out).map_err(werr(out))? {
                // `tmp` now holds the old output.
                self.committed = true;
                sync_dir(out.parent().unwrap_or(Path::new(".")));
                std::fs::remove_dir_all(tmp).map_err(werr(tmp))?;
                return Ok(self.out.clone());
            }
            let mut old = tmp.as_os_str().to_owned();
            old.push(".old");
            let old = PathBuf::from(old);
            if old.exists() {
                std::fs::remove_dir_all(&old).map_err(werr(&old))?;
            }
            std::fs::rename(out, &old).map_err(werr(out))?;
            std::fs::rename(tmp, out).map_err(werr(out))?;
            self.committed = true;
            sync_dir(out.parent().unwrap_or(Path::new(".")));
            std::fs::remove_dir_all(&old).map_err(werr(&old))?;
        } else {
            std::fs::rename(tmp, out).map_err(werr(out))?;
            self.committed = true;
            sync_dir(out.parent().unwrap_or(Path::new(".")));
        }
        Ok(self.out.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Every file under `dir` and `dir` itself flushed to disk (`fsync`), so that the rename that
/// publishes the folder never publishes data still in the page cache.
fn sync_tree(dir: &Path) -> Result<(), ScenarioError> {
    for e in std::fs::read_dir(dir).map_err(werr(dir))?.flatten() {
        let p = e.path();
        if p.is_dir() {
            sync_tree(&p)?;
        } else {
            std::fs::File::open(&p)
                .and_then(|f| f.sync_all())
                .map_err(werr(&p))?;
        }
    }
    sync_dir(dir);
    Ok(())
}

fn check_replaceable(out: &Path, marker: &str) -> Result<(), ScenarioError> {
    let not_ours = |reason: String| ScenarioError::BadDataset {
        file: out.display().to_string(),
        line: None,
        reason,
    };
    if !out.is_dir() || out.is_symlink() {
        return Err(not_ours(
            "exists and is not a folder; refusing to overwrite it".into(),
        ));
    }
    let empty = std::fs::read_dir(out).map_err(werr(out))?.next().is_none();
    if !empty && !out.join(marker).is_file() {
        return Err(not_ours(format!(
            "exists, is not empty and is not a qftr output (no {marker}); refusing to overwrite it"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_committed_folder_replaces_the_old_one_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        let s = StagedDir::new(&out, "report.json").unwrap();
        std::fs::write(s.path().join("report.json"), "1").unwrap();
        std::fs::write(s.path().join("only-in-one.txt"), "x").unwrap();
        // Nothing is visible before the commit.
        assert!(!out.exists());
        s.commit().unwrap();
        assert_eq!(names(&out), ["only-in-one.txt", "report.json"]);
        let s = StagedDir::new(&out, "report.json").unwrap();
        std::fs::write(s.path().join("report.json"), "2").unwrap();
        // Before the commit the old folder is intact.
        assert_eq!(
            std::fs::read_to_string(out.join("report.json")).unwrap(),
            "1"
        );
        s.commit().unwrap();
        assert_eq!(names(&out), ["report.json"]);
        assert_eq!(
            std::fs::read_to_string(out.join("report.json")).unwrap(),
            "2"
        );
        assert_eq!(names(tmp.path()), ["run"]);
    }

    #[test]
    fn an_abandoned_folder_leaves_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let s = StagedDir::new(&tmp.path().join("run"), "sweep.json").unwrap();
        std::fs::write(s.path().join("sweep.json"), "partial").unwrap();
        drop(s);
        assert!(names(tmp.path()).is_empty());
    }

    #[test]
    fn a_users_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("mine");
        std::fs::create_dir(&d).unwrap();
        std::fs::write(d.join("thesis.tex"), "x").unwrap();
        let e = StagedDir::new(&d, "sweep.json").unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("no sweep.json"),
            "{e}"
        );
        std::fs::write(tmp.path().join("file"), "x").unwrap();
        let e = StagedDir::new(&tmp.path().join("file"), "sweep.json").unwrap_err();
        assert!(e.to_string().contains("not a folder"), "{e}");
        assert_eq!(names(tmp.path()), ["file", "mine"]);
    }

    #[test]
    fn leftovers_of_dead_processes_are_removed_and_live_ones_kept() {
        let tmp = tempfile::tempdir().unwrap();
        // A pid above Linux's largest (2^22) is never running.
        let dead = 4_194_304 + 17;
        let me = std::process::id();
        for n in [
            format!(".run.partial-{dead}"),
            format!(".run.partial-{dead}.old"),
            format!(".run.partial-{me}"),
            format!(".other.partial-{dead}"),
        ] {
            std::fs::create_dir(tmp.path().join(n)).unwrap();
        }
        std::fs::write(tmp.path().join(format!(".run.tmp-{dead}")), "x").unwrap();
        std::fs::write(tmp.path().join("run"), "not a leftover").unwrap();
        let removed = remove_leftovers(tmp.path(), "run");
        if cfg!(target_os = "linux") {
            assert_eq!(removed, 3);
            assert_eq!(
                names(tmp.path()),
                [
                    format!(".other.partial-{dead}"),
                    format!(".run.partial-{me}"),
                    "run".to_string()
                ]
            );
        }
    }

    #[test]
    fn leftover_names_give_their_pid() {
        assert_eq!(leftover_pid(".a.partial-12", ".a.", "partial-"), Some(12));
        assert_eq!(
            leftover_pid(".a.partial-12.old", ".a.", "partial-"),
            Some(12)
        );
        assert_eq!(
            leftover_pid(".a.json.tmp-7.json", ".a.json.", "tmp-"),
            Some(7)
        );
        assert_eq!(leftover_pid(".ab.partial-12", ".a.", "partial-"), None);
        assert_eq!(leftover_pid(".a.partial-x", ".a.", "partial-"), None);
    }
}
