//! Safe output files: everything monocap writes appears under its final name only when complete,
//! and only ever replaces a regular file.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name a file is written under before it is renamed into place.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Refuses an existing `path` that is not a regular file (a directory, FIFO, device or
/// socket, also through a symlink): renaming a new file over it would replace it. An absent
/// path is fine. The error is [`std::io::ErrorKind::InvalidInput`] and names the path.
pub fn check_replaceable(path: &Path) -> std::io::Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} is not a regular file (it is {}); monocap only replaces regular files, choose another name",
                path.display(),
                kind_of(&m.file_type())
            ),
        )),
        _ => Ok(()),
    }
}

/// A file type in words, for messages.
fn kind_of(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// True when `a` and `b` are the same existing file: the same path after resolving symlinks,
/// or (on Unix) the same inode, as a hard link is.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    false
}

/// Writes `bytes` to `path` through [`partial_path`] and a rename, so an interrupted run (a
/// crash, Ctrl-C, a full disk) never leaves a file that looks complete but is not. An existing
/// `path` that is not a regular file is refused ([`check_replaceable`]), never replaced.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    check_replaceable(path)?;
    let tmp = partial_path(path);
    check_replaceable(&tmp)?;
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("monocap-fsutil-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_and_leaves_no_partial() {
        let dir = scratch("writes");
        let p = dir.join("a.txt");
        write_atomic(&p, b"hello").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        assert!(!partial_path(&p).exists());
        // A folder that does not exist fails cleanly and leaves nothing behind.
        let bad = dir.join("missing").join("b.txt");
        assert!(write_atomic(&bad, b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn refuses_to_replace_a_directory_or_fifo() {
        let dir = scratch("nonregular");
        let sub = dir.join("sub");
        std::fs::create_dir(&sub).unwrap();
        let e = write_atomic(&sub, b"x").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("is not a regular file"), "{e}");
        assert!(e.to_string().contains("sub"), "{e}");
        assert!(sub.is_dir() && !partial_path(&sub).exists());
        #[cfg(unix)]
        {
            let fifo = dir.join("f.x");
            let ok = std::process::Command::new("mkfifo").arg(&fifo).status();
            if ok.is_ok_and(|s| s.success()) {
                let e = write_atomic(&fifo, b"x").unwrap_err();
                assert!(e.to_string().contains("a FIFO"), "{e}");
                use std::os::unix::fs::FileTypeExt;
                assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn same_file_sees_symlinks_and_hard_links() {
        let dir = scratch("same");
        let a = dir.join("a");
        std::fs::write(&a, b"1").unwrap();
        std::fs::write(dir.join("b"), b"1").unwrap();
        assert!(same_file(&a, &dir.join(".").join("a")));
        assert!(!same_file(&a, &dir.join("b")));
        assert!(!same_file(&a, &dir.join("absent")));
        std::fs::hard_link(&a, dir.join("hard")).unwrap();
        assert!(same_file(&a, &dir.join("hard")));
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&a, dir.join("soft")).unwrap();
            assert!(same_file(&dir.join("soft"), &a));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
