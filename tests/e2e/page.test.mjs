// The page against ik-core: every expected number comes from the fixture xtask writes by calling
// ik-core on the host (xtask/src/fixture.rs); nothing here hard-codes an angle.

import assert from "node:assert/strict";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, loadFixture, requireEnv } from "./lib/browser.mjs";
import { assertShows, enter, open as openPage, read, rendererStarted, settle } from "./lib/page.mjs";

const caseNamed = loadFixture();
let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

const open = (options) => openPage(browser, options);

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

  it("takes a target typed key by key, minus signs and decimal points included", async () => {
    const { page, problems } = await open();
    await page.fill("#target-y", "");
    // One key at a time, as a person types: "-" and "7." alone are not numbers yet.
    await page.locator("#target-y").pressSequentially("-7.5", { delay: 40 });
    await settle(page);
    assert.equal(await page.inputValue("#target-y"), "-7.5");
    assert.equal(await page.inputValue("#target-y-range"), "-7.5", "the slider follows the box");
    await page.locator("#target-x-range").fill("20");
    await settle(page);
    assert.equal(await page.inputValue("#target-x"), "20", "the box follows its slider");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("opens on the default target with ik-core's joints and pulses", async () => {
    const { page, problems } = await open();
    const fixtureCase = caseNamed("default");
    // The form opens with the very input the fixture solved (both read ik-core's `opening`).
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
    // Both with the 3D view drawn, not its "starting…" placeholder.
    await rendererStarted(wide.page);
    await wide.page.screenshot({ path: join(dir, "page.png"), fullPage: true });
    await wide.page.close();
    const narrow = await open({ width: 390, height: 844 });
    await rendererStarted(narrow.page);
    await narrow.page.screenshot({ path: join(dir, "page-narrow.png"), fullPage: true });
    // Narrow screens stack the cards instead of overflowing sideways.
    const overflow = await narrow.page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 0, `page is ${overflow}px wider than a 390px screen`);
    await narrow.page.close();
  });
});
