// The page's performance figures, in headless Chromium (SwiftShader): `cargo xtask bench` serves
// the builds, runs this script and prints what it writes. A benchmark, not a test: it reports
// medians and never fails on a slow machine; it fails only when it cannot measure.
//
// Input (environment): REACHLAB_BENCH_BUILDS, a JSON array of { name, url } (the page as built,
// and the same page after wasm-opt); REACHLAB_BENCH_OUT, where to write the JSON report.
// REACHLAB_BENCH_QUICK=1 takes fewer samples.

import { writeFileSync } from "node:fs";
import { launch, requireEnv } from "../lib/browser.mjs";
import { WITHOUT_WEBGPU } from "../lib/page.mjs";

const builds = JSON.parse(requireEnv("REACHLAB_BENCH_BUILDS"));
const out = requireEnv("REACHLAB_BENCH_OUT");
const quick = process.env.REACHLAB_BENCH_QUICK === "1";
const LOADS = quick ? 3 : 7;
const MAP_RUNS = quick ? 3 : 9;
const MOTIONS = quick ? 3 : 7;

const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
const summary = (xs) => ({
  median: median(xs),
  min: Math.min(...xs),
  max: Math.max(...xs),
  runs: xs.length,
});

/** A fresh page on `url`, WebGPU taken away before the page's code runs when `backend` is WebGL2. */
async function open(browser, url, backend) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await context.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  if (backend === "WebGL2") {
    await page.addInitScript(WITHOUT_WEBGPU);
  }
  await page.goto(url);
  await page.waitForFunction(
    () => {
      const text = document.querySelector("#backend")?.textContent;
      return text !== undefined && text !== "starting…";
    },
    null,
    { timeout: 30_000 },
  );
  const got = (await page.textContent("#backend")).trim();
  if (got !== backend) throw new Error(`asked for ${backend}, the page started "${got}"`);
  return { context, page, errors };
}

/** Milliseconds from navigation start to the first drawn frame, over fresh loads. */
async function firstFrame(browser, url, backend) {
  const times = [];
  for (let i = 0; i < LOADS; i++) {
    const { context, page } = await open(browser, url, backend);
    await page.waitForFunction(() => document.querySelector("#scene")?.dataset.firstFrameMs);
    times.push(Number(await page.getAttribute("#scene", "data-first-frame-ms")));
    await context.close();
  }
  return summary(times);
}

/** The 10⁶-sample envelope, the 10⁴-point dexterity and predicted-error maps, the error model's 10⁴-sample Monte
 * Carlo and the Cartesian comparison, timed
 * inside the page's wasm. */
async function maps(page) {
  return page.evaluate(
    async ({ runs }) => {
      const wasm = await import("./pkg/app.js");
      const result = {};
      for (const [name, pitch] of [
        ["auto", NaN],
        ["fixed -90", -90],
      ]) {
        const section = [];
        const fill = [];
        const total = [];
        let last;
        for (let i = 0; i < runs; i++) {
          last = wasm.benchEnvelope(100, 100, 100, pitch);
          section.push(last[0]);
          fill.push(last[1]);
          total.push(last[0] + last[1]);
        }
        result[name] = { section, fill, total, samples: last[2], reachable: last[3] };
      }
      const dexterity = [];
      let dex;
      for (let i = 0; i < runs; i++) {
        dex = wasm.benchDexterity(100, 100);
        dexterity.push(dex[0]);
      }
      result.dexterity = { ms: dexterity, samples: 1e4, reachable: dex[1] };
      const predicted = [];
      let pred;
      for (let i = 0; i < runs; i++) {
        pred = wasm.benchPredicted(100, 100);
        predicted.push(pred[0]);
      }
      result.predicted = { ms: predicted, samples: 1e4, reachable: pred[1] };
      const monteCarlo = [];
      let mc;
      for (let i = 0; i < runs; i++) {
        mc = wasm.benchMonteCarlo(10000);
        monteCarlo.push(mc[0]);
      }
      result.monteCarlo = { ms: monteCarlo, samples: 1e4, p95Cm: mc[1] };
      const cart = wasm.benchCartesian(100, NaN);
      result.cartesian = { ms: cart[0], samples: 1e6, reachable: cart[1] };
      return result;
    },
    { runs: MAP_RUNS },
  );
}

/**
 * Script time per animation frame while the arm moves, two ways, over motions that start 100 ms
 * after a target change (so the one-off re-solve and section maps the change triggers, reported
 * by the maps figures, fall outside):
 * - `frame`: the page's own count of the time its frame callbacks took (ticking the motion,
 *   building the geometry, recording and submitting the GPU work: `#scene[data-frame-script-ms]`)
 *   per frame drawn;
 * - `all`: Chromium's ScriptDuration (every script and wasm on the main thread, input handling
 *   and reactive updates included) per frame drawn.
 */
async function frameScript(page) {
  const cdp = await page.context().newCDPSession(page);
  await cdp.send("Performance.enable");
  const script = async () =>
    (await cdp.send("Performance.getMetrics")).metrics.find((m) => m.name === "ScriptDuration").value;
  const counters = () =>
    page.evaluate(() => {
      const d = document.querySelector("#scene").dataset;
      return [Number(d.frames), Number(d.frameScriptMs)];
    });
  const frame = [];
  const all = [];
  const targets = [
    ["28", "-12", "6"],
    ["12", "20", "22"],
  ];
  for (let i = 0; i < MOTIONS; i++) {
    const [x, y, z] = targets[i % 2];
    await page.fill("#target-x", x);
    await page.fill("#target-y", y);
    await page.fill("#target-z", z);
    await page.waitForTimeout(100);
    const s0 = await script();
    const [f0, t0] = await counters();
    await page.waitForTimeout(700);
    const s1 = await script();
    const [f1, t1] = await counters();
    if (f1 > f0) {
      frame.push((t1 - t0) / (f1 - f0));
      all.push(((s1 - s0) * 1000) / (f1 - f0));
    }
    await page.waitForFunction(() => document.querySelector("#scene")?.dataset.moving === "false", null, {
      timeout: 10_000,
    });
  }
  if (frame.length === 0) throw new Error("no frames were drawn while the arm moved");
  return { frame: summary(frame), all: summary(all) };
}

const report = { chromium: null, builds: [] };
const browser = await launch();
report.chromium = browser.version();
try {
  for (const { name, url } of builds) {
    const entry = { name, backends: {} };
    for (const backend of ["WebGPU", "WebGL2"]) {
      const first = await firstFrame(browser, url, backend);
      const { context, page, errors } = await open(browser, url, backend);
      const frame = await frameScript(page);
      // The same motions with the envelope's point cloud switched off: what the cloud costs.
      await page.uncheck("#show-envelope");
      const bare = await frameScript(page);
      await page.check("#show-envelope");
      // The maps do not depend on the backend: measured once per build, on the WebGPU page.
      if (backend === "WebGPU") entry.maps = await maps(page);
      await context.close();
      if (errors.length) throw new Error(`${name} ${backend}: page errors: ${errors.join("; ")}`);
      entry.backends[backend] = {
        firstFrameMs: first,
        frameScriptMs: frame.frame,
        allScriptPerFrameMs: frame.all,
        frameScriptNoEnvelopeMs: bare.frame,
      };
      console.log(
        `${name} ${backend}: first frame ${first.median.toFixed(0)} ms, frame callbacks ` +
          `${frame.frame.median.toFixed(2)} ms/frame (${bare.frame.median.toFixed(2)} without the envelope), ` +
          `all script ${frame.all.median.toFixed(2)} ms/frame`,
      );
    }
    report.builds.push(entry);
  }
} finally {
  await browser.close();
}
writeFileSync(out, JSON.stringify(report, null, 2));
