//! The page offline: `dist/sw.js`, the service worker that caches one build as a whole
//! (`offline/sw.js` holds its code and says how), written after every other file of the build is
//! in place, with the build's files listed and its version a hash of them.

use std::fs;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::Path;

use anyhow::{Context, Result};

/// The worker's file name, at the page's root (its scope is the page's directory).
pub const SERVICE_WORKER: &str = "sw.js";

const TEMPLATE: &str = include_str!("offline/sw.js");

/// Writes `dir/sw.js` for the files under `dir` (all of them but itself). Returns the version.
///
/// The version only has to change when any file does: std's SipHash over every path and its
/// bytes is enough for a cache name (it is not a security boundary), and needs no crate.
///
/// # Errors
/// When `dir` cannot be read or the worker written.
pub fn write_service_worker(dir: &Path) -> Result<String> {
    let mut files = Vec::new();
    collect(dir, dir, &mut files)?;
    files.retain(|(name, _)| name != SERVICE_WORKER);
    files.sort();
    let mut hasher = DefaultHasher::new();
    for (name, bytes) in &files {
        name.hash(&mut hasher);
        bytes.hash(&mut hasher);
    }
    let version = format!("reachlab-{:016x}", hasher.finish());
    let mut names: Vec<String> = vec!["./".to_owned()];
    names.extend(files.iter().map(|(n, _)| format!("./{n}")));
    let list = serde_json::to_string(&names).context("listing the build's files")?;
    let text = TEMPLATE
        .replace("__VERSION__", &version)
        .replace("__FILES__", &list);
    let path = dir.join(SERVICE_WORKER);
    fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    Ok(version)
}

fn collect(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) -> Result<()> {
    for entry in fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let path = entry?.path();
        if path.is_dir() {
            collect(root, &path, out)?;
        } else {
            let name = path
                .strip_prefix(root)
                .unwrap_or(&path)
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join("/");
            let bytes = fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            out.push((name, bytes));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worker_lists_every_file_and_its_version_follows_their_bytes() {
        let dir = std::env::temp_dir().join(format!("reachlab-sw-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(dir.join("pkg")).unwrap();
        fs::write(dir.join("index.html"), "<p>").unwrap();
        fs::write(dir.join("pkg").join("app.js"), "one").unwrap();
        let first = write_service_worker(&dir).unwrap();
        let sw = fs::read_to_string(dir.join(SERVICE_WORKER)).unwrap();
        assert!(sw.contains(&format!("const VERSION = \"{first}\"")), "{sw}");
        assert!(
            sw.contains(r#"const FILES = ["./","./index.html","./pkg/app.js"];"#),
            "{sw}"
        );
        // Written again over itself: the same version (the worker does not list itself).
        assert_eq!(write_service_worker(&dir).unwrap(), first);
        // One byte of one file changes the version: a new cache, never a mix.
        fs::write(dir.join("pkg").join("app.js"), "two").unwrap();
        assert_ne!(write_service_worker(&dir).unwrap(), first);
        let _ = fs::remove_dir_all(&dir);
    }
}
