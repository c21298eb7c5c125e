//! The page's own JavaScript dependencies, vendored into the built page: esptool-js, the flasher
//! behind the Install firmware button (app/src/link/install.rs, app/js/install.js).
//!
//! `app/js/package.json` pins it (exactly) and `package-lock.json` locks it with its own
//! dependencies; [`ensure`] runs `npm ci` there when `node_modules/` is missing or holds another
//! version (a fresh clone has none). [`copy_into`] copies the package's self-contained ES module
//! (`bundle.js`, pako bundled in) and the licences into `<page>/vendor/esptool-js/`, where the
//! glue imports it from on the Install click, never on first load; [`check_deferred`] makes sure
//! no module the page loads up front imports it.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

use crate::cmd;
use crate::workspace::Workspace;

/// The npm package.
const PACKAGE: &str = "esptool-js";
/// Where it goes in the page, relative to the page's root (app/js/install.js imports it there).
pub const VENDOR_DIR: &str = "vendor/esptool-js";
/// The module the page imports.
pub const BUNDLE: &str = "bundle.js";
/// The glue the page loads up front (wasm-bindgen's copy of app/js/install.js, in `snippets/`).
const GLUE: &str = "install.js";

/// `app/js/`: the page's npm project.
fn js_dir(ws: &Workspace) -> PathBuf {
    ws.root.join("app").join("js")
}

/// The version `package.json` pins.
fn pinned(ws: &Workspace) -> Result<String> {
    let path = js_dir(ws).join("package.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("{} is not valid JSON", path.display()))?;
    let version = json["dependencies"][PACKAGE]
        .as_str()
        .with_context(|| format!("{} does not depend on {PACKAGE}", path.display()))?;
    if !version.chars().all(|c| c.is_ascii_digit() || c == '.') {
        bail!(
            "{} must pin {PACKAGE} to an exact version, not `{version}`",
            path.display()
        );
    }
    Ok(version.to_owned())
}

/// The version installed in `node_modules/`, if any.
fn installed(ws: &Workspace) -> Option<String> {
    let path = js_dir(ws)
        .join("node_modules")
        .join(PACKAGE)
        .join("package.json");
    let json: serde_json::Value = serde_json::from_str(&fs::read_to_string(path).ok()?).ok()?;
    json["version"].as_str().map(str::to_owned)
}

/// Runs `npm ci` in `app/js/` unless `node_modules/` already holds the pinned version.
///
/// # Errors
/// When `package.json` does not pin the package exactly, or npm fails or installs another version.
pub fn ensure(ws: &Workspace) -> Result<()> {
    let want = pinned(ws)?;
    match installed(ws) {
        Some(have) if have == want => return Ok(()),
        Some(have) => println!("app/js/node_modules has {PACKAGE} {have}, {want} is pinned"),
        None => println!("app/js/node_modules has no {PACKAGE}"),
    }
    cmd::run(
        Command::new("npm")
            .current_dir(js_dir(ws))
            .args(["ci", "--no-audit", "--no-fund"]),
    )
    .context(
        "npm ci in app/js (the page's esptool-js); is npm installed and the registry reachable?",
    )?;
    match installed(ws) {
        Some(have) if have == want => Ok(()),
        other => bail!(
            "npm ci in app/js left {PACKAGE} {}, but package.json pins {want}: package-lock.json is stale (run `npm install` there)",
            other.as_deref().unwrap_or("missing")
        ),
    }
}

/// Copies the bundle and the licences into `<page>/vendor/esptool-js/`.
///
/// # Errors
/// When a file is missing (run [`ensure`] first) or a copy fails.
pub fn copy_into(ws: &Workspace, page: &Path) -> Result<()> {
    let modules = js_dir(ws).join("node_modules");
    let to = page.join(VENDOR_DIR);
    fs::create_dir_all(&to).with_context(|| format!("creating {}", to.display()))?;
    // pako's licence too: the bundle carries pako.
    let files = [
        (modules.join(PACKAGE).join(BUNDLE), BUNDLE),
        (modules.join(PACKAGE).join("LICENSE"), "LICENSE"),
        (modules.join("pako").join("LICENSE"), "LICENSE-pako"),
    ];
    for (from, name) in files {
        fs::copy(&from, to.join(name)).with_context(|| {
            format!(
                "copying {} into {} (is app/js/node_modules installed?)",
                from.display(),
                to.display()
            )
        })?;
    }
    Ok(())
}

/// Fails unless wasm-bindgen's copy of the glue is in `pkg/snippets/`, and when any module of
/// `pkg/` (what the page loads up front) imports the bundle statically.
///
/// # Errors
/// As above, naming the file.
pub fn check_deferred(pkg: &Path) -> Result<()> {
    let mut glue = false;
    let mut pending = vec![pkg.to_path_buf()];
    while let Some(dir) = pending.pop() {
        for entry in fs::read_dir(&dir).with_context(|| format!("reading {}", dir.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                pending.push(path);
                continue;
            }
            if path.extension().and_then(|e| e.to_str()) != Some("js") {
                continue;
            }
            let text =
                fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
            if path.file_name().and_then(|n| n.to_str()) == Some(GLUE) {
                glue = true;
            }
            if let Some(line) = static_import_of_bundle(&text) {
                bail!(
                    "{} imports the flasher up front (`{line}`): the page must load {VENDOR_DIR}/{BUNDLE} only on the Install click, by import()",
                    path.display()
                );
            }
        }
    }
    if !glue {
        bail!(
            "{} has no snippets/…/{GLUE}: wasm-bindgen's copy of app/js/{GLUE} did not reach the page",
            pkg.display()
        );
    }
    Ok(())
}

/// The first line of `js` that imports the bundle statically (`import … from "…bundle.js"`,
/// `import "…bundle.js"`), if any; `import(` (dynamic) is allowed.
fn static_import_of_bundle(js: &str) -> Option<&str> {
    js.lines().map(str::trim).find(|l| {
        let static_import = l.starts_with("import ") || l.starts_with("export ");
        static_import && l.contains(" from ") && l.contains(BUNDLE)
            || l.starts_with("import \"") && l.contains(BUNDLE)
            || l.starts_with("import '") && l.contains(BUNDLE)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_dynamic_import_of_the_bundle_passes() {
        let dynamic = "const FLASHER = \"vendor/esptool-js/bundle.js\";\n\
                       flasher = import(new URL(FLASHER, document.baseURI).href);\n";
        assert_eq!(static_import_of_bundle(dynamic), None);
        for bad in [
            "import { ESPLoader } from \"../vendor/esptool-js/bundle.js\";",
            "export { Transport } from './vendor/esptool-js/bundle.js';",
            "import \"./vendor/esptool-js/bundle.js\";",
        ] {
            assert_eq!(static_import_of_bundle(bad), Some(bad), "{bad}");
        }
    }

    #[test]
    fn the_glue_must_be_among_the_snippets_and_import_lazily() {
        let dir = std::env::temp_dir().join(format!("xtask-vendor-{}", std::process::id()));
        let snippets = dir.join("snippets").join("app-0123").join("js");
        fs::create_dir_all(&snippets).unwrap();
        fs::write(
            dir.join("app.js"),
            "import { x } from './snippets/app-0123/js/install.js';\n",
        )
        .unwrap();
        let err = check_deferred(&dir).unwrap_err().to_string();
        assert!(err.contains("did not reach the page"), "{err}");
        fs::write(
            snippets.join(GLUE),
            "export const f = () => import(\"vendor/esptool-js/bundle.js\");\n",
        )
        .unwrap();
        check_deferred(&dir).unwrap();
        fs::write(
            snippets.join(GLUE),
            "import { ESPLoader } from \"../../../vendor/esptool-js/bundle.js\";\n",
        )
        .unwrap();
        let err = check_deferred(&dir).unwrap_err().to_string();
        assert!(err.contains("imports the flasher up front"), "{err}");
        fs::remove_dir_all(&dir).unwrap();
    }
}
