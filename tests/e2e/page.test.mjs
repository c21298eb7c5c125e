// The page against ik-core: every expected number comes from the fixture xtask writes by calling
// ik-core on the host (xtask/src/fixture.rs); nothing here hard-codes an angle.

import assert from "node:assert/strict";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, loadFixture, pageUrl, requireEnv } from "./lib/browser.mjs";

const JOINTS = [
  ["base", "#joint-base"],
  ["shoulder", "#joint-shoulder"],
  ["elbow", "#joint-elbow"],
  ["wrist_pitch", "#joint-wrist-pitch"],
];
const SERVOS = [1, 2, 3, 4, 5, 6].map((n) => `#servo-${n}`);

// The page shows ik-core's f32 results rounded; the host's maths may differ from wasm's in the
// last bits, so allow half a unit of the last digit shown, plus a little.
const DEG_TOLERANCE = 0.005 + 1e-3;
const US_TOLERANCE = 0.05 + 1e-2;

const caseNamed = loadFixture();
let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

/** A fresh page at the served URL, collecting anything that went wrong while it loaded. */
async function open({ width = 1200, height = 900 } = {}) {
  const page = await browser.newPage({ viewport: { width, height } });
  const problems = [];
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("requestfailed", (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on("response", (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#status", { timeout: 15_000 });
  await settle(page);
  return { page, problems };
}

/** Lets the reactive updates an input event queued reach the DOM. */
function settle(page) {
  return page.evaluate(() => new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0))));
}

/** Everything the readouts show, as text. */
function read(page) {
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
async function enter(page, input) {
  await page.selectOption("#pitch-mode", input.mode);
  if (input.mode === "fixed") await page.fill("#pitch-deg", input.pitch);
  await page.fill("#target-x", input.x);
  await page.fill("#target-y", input.y);
  await page.fill("#target-z", input.z);
  await settle(page);
}

function assertNumber(text, decimals, want, tolerance, what) {
  assert.match(text, new RegExp(`^-?\\d+\\.\\d{${decimals}}$`), `${what} shows "${text}"`);
  const got = Number(text);
  assert.ok(
    Math.abs(got - want) <= tolerance,
    `${what}: page shows ${text}, ik-core says ${want} (tolerance ${tolerance})`,
  );
}

/** The readouts show the fixture case's solution. */
function assertShows(shown, fixtureCase) {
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

describe("reachlab page", () => {
  it("loads from a sub-path with no console errors", async () => {
    const { page, problems } = await open();
    assert.match(page.url(), /\/reachlab\/$/);
    assert.match(await page.title(), /reachlab/);
    for (const label of ["Target X (cm)", "Target Y (cm)", "Target Z (cm)", "Pitch policy", "Tool pitch (°)"]) {
      assert.equal(await page.getByLabel(label, { exact: true }).count(), 1, `one control labelled ${label}`);
      assert.ok(await page.getByText(label, { exact: true }).isVisible(), `label ${label} is visible`);
    }
    const status = page.locator("#status");
    assert.equal(await status.getAttribute("role"), "status");
    assert.equal(await status.getAttribute("aria-live"), "polite");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("opens on the default target with ik-core's joints and pulses", async () => {
    const { page, problems } = await open();
    const fixtureCase = caseNamed("default");
    // The form opens with the very input the fixture solved (both read app/src/defaults.rs).
    for (const axis of ["x", "y", "z"]) {
      assert.equal(await page.inputValue(`#target-${axis}`), fixtureCase.input[axis], `opening ${axis}`);
    }
    assert.equal(await page.inputValue("#pitch-mode"), "auto");
    assert.ok(await page.isDisabled("#pitch-deg"), "the pitch box is off under auto pitch");
    assertShows(await read(page), fixtureCase);
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("updates the readouts as X changes", async () => {
    const { page } = await open();
    const initial = await read(page);
    const moved = caseNamed("x-moved");
    await page.fill("#target-x", moved.input.x);
    await settle(page);
    const shown = await read(page);
    assertShows(shown, moved);
    assert.notDeepEqual(shown.joints, initial.joints, "the joints moved");
    assert.notDeepEqual(shown.servos, initial.servos, "the pulses moved");
    await page.close();
  });

  for (const name of ["table1-1", "fixed-pitch"]) {
    it(`solves fixture case ${name}`, async () => {
      const { page } = await open();
      const fixtureCase = caseNamed(name);
      await enter(page, fixtureCase.input);
      if (fixtureCase.input.mode === "fixed") assert.ok(await page.isEnabled("#pitch-deg"));
      assertShows(await read(page), fixtureCase);
      await page.close();
    });
  }

  it("explains an unreachable target and keeps the last joints", async () => {
    const { page, problems } = await open();
    const initial = await read(page);
    const far = caseNamed("out-of-reach");
    await page.fill("#target-x", far.input.x);
    await settle(page);
    const shown = await read(page);
    assert.equal(shown.status, far.expected.error.message);
    assert.equal(shown.code, far.expected.error.code);
    assert.deepEqual(shown.joints, initial.joints, "joint readouts keep the last reachable pose");
    assert.deepEqual(shown.servos, initial.servos, "servo readouts keep the last reachable pose");
    assert.equal(await page.getAttribute("#target-x", "aria-invalid"), "true");
    assert.ok(await page.isVisible(".stale-note"), "the readouts say they are stale");
    await page.screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "unreachable.png"), fullPage: true });

    // And back to reachable.
    await page.fill("#target-x", caseNamed("default").input.x);
    await settle(page);
    assertShows(await read(page), caseNamed("default"));
    assert.equal(await page.getAttribute("#target-x", "aria-invalid"), "false");
    assert.ok(await page.isHidden(".stale-note"));
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("says which pitches reach when a fixed pitch cannot", async () => {
    const { page } = await open();
    const fixtureCase = caseNamed("pitch-infeasible");
    await enter(page, fixtureCase.input);
    const shown = await read(page);
    assert.equal(shown.status, fixtureCase.expected.error.message);
    assert.equal(shown.code, "pitch_infeasible");
    assert.equal(await page.getAttribute("#pitch-deg", "aria-invalid"), "true");
    await page.close();
  });

  it("saves screenshots (wide and narrow)", async () => {
    const dir = requireEnv("REACHLAB_SCREENSHOTS");
    const wide = await open();
    await wide.page.screenshot({ path: join(dir, "page.png"), fullPage: true });
    await wide.page.close();
    const narrow = await open({ width: 390, height: 844 });
    await narrow.page.screenshot({ path: join(dir, "page-narrow.png"), fullPage: true });
    // Narrow screens stack the cards instead of overflowing sideways.
    const overflow = await narrow.page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 0, `page is ${overflow}px wider than a 390px screen`);
    await narrow.page.close();
  });
});
