// Opening the page and reading its readouts, shared by the specs.

import assert from "node:assert/strict";

import { hooksPageUrl, pageUrl } from "./browser.mjs";

export const JOINTS = [
  ["base", "#joint-base"],
  ["shoulder", "#joint-shoulder"],
  ["elbow", "#joint-elbow"],
  ["wrist_pitch", "#joint-wrist-pitch"],
];
export const SERVOS = [1, 2, 3, 4, 5, 6].map((n) => `#servo-${n}`);

// The page shows ik-core's f32 results rounded; the host's maths may differ from wasm's in the
// last bits, so allow half a unit of the last digit shown, plus a little.
export const DEG_TOLERANCE = 0.005 + 1e-3;
export const US_TOLERANCE = 0.05 + 1e-2;

/** A page script that takes WebGPU away before the page's own code runs, so the renderer falls
 * back to WebGL2 (pass it as `init`, or to `page.addInitScript`). */
export const WITHOUT_WEBGPU = () => {
  delete Navigator.prototype.gpu;
};

/** A fresh page at the served URL, collecting anything that went wrong while it loaded; with
 * `hooks`, the test-only build that exports the JS test hooks instead of the shipped one. */
export async function open(browser, { width = 1200, height = 900, init, hooks = false } = {}) {
  const page = await browser.newPage({ viewport: { width, height } });
  if (init) await page.addInitScript(init);
  const problems = [];
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("requestfailed", (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on("response", (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  await page.goto(hooks ? hooksPageUrl() : pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#status", { timeout: 15_000 });
  await settle(page);
  return { page, problems };
}

/**
 * Waits until the 3D view's renderer has drawn its first frame, or given up ("none"), and returns
 * the backend label (`WebGPU`, `WebGL2` or `none`).
 */
export async function rendererStarted(page) {
  await page.waitForFunction(
    () => {
      const label = document.querySelector("#backend")?.textContent;
      if (!label || label === "starting…") return false;
      return label === "none" || document.querySelector("#scene")?.hasAttribute("data-first-frame-ms");
    },
    null,
    { timeout: 20_000 },
  );
  return page.textContent("#backend");
}

/** Lets the reactive updates an input event queued reach the DOM. */
export function settle(page) {
  return page.evaluate(() => new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0))));
}

/** Everything the readouts show, as text. */
export function read(page) {
  return page.evaluate(
    ({ joints, servos }) => {
      const text = (sel) => document.querySelector(sel)?.textContent.trim() ?? null;
      const status = document.querySelector("#status");
      return {
        joints: Object.fromEntries(joints.map(([k, sel]) => [k, text(sel)])),
        servos: servos.map(text),
        branch: text("#branch"),
        toolPitch: text("#tool-pitch"),
        status: text("#status"),
        code: status?.dataset.code ?? null,
      };
    },
    { joints: JOINTS, servos: SERVOS },
  );
}

/** Types a fixture case's input into the form. */
export async function enter(page, input) {
  await page.selectOption("#pitch-mode", input.mode);
  if (input.mode === "fixed") await page.fill("#pitch-deg", input.pitch);
  await page.fill("#target-x", input.x);
  await page.fill("#target-y", input.y);
  await page.fill("#target-z", input.z);
  await settle(page);
}

export function assertNumber(text, decimals, want, tolerance, what) {
  assert.match(text, new RegExp(`^-?\\d+\\.\\d{${decimals}}$`), `${what} shows "${text}"`);
  const got = Number(text);
  assert.ok(
    Math.abs(got - want) <= tolerance,
    `${what}: page shows ${text}, ik-core says ${want} (tolerance ${tolerance})`,
  );
}

/** The readouts show the fixture case's solution. */
export function assertShows(shown, fixtureCase) {
  const want = fixtureCase.expected;
  assert.ok(want.joints_deg, `fixture case ${fixtureCase.name} is reachable`);
  for (const [key] of JOINTS) {
    assertNumber(shown.joints[key], 2, want.joints_deg[key], DEG_TOLERANCE, `${fixtureCase.name}: ${key}`);
  }
  shown.servos.forEach((text, i) => {
    assertNumber(text, 1, want.pulses_us[i], US_TOLERANCE, `${fixtureCase.name}: servo ${i + 1}`);
  });
  assert.equal(shown.branch, want.branch);
  assertNumber(shown.toolPitch, 2, want.pitch_deg, DEG_TOLERANCE, `${fixtureCase.name}: tool pitch`);
  assert.equal(shown.status, "Reachable.");
  assert.equal(shown.code, "ok");
}

