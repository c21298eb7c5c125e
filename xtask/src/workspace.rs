//! The paths every command works with, shared by all of them.

use std::env;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// The repository and cargo's target directory.
#[derive(Clone, Debug)]
pub struct Workspace {
    /// The repository root (the workspace's directory).
    pub root: PathBuf,
    /// Cargo's target directory: `$CARGO_TARGET_DIR` or `<root>/target`.
    pub target_dir: PathBuf,
}

impl Workspace {
    /// The workspace xtask was built in; the target directory from `$CARGO_TARGET_DIR` (relative
    /// to the current directory, as cargo reads it) or `<root>/target`.
    ///
    /// # Errors
    /// When xtask's manifest has no parent directory or the current directory is unreadable.
    pub fn locate() -> Result<Self> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .context("xtask's manifest has no parent directory")?
            .to_path_buf();
        let target_dir = match env::var_os("CARGO_TARGET_DIR") {
            Some(dir) if !dir.is_empty() => {
                let dir = PathBuf::from(dir);
                if dir.is_absolute() {
                    dir
                } else {
                    env::current_dir()?.join(dir)
                }
            }
            _ => root.join("target"),
        };
        Ok(Self { root, target_dir })
    }

    /// `dist/` under the root: the built page.
    #[must_use]
    pub fn dist_dir(&self) -> PathBuf {
        self.root.join("dist")
    }

    /// `tests/e2e/` under the root: the browser specs and their npm packages.
    #[must_use]
    pub fn e2e_dir(&self) -> PathBuf {
        self.root.join("tests").join("e2e")
    }
}
