//! The bundled butter sunny-side-up session, copied for a test to cook in.

use std::path::{Path, PathBuf};

/// The bundled session's directory in the source tree.
pub fn bundled_session() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sessions/butter-sunny-side-up")
}

/// A working copy of the bundled session under `root`: its texts, configuration,
/// labels and probes, without its journal or recordings. The directory keeps the
/// bundled name, which chooses its scenes.
pub fn session_copy(root: &Path) -> PathBuf {
    let dir = root.join("butter-sunny-side-up");
    std::fs::create_dir_all(dir.join("probes")).unwrap();
    for file in ["recipe.md", "functions.txt", "session.toml", "labels.toml"] {
        std::fs::copy(bundled_session().join(file), dir.join(file)).unwrap();
    }
    for entry in std::fs::read_dir(bundled_session().join("probes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            std::fs::copy(&path, dir.join("probes").join(path.file_name().unwrap())).unwrap();
        }
    }
    dir
}
