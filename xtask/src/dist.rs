//! `cargo xtask dist`: the page, built into `dist/`.
//!
//! 1. `app` for wasm32-unknown-unknown with the `wasm-release` profile (fat LTO, one codegen unit,
//!    opt-level "s", panic = abort), linked with `--emit-relocs` for the splitter. `app` is a `cdylib` and nothing else: a crate that is also an
//!    `rlib` is built without LTO, which this module checks before building.
//! 2. The linked wasm split at the page's `#[lazy]` points (Leptos's, on the `wasm_split_helpers`
//!    crate) by `wasm_split_cli_support`, the library cargo-leptos splits with, before the
//!    bindings, as cargo-leptos orders it: a main module, one `split_<name>.wasm` per lazy
//!    function (and a `chunk_<n>.wasm` for code only lazy functions share), and the JS link module
//!    `__wasm_split.js` that loads them. The main module imports the link module as
//!    `./__wasm_split.js` (next to `app.js`), the link module imports `initSync` from `./app.js`
//!    and fetches each chunk by `new URL("./…", import.meta.url)`: relative to `pkg/`, so the split
//!    page works from any sub-path too.
//! 3. JS bindings for the browser's ES-module loader (`--target web`), by wasm-bindgen's own library,
//!    with the name and producers sections removed. No wasm-opt: Debian's (binaryen 108) emits a
//!    broken module, and the page is small enough without it.
//! 4. `dist/` = `index.html` + `assets/` + `pkg/` (with wasm-bindgen's `snippets/`: the page's own
//!    JS modules, app/js/install.js among them) + `vendor/` (esptool-js, npm-installed in `app/js/`
//!    and imported only when Install is clicked: xtask/src/vendor.rs), every URL relative, so the
//!    folder works from any sub-path (GitHub Pages serves a project under `/<repo>/`).
//!
//! Two builds of the page exist ([`Page`]): the shipped one in `dist/`, and a test-only one with the
//! `app/test-hooks` feature (the JavaScript hooks the render specs and the bench call) in
//! `target/xtask/dist-hooks/`. Each is checked for what it must (not) export.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use flate2::Compression;
use flate2::write::GzEncoder;
use wasm_bindgen_cli_support::Bindgen;
use wasm_split_cli_support::{Options as SplitOptions, transform};

use crate::cmd;
use crate::workspace::Workspace;

/// The browser target.
pub const WASM_TARGET: &str = "wasm32-unknown-unknown";
/// The ESP32-C3's target.
pub const RISCV_TARGET: &str = "riscv32imc-unknown-none-elf";
/// Cargo profile for the page (root Cargo.toml).
const PROFILE: &str = "wasm-release";
/// Name of the generated JS module and wasm file (`pkg/app.js`, `pkg/app_bg.wasm`).
const OUT_NAME: &str = "app";
/// The splitter's JS link module, in `pkg/` beside `app.js`: the main wasm imports it under this
/// (relative) name, and it imports `initSync` from `./app.js`.
const SPLIT_LINK: &str = "__wasm_split.js";

/// The JavaScript exports only the test-only build may have (`app`'s feature `test-hooks`).
pub const HOOKS: [&str; 3] = ["renderReference", "benchEnvelope", "benchCartesian"];

/// Which build of the page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Page {
    /// The page as shipped, in `dist/`: no test hooks.
    Shipped,
    /// The test-only page with [`HOOKS`], in `target/xtask/dist-hooks/`; never shipped.
    WithHooks,
}

impl Page {
    /// Where this build is assembled.
    #[must_use]
    pub fn dir(self, ws: &Workspace) -> PathBuf {
        match self {
            Self::Shipped => ws.dist_dir(),
            Self::WithHooks => ws.target_dir.join("xtask").join("dist-hooks"),
        }
    }

    /// Cargo's `--features` for `app`, if any.
    const fn features(self) -> Option<&'static str> {
        match self {
            Self::Shipped => None,
            Self::WithHooks => Some("test-hooks"),
        }
    }

    /// Where wasm-bindgen writes this build's bindings before they are copied.
    fn pkg_dir(self, ws: &Workspace) -> PathBuf {
        let name = match self {
            Self::Shipped => "pkg",
            Self::WithHooks => "pkg-hooks",
        };
        ws.target_dir.join("xtask").join(name)
    }

    /// Where the splitter writes this build's main module, chunks and link module.
    fn split_dir(self, ws: &Workspace) -> PathBuf {
        let name = match self {
            Self::Shipped => "split",
            Self::WithHooks => "split-hooks",
        };
        ws.target_dir.join("xtask").join(name)
    }
}

/// What `dist` built.
#[derive(Clone, Debug)]
pub struct Report {
    /// `dist/`.
    pub dir: PathBuf,
    /// The wasm file in `dist/pkg/`.
    pub wasm: PathBuf,
    /// Its size (bytes).
    pub wasm_bytes: u64,
    /// Its size gzipped at the best level (bytes), about what a server sends: the page's first
    /// load of wasm.
    pub wasm_gzip_bytes: u64,
    /// The lazily loaded chunks in `dist/pkg/`, each fetched only when its code is first used.
    pub chunks: Vec<Chunk>,
}

/// One lazily loaded wasm chunk of the page.
#[derive(Clone, Debug)]
pub struct Chunk {
    /// Its file name in `pkg/` (`split_install_firmware_….wasm`, `chunk_0.wasm`).
    pub name: String,
    /// Its size (bytes).
    pub bytes: u64,
    /// Its size gzipped at the best level (bytes).
    pub gzip_bytes: u64,
}

/// `rustup target add` for both cross targets. rustup installs `rust-toolchain.toml`'s targets only
/// when it installs the toolchain itself, not when the toolchain is already there.
///
/// # Errors
/// When rustup is missing or fails.
pub fn add_targets(ws: &Workspace) -> Result<()> {
    cmd::run(Command::new("rustup").current_dir(&ws.root).args([
        "target",
        "add",
        WASM_TARGET,
        RISCV_TARGET,
    ]))
}

/// `cargo xtask dist [--hooks]`: targets, then [`build`]; for the shipped page also the chip
/// image's parts in `dist/firmware/` ([`crate::firmware::write`], which lists them in the offline
/// worker too).
///
/// # Errors
/// As [`add_targets`], [`build`] and [`crate::firmware::write`].
pub fn dist(ws: &Workspace, page: Page) -> Result<Report> {
    add_targets(ws)?;
    let report = build(ws, page)?;
    if page == Page::Shipped {
        crate::firmware::write(ws)?;
    }
    // Last, once every file of the build is in place: the offline worker lists them all.
    let version = crate::offline::write_service_worker(&report.dir)?;
    println!(
        "offline: {} caches this build as {version}",
        crate::offline::SERVICE_WORKER
    );
    Ok(report)
}

/// Builds the wasm, generates the bindings and assembles `page`'s directory.
///
/// # Errors
/// When the build, the bindings, `npm ci` or a file copy fails, when the page would use an
/// absolute URL or load the flasher up front, or when its exports break [`check_hooks`].
pub fn build(ws: &Workspace, page: Page) -> Result<Report> {
    check_app_is_cdylib_only(ws)?;
    crate::vendor::ensure(ws)?;
    let mut cargo = cmd::cargo();
    cargo.current_dir(&ws.root).args([
        "rustc",
        "--package",
        "app",
        "--lib",
        "--target",
        WASM_TARGET,
        "--profile",
        PROFILE,
    ]);
    if let Some(features) = page.features() {
        cargo.args(["--features", features]);
    }
    // The splitter reads the linker's relocations (step 2); `cargo rustc` gives the flag to the
    // crate that links alone, so the dependencies' builds stay as `cargo build` left them.
    cargo.args(["--", "-C", "link-arg=--emit-relocs"]);
    cmd::run(&mut cargo)?;
    let input = ws
        .target_dir
        .join(WASM_TARGET)
        .join(PROFILE)
        .join("app.wasm");
    let split = page.split_dir(ws);
    let main = split_wasm(&input, &split)?;
    let pkg = page.pkg_dir(ws);
    remove_dir_if_present(&pkg)?;
    println!(
        "$ wasm-bindgen --target web --out-name {OUT_NAME} --remove-name-section --remove-producers-section (library) {}",
        main.display()
    );
    Bindgen::new()
        .input_path(&main)
        .out_name(OUT_NAME)
        .web(true)
        .context("wasm-bindgen rejected --target web")?
        // Without this the generated init() has no default URL for the wasm and the page would
        // have to pass one; with it, init() finds `app_bg.wasm` next to `app.js` (import.meta.url).
        .omit_default_module_path(false)
        .typescript(false)
        .debug(false)
        .keep_debug(false)
        .remove_name_section(true)
        .remove_producers_section(true)
        // The splitter's link module hands the main module's function table to each chunk;
        // without this wasm-bindgen drops its export (an lld export it deems unused).
        .keep_lld_exports(true)
        .generate(&pkg)
        .with_context(|| format!("wasm-bindgen failed on {}", main.display()))?;
    // The chunks and the link module go beside app.js (the names they are imported and fetched
    // by are relative to it).
    let mut chunks = Vec::new();
    for entry in fs::read_dir(&split).with_context(|| format!("reading {}", split.display()))? {
        let path = entry?.path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_owned();
        if path == main || !(name.ends_with(".wasm") || name == SPLIT_LINK) {
            continue;
        }
        copy_file(&path, &pkg.join(&name))?;
        if name.ends_with(".wasm") {
            let bytes = fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            chunks.push(Chunk {
                bytes: bytes.len() as u64,
                gzip_bytes: gzip_len(&bytes)?,
                name,
            });
        }
    }
    chunks.sort_by(|a, b| a.name.cmp(&b.name));

    check_hooks(
        page,
        &fs::read_to_string(pkg.join(format!("{OUT_NAME}.js")))?,
    )?;
    crate::vendor::check_deferred(&pkg)?;

    let dir = page.dir(ws);
    // The page's files are replaced; `dist/firmware/` (`cargo xtask dist`'s other half,
    // xtask/src/firmware.rs) is left as it is.
    clear_dir_except(&dir, KEEP)?;
    fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    copy_file(&ws.root.join("index.html"), &dir.join("index.html"))?;
    copy_tree(&ws.root.join("assets"), &dir.join("assets"))?;
    // The whole of pkg/, so wasm-bindgen's snippets/ (the glue) comes along.
    copy_tree(&pkg, &dir.join("pkg"))?;
    crate::vendor::copy_into(ws, &dir)?;
    check_relative_urls(&dir)?;
    // Last, once the page's files are in place: the offline worker lists them all.
    let version = crate::offline::write_service_worker(&dir)?;
    println!(
        "offline: {} caches this build as {version}",
        crate::offline::SERVICE_WORKER
    );

    let wasm = dir.join("pkg").join(format!("{OUT_NAME}_bg.wasm"));
    let bytes = fs::read(&wasm).with_context(|| format!("reading {}", wasm.display()))?;
    let report = Report {
        wasm_bytes: bytes.len() as u64,
        wasm_gzip_bytes: gzip_len(&bytes)?,
        wasm,
        dir,
        chunks,
    };
    for file in list_files(&report.dir)? {
        let len = fs::metadata(&file)?.len();
        let shown = file.strip_prefix(&ws.root).unwrap_or(&file);
        println!("  {:>10}  {}", group_digits(len), shown.display());
    }
    println!(
        "wasm: {} bytes raw, {} bytes gzipped ({})",
        group_digits(report.wasm_bytes),
        group_digits(report.wasm_gzip_bytes),
        report
            .wasm
            .strip_prefix(&ws.root)
            .unwrap_or(&report.wasm)
            .display()
    );
    for chunk in &report.chunks {
        println!(
            "  lazy chunk: {} bytes raw, {} bytes gzipped (pkg/{}), fetched on first use",
            group_digits(chunk.bytes),
            group_digits(chunk.gzip_bytes),
            chunk.name
        );
    }
    Ok(report)
}

/// Splits the linked wasm `input` at its `#[lazy]` points into `dir` (emptied first): the main
/// module (returned; wasm-bindgen's input), the chunks and [`SPLIT_LINK`] (module docs, step 2).
fn split_wasm(input: &Path, dir: &Path) -> Result<PathBuf> {
    remove_dir_if_present(dir)?;
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let bytes = fs::read(input).with_context(|| format!("reading {}", input.display()))?;
    let main = dir.join(format!("{OUT_NAME}.wasm"));
    let link_name = format!("./{SPLIT_LINK}");
    let main_module = format!("./{OUT_NAME}.js");
    println!(
        "$ wasm-split (wasm_split_cli_support) --link-name {link_name} --main-module {main_module} {}",
        input.display()
    );
    let mut options = SplitOptions::new(&bytes);
    options.output_dir = dir;
    options.main_out_path = &main;
    options.link_name = &link_name;
    options.main_module = &main_module;
    // `eyre`'s report, in words: anyhow cannot wrap it as a source.
    transform(options)
        .map_err(|e| anyhow::anyhow!("{e:#}"))
        .with_context(|| format!("splitting {} at its #[lazy] points", input.display()))?;
    Ok(main)
}

/// Fails when the shipped page's JS module (`js`) exports one of the [`HOOKS`], or the test-only
/// one lacks one.
fn check_hooks(page: Page, js: &str) -> Result<()> {
    for hook in HOOKS {
        let exported = js.contains(&format!("export function {hook}("));
        match (page, exported) {
            (Page::Shipped, true) => bail!(
                "the shipped page exports the test hook `{hook}`: it belongs behind app's `test-hooks` feature"
            ),
            (Page::WithHooks, false) => bail!(
                "the test-only page does not export `{hook}` (feature `test-hooks`): the render specs and the bench need it"
            ),
            _ => {}
        }
    }
    Ok(())
}

/// Fails when `app` builds any crate type besides `cdylib` (see the module docs).
fn check_app_is_cdylib_only(ws: &Workspace) -> Result<()> {
    let manifest = ws.root.join("app").join("Cargo.toml");
    let text =
        fs::read_to_string(&manifest).with_context(|| format!("reading {}", manifest.display()))?;
    let crate_type = text
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("crate-type"))
        .unwrap_or("");
    let types: Vec<&str> = crate_type
        .split(['[', ']', ',', '"', '='])
        .map(str::trim)
        .filter(|t| !t.is_empty() && *t != "crate-type")
        .collect();
    if types != ["cdylib"] {
        bail!(
            "{} must say `crate-type = [\"cdylib\"]` and nothing more (found {types:?}): \
             a crate that is also an rlib is built without LTO",
            manifest.display()
        );
    }
    Ok(())
}

/// Fails when an HTML or CSS file in `dir` refers to a root-absolute URL (`href="/…"`, `url(/…)`),
/// which would break when `dist/` is served from a sub-path.
fn check_relative_urls(dir: &Path) -> Result<()> {
    const ABSOLUTE: [&str; 6] = [
        "href=\"/", "src=\"/", "href='/", "src='/", "url(/", "url(\"/",
    ];
    for file in list_files(dir)? {
        let is_page = matches!(
            file.extension().and_then(|e| e.to_str()),
            Some("html" | "css")
        );
        if !is_page {
            continue;
        }
        let text = fs::read_to_string(&file)?;
        if let Some(bad) = ABSOLUTE.iter().find(|p| text.contains(*p)) {
            bail!(
                "{} uses a root-absolute URL (`{bad}…`); dist/ must use relative URLs only",
                file.display()
            );
        }
    }
    Ok(())
}

pub(crate) fn gzip_len(bytes: &[u8]) -> Result<u64> {
    let mut encoder = GzEncoder::new(Vec::new(), Compression::best());
    encoder.write_all(bytes)?;
    Ok(encoder.finish()?.len() as u64)
}

/// 1234567 → "1 234 567".
pub(crate) fn group_digits(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// What a page build leaves in its directory: the firmware parts.
const KEEP: &[&str] = &["firmware"];

/// Removes everything in `dir` but the entries named in `keep` (nothing when `dir` is missing).
fn clear_dir_except(dir: &Path, keep: &[&str]) -> Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    for entry in fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let entry = entry?;
        if keep.iter().any(|k| entry.file_name() == *k) {
            continue;
        }
        let path = entry.path();
        if entry.file_type()?.is_dir() {
            fs::remove_dir_all(&path)
        } else {
            fs::remove_file(&path)
        }
        .with_context(|| format!("removing {}", path.display()))?;
    }
    Ok(())
}

fn remove_dir_if_present(dir: &Path) -> Result<()> {
    match fs::remove_dir_all(dir) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("removing {}", dir.display())),
    }
}

fn copy_file(from: &Path, to: &Path) -> Result<()> {
    fs::copy(from, to)
        .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
    Ok(())
}

/// Copies the tree under `from` into `to`, creating directories as needed.
pub(crate) fn copy_tree(from: &Path, to: &Path) -> Result<()> {
    fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_tree(&entry.path(), &target)?;
        } else {
            copy_file(&entry.path(), &target)?;
        }
    }
    Ok(())
}

/// Every file under `dir`, sorted.
fn list_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(d) = pending.pop() {
        for entry in fs::read_dir(&d).with_context(|| format!("reading {}", d.display()))? {
            let entry = entry?;
            if entry.file_type()?.is_dir() {
                pending.push(entry.path());
            } else {
                out.push(entry.path());
            }
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hooks_only_in_the_test_only_page() {
        let plain = "export function start() {}\n";
        let hooked = format!(
            "{plain}{}",
            HOOKS
                .iter()
                .map(|h| format!("export function {h}(a) {{}}\n"))
                .collect::<String>()
        );
        assert!(check_hooks(Page::Shipped, plain).is_ok());
        assert!(check_hooks(Page::WithHooks, &hooked).is_ok());
        let err = check_hooks(Page::Shipped, &hooked).unwrap_err().to_string();
        assert!(err.contains("renderReference"), "{err}");
        let err = check_hooks(Page::WithHooks, plain).unwrap_err().to_string();
        assert!(err.contains("does not export"), "{err}");
    }

    #[test]
    fn digit_groups() {
        assert_eq!(group_digits(0), "0");
        assert_eq!(group_digits(999), "999");
        assert_eq!(group_digits(1000), "1 000");
        assert_eq!(group_digits(1_234_567), "1 234 567");
    }

    #[test]
    fn absolute_urls_are_refused() {
        let dir = std::env::temp_dir().join(format!("xtask-urls-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join("index.html"), "<link href=\"assets/style.css\">").unwrap();
        assert!(check_relative_urls(&dir).is_ok());
        fs::write(
            dir.join("index.html"),
            "<script src=\"/pkg/app.js\"></script>",
        )
        .unwrap();
        assert!(check_relative_urls(&dir).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn gzip_shrinks_repetition() {
        let data = vec![7u8; 10_000];
        assert!(gzip_len(&data).unwrap() < 200);
    }
}
