//! Small file helpers for the CLI.

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    powdersim_systems::output::write_atomic(path, bytes).map_err(|e| anyhow::anyhow!("{e}"))
}

/// Resolves `p`, written in the file `file`, against that file's folder (an absolute
/// `p` stays as it is).
pub fn resolve_beside(file: &std::path::Path, p: &str) -> std::path::PathBuf {
    let p = std::path::Path::new(p);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        file.parent().unwrap_or(std::path::Path::new(".")).join(p)
    }
}
