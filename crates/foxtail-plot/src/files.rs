//! Writing results: atomically (temp file + rename) so an interrupted run never
//! leaves a half-written file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{PlotError, Result};

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(PlotError::file(format!("creating {}", dir.display())))?;
    let tmp = temp_path(path);
    {
        let mut f = std::fs::File::create(&tmp)
            .map_err(PlotError::file(format!("creating {}", tmp.display())))?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
        .map_err(PlotError::file(format!("renaming into {}", path.display())))?;
    Ok(())
}

/// A sibling temp path for `path`.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write a value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    write_atomic(path, text.as_bytes())
}

/// Format an optional number for CSV (empty when absent).
pub fn csv_opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.9e}")).unwrap_or_default()
}

/// Render a figure to a temp path with `draw`, then rename it into place. `draw`
/// may fail with any error a [`PlotError`] converts into (a caller's own).
pub fn write_figure<E: From<PlotError>>(
    path: &Path,
    draw: impl FnOnce(&Path) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(PlotError::file(format!("creating {}", dir.display())))?;
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp.{ext}",
        path.file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default(),
        std::process::id()
    ));
    draw(&tmp)?;
    std::fs::rename(&tmp, path)
        .map_err(PlotError::file(format!("renaming into {}", path.display())))?;
    Ok(())
}
