//! Helpers shared by the integration tests: where the shared scenes are, scratch folders.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The project's `shared/` folder (`$CANDELA_SHARED`, else `../../shared` from this crate), or
/// `None` (with a note on stderr) when it is not there, so tests that need it skip.
pub fn shared() -> Option<PathBuf> {
    let dir = std::env::var_os("CANDELA_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    if dir.join("scenes").is_dir() {
        Some(dir)
    } else {
        eprintln!("skipped: no shared scenes at {}", dir.display());
        None
    }
}

/// A fresh, empty scratch folder for one test, removed when dropped.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("candela-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    pub fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }
    pub fn write(&self, file: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let p = self.path(file);
        std::fs::write(&p, contents).unwrap();
        p
    }
    /// Names of the files in the folder, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
