//! What the fuzz targets share: a scratch file per process for the readers that take a
//! path (GT3X and CWA are seekable binary formats; AGD is a SQLite file).

use std::path::PathBuf;

/// Writes `bytes` to this process's scratch file named `name` and returns its path.
/// One file per target and process, rewritten on every input.
pub fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vestib-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write the scratch file");
    path
}
