//! Helpers shared by the CLI test binaries: a scratch folder and a runner for the real
//! `candela` binary.

// Each test binary uses a part of these.
#![allow(dead_code)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

/// A fresh scratch folder, removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// A new empty folder under the system's temporary folder, named after `tag`.
    pub fn new(tag: &str) -> Scratch {
        static N: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "candela-cli-{}-{tag}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    /// `name` inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    /// Writes `bytes` to `name` inside the folder and returns its path.
    pub fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }
    /// Names of everything in the folder.
    pub fn listing(&self) -> BTreeSet<String> {
        std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs the `candela` binary with `args` in `dir`.
pub fn candela(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_candela"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cannot run the candela binary")
}

/// Renders the built-in scene in `dir` on the CPU backend (2 threads, quiet) at
/// `width`×`height` with the `extra` flags, and returns its `--stats` JSON. Fails the test when
/// the render fails or panics.
pub fn render_stats(dir: &Scratch, width: u32, height: u32, extra: &[&str]) -> String {
    let (w, h) = (width.to_string(), height.to_string());
    let mut args = vec![
        "render",
        "-o",
        "out.exr",
        "--width",
        &w,
        "--height",
        &h,
        "--backend",
        "cpu",
        "--threads",
        "2",
        "--stats",
        "stats.json",
        "-q",
    ];
    args.extend(extra);
    let out = candela(&dir.0, &args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    std::fs::read_to_string(dir.path("stats.json")).unwrap()
}

/// The number `key` holds in a stats JSON (`"key": value` on its own line, as `--stats`
/// writes it).
pub fn stat(stats: &str, key: &str) -> f64 {
    let field = format!("\"{key}\":");
    let line = stats
        .lines()
        .find(|l| l.trim_start().starts_with(&field))
        .unwrap_or_else(|| panic!("no {key} in {stats}"));
    let value = line.split_once(':').unwrap().1.trim().trim_end_matches(',');
    value
        .parse()
        .unwrap_or_else(|_| panic!("{key}: '{value}' is not a number"))
}
