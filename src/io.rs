//! Small file helpers for the CLI.

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    powdersim_systems::output::write_atomic(path, bytes).map_err(|e| anyhow::anyhow!("{e}"))
}
