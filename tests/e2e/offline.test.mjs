// The page offline after one visit: the service worker `cargo xtask dist` writes (dist/sw.js)
// caches the whole build under one versioned name; with the network off a reload still loads the
// page, solves a target, runs the virtual arm and a lesson step (whose wasm chunk comes from the
// same cache); Chromium finds the page installable (the DevTools protocol's installability
// errors: none).

import assert from "node:assert/strict";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { chromium } from "playwright-core";

import { CHROMIUM, CHROMIUM_ARGS, launch, pageUrl } from "./lib/browser.mjs";

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

describe("the page offline", () => {
  it("loads and works with the network off after one visit, from one build's cache", async () => {
    const context = await browser.newContext({ viewport: { width: 1366, height: 900 } });
    const page = await context.newPage();
    const problems = [];
    page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
    await page.goto(pageUrl(), { waitUntil: "load" });
    await page.waitForFunction(() => navigator.serviceWorker?.controller, null, { timeout: 30_000 });
    const version = await page.evaluate(async () => {
      const text = await (await fetch("./sw.js")).text();
      return text.match(/const VERSION = "([^"]+)"/)[1];
    });
    // One cache, this build's, holding every file the worker lists.
    const caches = await page.evaluate(async () => {
      const names = await caches.keys();
      const cache = await caches.open(names[0]);
      return { names, entries: (await cache.keys()).length };
    });
    assert.deepEqual(caches.names, [version]);
    assert.ok(caches.entries > 20, `only ${caches.entries} files cached`);

    // Installable: asked of a browser profile on disk, as a person's is (a test context is
    // incognito, which Chromium never installs from).
    const profile = mkdtempSync(join(tmpdir(), "reachlab-profile-"));
    try {
      const persistent = await chromium.launchPersistentContext(profile, {
        executablePath: CHROMIUM,
        args: CHROMIUM_ARGS,
        headless: true,
      });
      const p = await persistent.newPage();
      await p.goto(pageUrl(), { waitUntil: "load" });
      await p.waitForFunction(() => navigator.serviceWorker?.controller, null, { timeout: 30_000 });
      const cdp = await persistent.newCDPSession(p);
      const { installabilityErrors } = await cdp.send("Page.getInstallabilityErrors");
      assert.deepEqual(installabilityErrors, [], "Chromium's installability errors");
      await persistent.close();
    } finally {
      rmSync(profile, { recursive: true, force: true });
    }

    // The network off: a reload, a solve, the virtual arm, a lesson step.
    await context.setOffline(true);
    await page.reload({ waitUntil: "load" });
    await page.waitForSelector("#target-x", { timeout: 15_000 });
    await page.fill("#target-x", "17");
    await page.waitForFunction(() => document.querySelector("#tip")?.textContent.includes("17.0"));
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    await page.click("#lessons-details summary");
    await page.waitForSelector("#lessons-body", { timeout: 15_000 });
    await page.fill("#target-x", "40");
    await page.click("#lesson-check");
    await page.waitForFunction(() => document.querySelector("#lesson-result")?.dataset.passed === "true");
    assert.deepEqual(problems, []);
    await context.close();
  });
});
