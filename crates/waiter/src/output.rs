//! Files written atomically (a temporary file beside the target, renamed
//! over it only when complete, so no error leaves a partial file), and text
//! files read with the error naming them.

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{Result, WaiterError};

fn io(path: &Path, source: std::io::Error) -> WaiterError {
    WaiterError::Io {
        path: path.display().to_string(),
        action: "write",
        source,
    }
}

/// The whole text of `path`.
///
/// # Errors
/// [`WaiterError::Io`] naming the file.
pub fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| WaiterError::Io {
        path: path.display().to_string(),
        action: "read",
        source,
    })
}

/// An error while writing the temporary file of `target`: named by the
/// target, the file the user asked for.
fn io_writing(target: &Path, source: std::io::Error) -> WaiterError {
    io(target, source)
}

/// The path that stands for standard output: `-`.
pub const STDOUT: &str = "-";

/// Is `path` standard output (`-`)?
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT
}

/// Where a write to `path` lands: a symbolic link is followed to its
/// target (the target is replaced, the link kept; a dangling link's
/// target is created), through every link of a chain.
fn resolve_links(path: &Path) -> std::io::Result<std::path::PathBuf> {
    let mut current = path.to_path_buf();
    // a chain longer than the kernel's own limit (40) is a loop
    for _ in 0..40 {
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let target = std::fs::read_link(&current)?;
                current = match current.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(current),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// Write `path` with `fill`, so that no error leaves a partial file:
/// - a regular file (or a new one) is written to a temporary file beside
///   it, renamed over it only when complete; on any error the temporary
///   file is removed and `path` is untouched;
/// - a symbolic link is followed: its target is replaced that way (the
///   link stays a link);
/// - anything else that exists (a FIFO, a device such as `/dev/null` or
///   `/dev/full`) is written directly, never replaced, after `fill` has
///   completed in memory (so a failing `fill` writes nothing);
/// - `-` ([`STDOUT`]) is standard output, likewise whole.
///
/// # Errors
/// [`WaiterError::Io`] naming `path`, or whatever `fill` returns.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    if is_stdout(path) {
        let mut buffer = Vec::new();
        fill(&mut buffer)?;
        let mut stdout = std::io::stdout().lock();
        return stdout
            .write_all(&buffer)
            .and_then(|()| stdout.flush())
            .map_err(|e| io(path, e));
    }
    let target = resolve_links(path).map_err(|e| io(path, e))?;
    if let Ok(meta) = std::fs::metadata(&target) {
        if !meta.is_file() {
            if meta.is_dir() {
                return Err(io(
                    path,
                    std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"),
                ));
            }
            let mut buffer = Vec::new();
            fill(&mut buffer)?;
            let mut file = std::fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(|e| io(path, e))?;
            return file
                .write_all(&buffer)
                .and_then(|()| file.flush())
                .map_err(|e| io(path, e));
        }
    }
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&temporary).map_err(|e| io_writing(path, e))?;
        // a file replaced keeps its permissions
        if let Ok(meta) = std::fs::metadata(&target) {
            file.set_permissions(meta.permissions())
                .map_err(|e| io_writing(path, e))?;
        }
        let mut writer = BufWriter::new(file);
        fill(&mut writer)?;
        writer.flush().map_err(|e| io_writing(path, e))?;
        writer
            .into_inner()
            .map_err(|e| io_writing(path, e.into_error()))?
            .sync_all()
            .map_err(|e| io_writing(path, e))?;
        std::fs::rename(&temporary, &target).map_err(|e| io(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// Map an I/O error while filling a file.
pub(crate) fn write_error(path: &Path) -> impl Fn(std::io::Error) -> WaiterError + '_ {
    move |e| io(path, e)
}
