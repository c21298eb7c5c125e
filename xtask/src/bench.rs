//! `cargo xtask bench`: the page's performance figures, measured in headless Chromium, printed
//! against the project's goals.
//!
//! 1. `dist` (the page as shipped) and its wasm size, raw and gzipped.
//! 2. The same page after npm binaryen's `wasm-opt -Oz` (installed from `tests/e2e/bench/`'s
//!    lockfile), and its size: the comparison that decides whether `dist` should run it.
//! 3. The test-only build (`dist --hooks`: the same page plus the JS hooks the measurements
//!    call) and its wasm-opt copy served side by side; `tests/e2e/bench/page.bench.mjs`
//!    measures, per build and graphics backend, the first frame after navigation, the script
//!    time per animation frame while the arm moves, and — inside the page's wasm — the
//!    10⁶-sample workspace envelope and a 10⁶-point Cartesian grid solved point by point.
//!
//! A benchmark: it prints medians, and says which goals a run met; it never fails for being slow.
//! `--quick` takes fewer samples.

use std::fs;
use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde_json::Value;

use crate::serve::Server;
use crate::workspace::Workspace;
use crate::{cmd, dist, test};

/// Where the bench mounts each build: the same sub-path the browser tests use.
const MOUNT: &str = "/reachlab/";

/// wasm features the toolchain's wasm32-unknown-unknown output uses; wasm-opt must be told.
const WASM_FEATURES: &[&str] = &[
    "--enable-bulk-memory",
    "--enable-nontrapping-float-to-int",
    "--enable-sign-ext",
    "--enable-mutable-globals",
    "--enable-reference-types",
    "--enable-multivalue",
];

/// The goals the issue sets.
const GOAL_MAP_MS: f64 = 50.0;
/// The dexterity map of a 10⁴-point section, in the page.
const GOAL_DEXTERITY_MS: f64 = 20.0;
/// The error model's Monte Carlo of 10⁴ samples at one pose, in the page.
const GOAL_MONTE_CARLO_MS: f64 = 50.0;
const GOAL_FRAME_SCRIPT_MS: f64 = 4.0;
const GOAL_FIRST_FRAME_MS: f64 = 1500.0;
const GOAL_GZIP_BYTES: u64 = 1_000_000;

/// `cargo xtask bench [--quick]`.
///
/// # Errors
/// When a build, an install or the browser measurement fails.
pub fn bench_command(ws: &Workspace, args: &[String]) -> Result<()> {
    let mut quick = false;
    for arg in args {
        match arg.as_str() {
            "--quick" => quick = true,
            other => bail!("unexpected argument `{other}` (bench takes only `--quick`)"),
        }
    }
    let shipped = dist::dist(ws, dist::Page::Shipped)?;
    // The timings need the JS hooks (benchEnvelope, benchCartesian), which only the test-only
    // build exports; the sizes are the shipped page's.
    let hooked = dist::build(ws, dist::Page::WithHooks)?;
    test::ensure_chromium(ws)?;
    test::npm_ci(ws)?;
    let tools = ws.e2e_dir().join("bench");
    npm_ci_in(&tools)?;
    let wasm_opt = tools.join("node_modules").join(".bin").join("wasm-opt");

    let out = ws.target_dir.join("bench");
    let shipped_opt = optimised_copy(&wasm_opt, &shipped, &out.join("dist-wasm-opt"))?;
    let hooked_opt = optimised_copy(&wasm_opt, &hooked, &out.join("dist-hooks-wasm-opt"))?;
    let sizes = [
        ("dist", shipped.wasm_bytes, shipped.wasm_gzip_bytes),
        (
            "dist + wasm-opt -Oz",
            shipped_opt.wasm_bytes,
            shipped_opt.wasm_gzip_bytes,
        ),
    ];

    let plain = Server::bind("127.0.0.1:0", &hooked.dir, MOUNT)?;
    let optimised = Server::bind("127.0.0.1:0", &hooked_opt.dir, MOUNT)?;
    let builds = serde_json::json!([
        { "name": "dist (test-only build with the bench hooks)", "url": plain.url()? },
        { "name": "dist + wasm-opt -Oz (with the bench hooks)", "url": optimised.url()? },
    ]);
    plain.spawn();
    optimised.spawn();
    let report_path = out.join("page.json");
    cmd::run(
        Command::new("node")
            .current_dir(ws.e2e_dir())
            .arg("bench/page.bench.mjs")
            .env("REACHLAB_BENCH_BUILDS", builds.to_string())
            .env("REACHLAB_BENCH_OUT", &report_path)
            .env("REACHLAB_BENCH_QUICK", if quick { "1" } else { "0" }),
    )?;
    let report: Value = serde_json::from_str(
        &fs::read_to_string(&report_path)
            .with_context(|| format!("reading {}", report_path.display()))?,
    )
    .context("the bench script wrote no valid JSON")?;
    print!("{}", render(&report, &sizes, &shipped.chunks)?);
    println!("(full figures: {})", report_path.display());
    Ok(())
}

/// A copy of `build`'s directory at `dir` with its wasm run through `wasm-opt -Oz`.
fn optimised_copy(wasm_opt: &Path, build: &dist::Report, dir: &Path) -> Result<dist::Report> {
    if dir.exists() {
        fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    dist::copy_tree(&build.dir, dir)?;
    let wasm = dir.join("pkg").join(
        build
            .wasm
            .file_name()
            .context("the wasm path has no file name")?,
    );
    cmd::run(
        Command::new(wasm_opt)
            .arg("-Oz")
            .args(WASM_FEATURES)
            .arg(&build.wasm)
            .arg("-o")
            .arg(&wasm),
    )?;
    let bytes = fs::read(&wasm).with_context(|| format!("reading {}", wasm.display()))?;
    Ok(dist::Report {
        dir: dir.to_path_buf(),
        wasm_bytes: bytes.len() as u64,
        wasm_gzip_bytes: dist::gzip_len(&bytes)?,
        wasm,
        // The chunks are copied as they are: wasm-opt runs on the first load only.
        chunks: build.chunks.clone(),
    })
}

fn npm_ci_in(dir: &Path) -> Result<()> {
    cmd::run(
        Command::new("npm")
            .current_dir(dir)
            .args(["ci", "--no-audit", "--no-fund"]),
    )
}

fn number(v: &Value, path: &[&str]) -> Result<f64> {
    let mut at = v;
    for key in path {
        at = at
            .get(key)
            .with_context(|| format!("the bench report has no `{}`", path.join(".")))?;
    }
    at.as_f64()
        .with_context(|| format!("`{}` in the bench report is not a number", path.join(".")))
}

fn verdict(met: bool) -> &'static str {
    if met { "met" } else { "NOT met" }
}

/// The printed table. `sizes` are the first loads (the main wasm); `chunks` the shipped page's
/// lazily loaded ones, which count only when their code is first used.
fn render(report: &Value, sizes: &[(&str, u64, u64); 2], chunks: &[dist::Chunk]) -> Result<String> {
    use std::fmt::Write as _;
    let mut s = String::new();
    let chromium = report
        .get("chromium")
        .and_then(Value::as_str)
        .unwrap_or("?");
    writeln!(
        s,
        "\nreachlab page benchmark (headless Chromium {chromium}, SwiftShader)"
    )?;
    writeln!(
        s,
        "\nwasm size, first load (goal ≤ {GOAL_GZIP_BYTES} B gzipped)"
    )?;
    for (name, raw, gz) in sizes {
        writeln!(
            s,
            "  {name:<22} {raw:>9} B raw  {gz:>9} B gzipped  {}",
            verdict(*gz <= GOAL_GZIP_BYTES)
        )?;
    }
    for chunk in chunks {
        writeln!(
            s,
            "  lazy chunk {:<40} {:>9} B raw  {:>9} B gzipped  (fetched on first use)",
            chunk.name, chunk.bytes, chunk.gzip_bytes
        )?;
    }
    let builds = report
        .get("builds")
        .and_then(Value::as_array)
        .context("the bench report has no builds")?;
    for build in builds {
        let name = build.get("name").and_then(Value::as_str).unwrap_or("?");
        writeln!(s, "\n{name}")?;
        for pitch in ["auto", "fixed -90"] {
            let samples = number(build, &["maps", pitch, "samples"])?;
            let reachable = number(build, &["maps", pitch, "reachable"])?;
            let total = median_of(build, &["maps", pitch, "total"])?;
            let section = median_of(build, &["maps", pitch, "section"])?;
            writeln!(
                s,
                "  envelope, {pitch:<9} {samples:.0} samples ({reachable:.0} reachable): median {total:.1} ms ({section:.1} ms solving the section)  goal ≤ {GOAL_MAP_MS} ms {}",
                verdict(total <= GOAL_MAP_MS)
            )?;
        }
        let dex = median_of(build, &["maps", "dexterity", "ms"])?;
        let dex_reachable = number(build, &["maps", "dexterity", "reachable"])?;
        writeln!(
            s,
            "  dexterity map, 10^4-point section ({dex_reachable:.0} reachable): median {dex:.1} ms  goal ≤ {GOAL_DEXTERITY_MS} ms {}",
            verdict(dex <= GOAL_DEXTERITY_MS)
        )?;
        let pred = median_of(build, &["maps", "predicted", "ms"])?;
        let pred_reachable = number(build, &["maps", "predicted", "reachable"])?;
        writeln!(
            s,
            "  predicted-error map (linearised), 10^4-point section ({pred_reachable:.0} reachable): median {pred:.1} ms  goal ≤ {GOAL_MAP_MS} ms {}",
            verdict(pred <= GOAL_MAP_MS)
        )?;
        let mc = median_of(build, &["maps", "monteCarlo", "ms"])?;
        let p95 = number(build, &["maps", "monteCarlo", "p95Cm"])?;
        writeln!(
            s,
            "  error model Monte Carlo, 10^4 samples at one pose (p95 {p95:.2} cm): median {mc:.1} ms  goal ≤ {GOAL_MONTE_CARLO_MS} ms {}",
            verdict(mc <= GOAL_MONTE_CARLO_MS)
        )?;
        let cart = number(build, &["maps", "cartesian", "ms"])?;
        writeln!(
            s,
            "  for comparison: 10^6 Cartesian points solved one by one: {cart:.0} ms"
        )?;
        for backend in ["WebGPU", "WebGL2"] {
            let first = number(build, &["backends", backend, "firstFrameMs", "median"])?;
            let frame = number(build, &["backends", backend, "frameScriptMs", "median"])?;
            let worst = number(build, &["backends", backend, "frameScriptMs", "max"])?;
            let bare = number(
                build,
                &["backends", backend, "frameScriptNoEnvelopeMs", "median"],
            )?;
            let all = number(
                build,
                &["backends", backend, "allScriptPerFrameMs", "median"],
            )?;
            writeln!(
                s,
                "  {backend:<7} first frame median {first:.0} ms (goal ≤ {GOAL_FIRST_FRAME_MS} ms {})\n          script per frame while the arm moves: median {frame:.2} ms, worst motion {worst:.2} ms (goal ≤ {GOAL_FRAME_SCRIPT_MS} ms {}); {bare:.2} ms with the envelope hidden; all page script {all:.2} ms per frame drawn",
                verdict(first <= GOAL_FIRST_FRAME_MS),
                verdict(frame <= GOAL_FRAME_SCRIPT_MS)
            )?;
        }
    }
    Ok(s)
}

fn median_of(v: &Value, path: &[&str]) -> Result<f64> {
    let mut at = v;
    for key in path {
        at = at
            .get(key)
            .with_context(|| format!("the bench report has no `{}`", path.join(".")))?;
    }
    let mut xs: Vec<f64> = at
        .as_array()
        .with_context(|| format!("`{}` is not a list", path.join(".")))?
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    if xs.is_empty() {
        bail!("`{}` has no runs", path.join("."));
    }
    xs.sort_by(f64::total_cmp);
    let m = xs.len() / 2;
    Ok(if xs.len() % 2 == 1 {
        xs[m]
    } else {
        0.5 * (xs[m - 1] + xs[m])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_renders_with_verdicts() {
        let build = |name: &str, total: f64| {
            serde_json::json!({
                "name": name,
                "maps": {
                    "auto": { "samples": 1e6, "reachable": 5e5, "total": [total, 1.0, 3.0], "section": [1.0, 1.0, 1.0] },
                    "fixed -90": { "samples": 1e6, "reachable": 1e5, "total": [2.0, 4.0], "section": [1.0, 1.0] },
                    "dexterity": { "ms": [12.0, 30.0, 14.0], "reachable": 5e3 },
                    "predicted": { "ms": [3.0, 4.0, 5.0], "reachable": 6e3 },
                    "monteCarlo": { "ms": [9.0, 8.0, 60.0], "samples": 1e4, "p95Cm": 0.42 },
                    "cartesian": { "ms": 900.0 }
                },
                "backends": {
                    "WebGPU": { "firstFrameMs": { "median": 800.0 }, "frameScriptMs": { "median": 1.5, "max": 2.0 }, "frameScriptNoEnvelopeMs": { "median": 1.0 }, "allScriptPerFrameMs": { "median": 3.0 } },
                    "WebGL2": { "firstFrameMs": { "median": 1600.0 }, "frameScriptMs": { "median": 5.0, "max": 6.0 }, "frameScriptNoEnvelopeMs": { "median": 4.0 }, "allScriptPerFrameMs": { "median": 9.0 } }
                }
            })
        };
        let report = serde_json::json!({ "chromium": "1.0", "builds": [build("dist", 60.0)] });
        let text = render(
            &report,
            &[("dist", 2_000_000, 990_000), ("opt", 1_900_000, 1_000_001)],
            &[dist::Chunk {
                name: "split_install_firmware_1.wasm".to_owned(),
                bytes: 90_000,
                gzip_bytes: 40_000,
            }],
        )
        .unwrap();
        assert!(
            text.contains("lazy chunk split_install_firmware_1.wasm"),
            "{text}"
        );
        // The median of [60, 1, 3] is 3: met; of [2, 4] is 3 as well.
        assert!(text.contains("median 3.0 ms"), "{text}");
        assert!(
            text.contains("dexterity map, 10^4-point section (5000 reachable): median 14.0 ms  goal ≤ 20 ms met"),
            "{text}"
        );
        assert!(
            text.contains("error model Monte Carlo, 10^4 samples at one pose (p95 0.42 cm): median 9.0 ms  goal ≤ 50 ms met"),
            "{text}"
        );
        assert!(text.contains("990000 B gzipped  met"), "{text}");
        assert!(text.contains("1000001 B gzipped  NOT met"), "{text}");
        assert!(
            text.contains("first frame median 1600 ms (goal ≤ 1500 ms NOT met)"),
            "{text}"
        );
        let broken = serde_json::json!({ "builds": [{ "name": "dist" }] });
        assert!(render(&broken, &[("a", 1, 1), ("b", 1, 1)], &[]).is_err());
    }
}
