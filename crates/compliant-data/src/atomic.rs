//! Atomic file writes, the one implementation every writer of the project uses (the runner's
//! run directories, figures, `compliant fit --out`, `compliant skills export`, and
//! [`crate::write_demo`]).
//!
//! A file is written to a uniquely named temporary file in the target's directory
//! (`tempfile`: `.<name>.<random>.tmp`, mode `0666` less the umask, as `File::create` makes
//! it), flushed to disk (`fsync`), renamed over the target (atomic on one file system), and the
//! directory is flushed too, so the new name survives a crash. A reader sees the old file or the
//! new one, never a partial one; a failure at any step leaves the old file as it was and removes
//! the temporary file.

use std::fs::File;
use std::io::{self, Write};
use std::path::Path;

/// Write `bytes` to `path` atomically (see the module docs). The directory must exist.
///
/// # Errors
/// The I/O error of the step that failed (the path is the caller's to add); `path` is then
/// unchanged.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |f| f.write_all(bytes))
}

/// Write `path` atomically through `write`, which gets the open temporary file.
///
/// # Errors
/// As [`write_atomic`], and `write`'s own error.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut File) -> io::Result<()>,
) -> io::Result<()> {
    let mut tmp = temp_beside(path, ".tmp")?;
    write(tmp.as_file_mut())?;
    persist(tmp, path)
}

/// Write `path` atomically through `write`, which gets the path of a temporary file ending in
/// `suffix` (for writers that open the file themselves, such as an image encoder that picks the
/// format from the extension: `suffix = ".png"`).
///
/// # Errors
/// As [`write_atomic`], and `write`'s own error.
pub fn write_atomic_path(
    path: &Path,
    suffix: &str,
    write: impl FnOnce(&Path) -> io::Result<()>,
) -> io::Result<()> {
    let tmp = temp_beside(path, suffix)?;
    write(tmp.path())?;
    persist(tmp, path)
}

fn dir_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

fn temp_beside(path: &Path, suffix: &str) -> io::Result<tempfile::NamedTempFile> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(io::ErrorKind::InvalidInput, "not a file path (no file name)")
    })?;
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).suffix(suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(dir_of(path))
}

fn persist(tmp: tempfile::NamedTempFile, path: &Path) -> io::Result<()> {
    tmp.as_file().sync_all()?;
    // On failure the temporary file comes back in the error and is removed when it drops.
    tmp.persist(path).map_err(|e| e.error)?;
    sync_dir(dir_of(path))
}

/// Flush a directory's entries (a rename into it) to disk; a no-op where directories cannot be
/// opened as files.
///
/// # Errors
/// When the directory cannot be opened or flushed.
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn writes_replaces_and_leaves_no_temporary_file() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        write_atomic_path(&d.path().join("b.png"), ".png", |t| {
            assert!(t.extension().is_some_and(|e| e == "png"), "{}", t.display());
            std::fs::write(t, b"img")
        })
        .unwrap();
        assert_eq!(entries(d.path()), ["a.json", "b.png"]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_cleans_up() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.csv");
        write_atomic(&p, b"stored").unwrap();
        let e = write_atomic_with(&p, |f| {
            f.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "disk full");
        assert_eq!(std::fs::read(&p).unwrap(), b"stored", "what was stored is not lost");
        assert_eq!(entries(d.path()), ["a.csv"], "no temporary file is left");
        // A directory in the way: the rename fails, nothing changes.
        std::fs::create_dir(d.path().join("dir")).unwrap();
        std::fs::write(d.path().join("dir/x"), b"x").unwrap();
        assert!(write_atomic(&d.path().join("dir"), b"y").is_err());
        assert_eq!(entries(d.path()), ["a.csv", "dir"]);
        // A missing directory is an error, not created.
        assert!(write_atomic(&d.path().join("missing/a.csv"), b"z").is_err());
        assert!(!d.path().join("missing").exists());
    }

    #[cfg(unix)]
    #[test]
    fn the_file_gets_the_mode_file_create_gives() {
        use std::os::unix::fs::PermissionsExt;
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("atomic"), d.path().join("plain"));
        write_atomic(&a, b"1").unwrap();
        File::create(&b).unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&a), mode(&b));
    }
}
