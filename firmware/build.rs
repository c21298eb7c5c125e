//! The chip image's build id: the git commit it is built from and whether the tree had changes
//! (`ik_core::proto::Build`), for the hello and `M115`.
//!
//! Only for the bare-metal targets (the image): the library the page and the host tests compile
//! gets nothing, so a new commit never rebuilds the page. The id goes to the image as
//! `REACHLAB_BUILD` (`3b68752a`, `3b68752a-dirty` or `unknown` without git) and to
//! `$OUT_DIR/build-id.txt`, where `cargo xtask dist` reads it for `dist/firmware/manifest.json`.
//!
//! It is worked out again when HEAD, the index or the image's sources change (firmware/src,
//! ik-core/src, Cargo.lock): an edit to those marks the build dirty.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let target = env::var("TARGET").unwrap_or_default();
    if !target.ends_with("-none-elf") && !target.ends_with("-none") {
        return;
    }
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest_dir.parent().unwrap_or(&manifest_dir).to_path_buf();
    for watched in ["firmware/src", "ik-core/src", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", root.join(watched).display());
    }
    let id = match git(&root, &["rev-parse", "HEAD"]) {
        Some(commit) if commit.len() >= 8 && commit.bytes().all(|b| b.is_ascii_hexdigit()) => {
            watch_git(&root);
            let dirty = git(&root, &["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            format!(
                "{}{}",
                commit[..8].to_ascii_lowercase(),
                if dirty { "-dirty" } else { "" }
            )
        }
        _ => {
            println!(
                "cargo:warning=no git commit for the firmware's build id (not a git checkout, or git is missing): the image says BUILD:unknown"
            );
            "unknown".to_owned()
        }
    };
    println!("cargo:rustc-env=REACHLAB_BUILD={id}");
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets it"));
    fs::write(out.join("build-id.txt"), &id).expect("OUT_DIR is writable");
}

/// `git args` in `dir`, trimmed; `None` when git is missing or fails.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

/// Reruns this script when HEAD moves: HEAD itself, the branch it points to, the packed refs
/// and the index.
fn watch_git(root: &Path) {
    let Some(git_dir) = git(root, &["rev-parse", "--absolute-git-dir"]) else {
        return;
    };
    let git_dir = PathBuf::from(git_dir);
    // Only paths that exist: cargo reruns a script on every build for a missing one.
    let watch = |path: PathBuf| {
        if path.exists() {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    };
    watch(git_dir.join("HEAD"));
    watch(git_dir.join("index"));
    watch(git_dir.join("packed-refs"));
    if let Some(branch) = git(root, &["symbolic-ref", "-q", "HEAD"]) {
        // A worktree keeps its branches in the common directory.
        let common = git(
            root,
            &["rev-parse", "--path-format=absolute", "--git-common-dir"],
        )
        .map_or_else(|| git_dir.clone(), PathBuf::from);
        watch(common.join(branch));
    }
}
