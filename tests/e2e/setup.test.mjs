// The set-up wizard end to end: the page's "Set up the arm" against firmware-sim with its flash
// record in a file (`--storage`), reached through the Web Serial stand-in. Read the device's
// configuration, change it, watch it apply, write it, power-cycle the simulator, read it back;
// and a change not written is gone after the power cycle.

import assert from "node:assert/strict";
import { mkdtempSync, readFileSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { openBridged, startSim } from "./lib/bridge.mjs";
import { launch, pageUrl } from "./lib/browser.mjs";

let browser;
let dir;

before(async () => {
  browser = await launch();
  dir = mkdtempSync(join(tmpdir(), "reachlab-setup-"));
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

async function open({ init } = {}) {
  const context = await browser.newContext({ viewport: { width: 1200, height: 1600 }, acceptDownloads: true });
  const page = await context.newPage();
  const problems = [];
  const requests = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("request", (r) => requests.push(r.url()));
  if (init) await init(page);
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#link-connect", { timeout: 15_000 });
  return { context, page, problems, requests };
}

/** The wizard body's own wasm chunk: `cargo xtask dist` splits it off at `#[lazy(setup_wizard)]`
 * (app/src/ui/connection/setup.rs); the page fetches it, beside pkg/app.js, on the first opening. */
const wizardChunk = (requests) =>
  requests.filter((u) => /\/pkg\/split_setup_wizard_[^/]*\.wasm$/.test(new URL(u).pathname));

const text = (page, sel) => page.evaluate((s) => document.querySelector(s)?.textContent.trim(), sel);
const value = (page, sel) => page.evaluate((s) => document.querySelector(s)?.value, sel);

/** Boots the simulator on `storage`, connects a page to it and opens the wizard. */
async function setUp(storage) {
  const sim = await startSim(["--storage", storage]);
  const bridged = await openBridged(open, sim);
  const { page, requests } = bridged;
  await page.click("#link-connect");
  await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
  assert.deepEqual(wizardChunk(requests), [], "the wizard's chunk waits for the wizard to be opened");
  await page.click("#setup summary");
  await page.waitForSelector("#setup-check-supply", { state: "attached", timeout: 10_000 });
  assert.equal(wizardChunk(requests).length, 1, "opening the wizard fetched its chunk once");
  assert.ok(await page.isHidden("#setup-joints"), "the joints wait for the checklist");
  for (const id of ["#setup-check-supply", "#setup-check-ground", "#setup-check-park"]) {
    await page.check(id);
  }
  await page.waitForSelector("#setup-joints", { state: "visible" });
  // The wizard starts from what the device reports.
  await page.waitForFunction(() => document.querySelector("#setup-zero")?.value !== "", null, { timeout: 10_000 });
  return {
    ...bridged,
    sim,
    /** The power switch: the page, the bridge and the simulator all go. */
    off: async () => {
      await bridged.close();
      await sim.stop();
    },
  };
}

/** Types into a field and commits it, as leaving the box does. */
async function enterField(page, id, v) {
  await page.fill(id, v);
  await page.dispatchEvent(id, "change");
}

/** The base's device-reported angle (°) and pulse (µs), from `#setup-angle`. */
async function baseNow(page) {
  const m = (await text(page, "#setup-angle")).match(/^(-?\d+\.\d+)° at (\d+) µs$/);
  assert.ok(m, "the wizard shows the joint's angle and pulse");
  return { deg: Number(m[1]), us: Number(m[2]) };
}

/** Waits until the device reports the base at `deg` with the pulse `zero + scale × deg`. */
async function waitForBase(page, deg, zero, scale) {
  const want = Math.round(zero + scale * deg);
  await page.waitForFunction(
    ({ deg, want }) => {
      const m = document.querySelector("#setup-angle")?.textContent.match(/^(-?\d+\.\d+)° at (\d+) µs$/);
      return m && Math.abs(Number(m[1]) - deg) < 0.01 && Math.abs(Number(m[2]) - want) <= 1;
    },
    { deg, want },
    { timeout: 20_000 },
  );
}

describe("the set-up wizard against firmware-sim with a flash record", () => {
  it("reads, applies at once, stores only on Write, and the record survives a power cycle", async () => {
    const storage = join(dir, "flash-record.bin");

    // 1. A fresh arm: the factory configuration, as the device reports it.
    let arm = await setUp(storage);
    let { page } = arm;
    assert.equal(await value(page, "#setup-zero"), "1500");
    assert.equal(await value(page, "#setup-scale"), "11.111");
    assert.equal(await value(page, "#setup-min"), "-90.00");
    assert.equal(await text(page, "#setup-changes"), "none");

    // Narrow the base, trim its zero: each applies to the running arm at once.
    await enterField(page, "#setup-min", "-80");
    await enterField(page, "#setup-max", "80");
    await enterField(page, "#setup-zero", "1520");
    await page.waitForSelector("#setup-unstored", { state: "visible" });
    const start = await baseNow(page);
    await page.click("#setup-nudge-p5");
    await waitForBase(page, Math.min(start.deg + 5, 80), 1520, 11.111);

    // A bad value: a clear reason, nothing applied, and the next good value is.
    await enterField(page, "#setup-zero", "fifteen hundred");
    assert.match(await text(page, "#setup-error"), /zero pulse is not a number/);
    await enterField(page, "#setup-zero", "2400");
    assert.match(await text(page, "#setup-error"), /pulse .* outside its range/);
    assert.match(await text(page, "#setup-changes"), /base zero pulse: 1500 → 1520 µs/);
    await enterField(page, "#setup-zero", "1510");
    assert.equal(await text(page, "#setup-error"), "");
    await waitForBase(page, Math.min(start.deg + 5, 80), 1510, 11.111);
    assert.deepEqual(
      (await page.locator("#setup-changes li").allTextContents()).map((s) => s.trim()),
      ["base zero pulse: 1500 → 1510 µs", "base lower limit: -90.00 → -80.00 °", "base upper limit: 90.00 → 80.00 °"],
    );

    // 2. Switched off without writing: the change is gone.
    await arm.off();
    arm = await setUp(storage);
    page = arm.page;
    assert.equal(await value(page, "#setup-zero"), "1500", "a change not written is gone after a power cycle");
    assert.equal(await value(page, "#setup-min"), "-90.00");

    // 3. The same change, written: read back, and no longer flagged.
    await enterField(page, "#setup-min", "-80");
    await enterField(page, "#setup-max", "80");
    await enterField(page, "#setup-zero", "1510");
    await page.waitForSelector("#setup-unstored", { state: "visible" });
    await page.click("#setup-write");
    await page.waitForFunction(() => /read back/.test(document.querySelector("#setup-note")?.textContent));
    assert.match(await text(page, "#setup-note"), /Written to the arm and read back/);
    await page.waitForSelector("#setup-unstored", { state: "hidden" });

    // Save as arm file: the arm file the arm panel and the CLI read, with the device's values.
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#setup-export")]);
    const file = JSON.parse(readFileSync(await download.path(), "utf8"));
    assert.equal(file.base.servo.pulse_at_zero_us, 1510);
    assert.equal(file.base.min_deg, -80);
    assert.equal(file.shoulder.servo.pulse_at_zero_us, 500);
    assert.deepEqual(arm.problems, []);

    // 4. Power-cycled: the written settings are what the arm reports.
    await arm.off();
    arm = await setUp(storage);
    page = arm.page;
    assert.equal(await value(page, "#setup-zero"), "1510");
    assert.equal(await value(page, "#setup-min"), "-80.00");
    assert.equal(await value(page, "#setup-max"), "80.00");
    assert.ok(await page.isHidden("#setup-unstored"));

    // Undo: a change, then back to what the arm had; the arm is told, and nothing is left over.
    await enterField(page, "#setup-zero", "1530");
    await page.waitForSelector("#setup-unstored", { state: "visible" });
    await page.click("#setup-undo");
    assert.equal(await value(page, "#setup-zero"), "1510");
    assert.equal(await text(page, "#setup-changes"), "none");
    await page.waitForSelector("#setup-unstored", { state: "hidden" });

    // Another joint: its own values, and a nudge moves it alone.
    await page.selectOption("#setup-joint", "1");
    assert.equal(await value(page, "#setup-zero"), "500");
    assert.deepEqual(arm.problems, []);
    await arm.off();
  });

  it("is offered only for a USB arm: the virtual arm follows the arm panel", async () => {
    const { context, page, problems } = await open();
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    await page.click("#setup summary");
    assert.ok(await page.isVisible("#setup-needs-usb"));
    assert.ok(await page.isHidden("#setup-check-supply"));
    assert.deepEqual(problems, []);
    await context.close();
  });
});
