//! Reading an input file with a size bound.

use std::io::Read;
use std::path::Path;

/// Read a text input file (config, CSV, URDF, bundle) of at most `max_bytes` bytes.
///
/// Only regular files are read: a directory, a FIFO or a device such as `/dev/zero` is an
/// error, not an endless read; a file over the bound is an error before it is read (the bound
/// is also enforced while reading, for a file that grows).
///
/// # Errors
/// As [`read_bytes`], and `InvalidData` for text that is not UTF-8.
pub fn read_text(path: &Path, max_bytes: u64) -> std::io::Result<String> {
    String::from_utf8(read_bytes(path, max_bytes)?).map_err(|_| {
        std::io::Error::new(std::io::ErrorKind::InvalidData, "stream did not contain valid UTF-8")
    })
}

/// Read an input file of at most `max_bytes` bytes as bytes (regular files only, as
/// [`read_text`]).
///
/// # Errors
/// The OS error, `InvalidInput` for a non-regular file or one over the bound.
pub fn read_bytes(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    use std::io::{Error, ErrorKind};
    let f = std::fs::File::open(path)?;
    let meta = f.metadata()?;
    if !meta.is_file() {
        return Err(Error::new(ErrorKind::InvalidInput, "not a regular file"));
    }
    let too_big = || {
        Error::new(
            ErrorKind::InvalidInput,
            format!("larger than {max_bytes} bytes, the limit for this input"),
        )
    };
    if meta.len() > max_bytes {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    f.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big());
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_files_only_and_within_the_bound() {
        let dir = std::env::temp_dir().join(format!("compliant-core-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_text(&p, 5).unwrap(), "hello");
        assert!(read_text(&p, 4).unwrap_err().to_string().contains("larger than 4 bytes"));
        assert!(read_text(&dir, 100).is_err());
        if Path::new("/dev/zero").exists() {
            let e = read_text(Path::new("/dev/zero"), 100).unwrap_err();
            assert!(e.to_string().contains("not a regular file"), "{e}");
        }
        std::fs::write(&p, b"\xff\xfe").unwrap();
        assert!(read_text(&p, 100).unwrap_err().to_string().contains("UTF-8"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
