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

/// Write `path` with `fill`, atomically (temporary file + rename). On any
/// error the temporary file is removed and `path` is untouched.
///
/// # Errors
/// [`WaiterError::Io`], or whatever `fill` returns.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&temporary).map_err(|e| io_writing(path, e))?;
        let mut writer = BufWriter::new(file);
        fill(&mut writer)?;
        writer.flush().map_err(|e| io_writing(path, e))?;
        writer
            .into_inner()
            .map_err(|e| io_writing(path, e.into_error()))?
            .sync_all()
            .map_err(|e| io_writing(path, e))?;
        std::fs::rename(&temporary, path).map_err(|e| io(path, e))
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
