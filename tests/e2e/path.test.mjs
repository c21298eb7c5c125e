// A program's planned path and the tip's trail in the 3D view, and the hand drawn as the pose
// says: the square example planned draws its tool-tip path (the canvas's `data-path`, the points
// drawn, written once per plan), the trail beside it grows while it plays (`data-trail`) and
// "Back to the target" takes both away; the key says which colour is which. Jogging the gripper
// opens the drawn jaws (`data-jaw`, 0 closed … 1 open on the gripper's limits) and changes the
// picture, and so does a wrist roll (`data-roll`).

import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";

import { launch } from "./lib/browser.mjs";
import { open, rendererStarted, settle } from "./lib/page.mjs";
import { changedShare, decodePng } from "./lib/png.mjs";

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

const mark = async (page, name) => page.getAttribute("#scene", `data-${name}`);
const count = async (page, name) => Number(await mark(page, name));

/** Waits until the view's `data-<name>` reads `want` (a move may not have begun when the jog's
 * readout already shows its goal, so "not moving" alone can be read too early), then asserts it. */
async function markReaches(page, name, want) {
  await page
    .waitForFunction(([n, w]) => document.querySelector("#scene")?.getAttribute(`data-${n}`) === w, [name, want], {
      timeout: 10_000,
    })
    .catch(() => {});
  await still(page);
  assert.equal(await mark(page, name), want);
}

/** The page with its 3D view drawn and the Programs panel open. */
async function ready() {
  const { page, problems } = await open(browser, { width: 1200, height: 1400 });
  const backend = await rendererStarted(page);
  assert.notEqual(backend, "none", "this spec needs a 3D view");
  await page.click("#programs-details summary");
  await page.waitForSelector("#programs-body", { timeout: 15_000 });
  await page.locator("#scene").scrollIntoViewIfNeeded();
  return { page, problems };
}

/** Waits for the arm on screen to stop and the frames after it to be drawn. */
async function still(page) {
  await page.waitForFunction(() => document.querySelector("#scene")?.dataset.moving !== "true", null, {
    timeout: 20_000,
  });
  await settle(page);
  await settle(page);
}

const picture = async (page) => decodePng(await page.locator("#scene").screenshot());

describe("the 3D view of a program and the hand", () => {
  it("draws the square's planned path, a trail that grows beside it, and takes both away on Back to the target", async () => {
    const { page, problems } = await ready();
    assert.equal(await count(page, "path"), 0, "nothing planned, no path");
    assert.equal(await page.isVisible("#path-key"), false);
    await page.selectOption("#program-example", "square");
    await page.click("#program-open-example");
    // Slowly, so the run is still going while the trail is read.
    await page.selectOption("#program-speed", "0.5");
    await page.click("#program-play");
    await page.waitForSelector('#program-state[data-state="playing"]', { timeout: 5_000 });
    await page.waitForFunction(() => Number(document.querySelector("#scene").dataset.path) > 0, null, {
      timeout: 10_000,
    });
    const points = await count(page, "path");
    // One point per 20 ms tick of the run at full speed (the plan is sampled once, at Play),
    // at most the cap of 2 000: the square takes far more than two seconds.
    assert.ok(points > 100 && points <= 2000, `path points: ${points}`);
    assert.equal(await page.isVisible("#path-key"), true, "the key names the path's colour");
    assert.match(await page.textContent("#path-key"), /Blue line: the planned program's tool-tip path; the amber trail/);
    assert.match(await page.getAttribute("#scene", "aria-label"), /blue line shows its tool-tip path and an amber one where the tip has been/);

    // The trail grows while the tip moves, and the path stays the one planned.
    await page.waitForFunction(() => Number(document.querySelector("#scene").dataset.trail) >= 10, null, {
      timeout: 30_000,
    });
    const early = await count(page, "trail");
    await page.waitForFunction((n) => Number(document.querySelector("#scene").dataset.trail) > n + 20, early, {
      timeout: 30_000,
    });
    const later = await count(page, "trail");
    assert.ok(later > early + 20, `the trail grew: ${early} then ${later}`);
    assert.equal(await count(page, "path"), points, "the path is written once per plan");
    // The first waypoint closes the gripper to 60° (a third of its 0°–180° range) by the end of
    // the safe start.
    await page.waitForFunction(() => document.querySelector("#scene").dataset.jaw === "0.33", null, {
      timeout: 30_000,
    });

    // Paused, the trail stays; Back to the target takes the path and the trail away.
    await page.click("#program-pause");
    await still(page);
    const paused = await count(page, "trail");
    assert.ok(paused >= later, `paused trail ${paused}`);
    await page.click("#program-release");
    await page.waitForFunction(() => document.querySelector("#scene").dataset.path === "0", null, {
      timeout: 5_000,
    });
    await still(page);
    assert.ok((await count(page, "trail")) <= 1, `trail after Back to the target: ${await mark(page, "trail")}`);
    assert.equal(await page.isVisible("#path-key"), false);
    // And the hand goes back to the arm's held gripper (home's 90°: half open).
    assert.equal(await mark(page, "jaw"), "0.50");

    // Played again: a new plan, a new path, a trail started afresh.
    await page.click("#program-play");
    await page.waitForFunction(() => Number(document.querySelector("#scene").dataset.path) > 0, null, {
      timeout: 10_000,
    });
    assert.ok((await count(page, "trail")) < later, "a new plan starts the trail afresh");
    await page.click("#program-pause");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("opens and closes the drawn jaws with the gripper jog, and turns them with the wrist roll", async () => {
    const { page, problems } = await ready();
    await still(page);
    assert.equal(await mark(page, "jaw"), "0.50", "home's gripper (90°) is half open");
    assert.equal(await mark(page, "roll"), "0.0");
    await page.click("#jog-keys");
    await page.selectOption("#jog-space", "joints");
    await page.focus("#scene");
    const before = await picture(page);

    // `.` opens by the step (5°) a press: 90° + 4 × 5° = 110°, 0.61 of the range.
    for (let k = 0; k < 4; k++) await page.keyboard.press(".");
    await page.waitForFunction(() => document.querySelector("#jog-pose").getAttribute("data-gripper") === "110.00");
    await markReaches(page, "jaw", "0.61");
    const opened = await picture(page);
    const jawChange = changedShare(before, opened);
    assert.ok(jawChange > 0.0005, `the jaws opened on screen: ${(jawChange * 100).toFixed(3)} % of pixels`);
    assert.ok(jawChange < 0.05, `only the hand changed: ${(jawChange * 100).toFixed(3)} % of pixels`);

    // `,` closes it again, past home: 110° − 8 × 5° = 70°, 0.39.
    for (let k = 0; k < 8; k++) await page.keyboard.press(",");
    await page.waitForFunction(() => document.querySelector("#jog-pose").getAttribute("data-gripper") === "70.00");
    await markReaches(page, "jaw", "0.39");
    assert.ok(changedShare(opened, await picture(page)) > 0.0005, "the jaws closed on screen");

    // 5 picks the wrist roll; → turns it by the step, and the hand's plane turns on screen.
    const level = await picture(page);
    await page.keyboard.press("5");
    for (let k = 0; k < 6; k++) await page.keyboard.press("ArrowRight");
    await page.waitForFunction(() => document.querySelector("#scene").dataset.roll === "30.0", null, {
      timeout: 10_000,
    });
    await still(page);
    const rolled = changedShare(level, await picture(page));
    assert.ok(rolled > 0.0005, `the hand rolled on screen: ${(rolled * 100).toFixed(3)} % of pixels`);
    assert.deepEqual(problems, []);
    await page.close();
  });
});
