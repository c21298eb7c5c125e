// The target's handle in the 3D view: its ball dragged across the table, shift-dragged or dragged
// by its plumb line up and down, with a mouse and with a finger; the camera stays while the handle
// moves, and a drag that starts away from it still turns the view.
//
// The canvas says where it drew the handle (`data-handle-at`, CSS px on the canvas): the spec puts
// the target on two places with the number boxes, reads where the handle was drawn each time, then
// drags the handle from the first place to the second and expects the boxes to show the second.

import assert from "node:assert/strict";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, requireEnv } from "./lib/browser.mjs";
import { WITHOUT_WEBGPU, open, settle } from "./lib/page.mjs";

// The drag writes the boxes to the millimetre (as a click does); the handle's pixel is read to a
// tenth, so a move lands within a millimetre or two of the place it was read at.
const CM_TOLERANCE = 0.25;
let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

/** Waits until the renderer has started and drawn, and the arm has stopped moving. */
async function ready(page) {
  await page.waitForFunction(() => document.querySelector("#scene")?.dataset.firstFrameMs, null, {
    timeout: 30_000,
  });
  await page.locator("#scene").scrollIntoViewIfNeeded();
  await still(page);
}

/** Waits for the arm to finish its move and the frames after it to be drawn. */
async function still(page) {
  await settle(page);
  await page.waitForFunction(() => document.querySelector("#scene")?.dataset.moving !== "true", null, {
    timeout: 20_000,
  });
  // Two more animation frames: the last change drawn, whichever callback ran first.
  await settle(page);
  await settle(page);
}

/** The target boxes' values. */
async function target(page) {
  const value = async (id) => page.inputValue(`#target-${id}`);
  return { x: await value("x"), y: await value("y"), z: await value("z") };
}

/** Puts the target at `[x, y, z]` through the number boxes. */
async function place(page, [x, y, z]) {
  await page.fill("#target-x", String(x));
  await page.fill("#target-y", String(y));
  await page.fill("#target-z", String(z));
  await still(page);
}

/** Where the page drew the handle, in page coordinates. */
async function handleAt(page) {
  const box = await page.locator("#scene").boundingBox();
  const at = await page.getAttribute("#scene", "data-handle-at");
  assert.ok(at, "the canvas says where the handle is");
  const [x, y] = at.split(" ").map(Number);
  return { x: box.x + x, y: box.y + y };
}

/** Where the handle is drawn for a target at `point`, leaving the target there. */
async function handleFor(page, point) {
  await place(page, point);
  return handleAt(page);
}

/** The axis numbers' placements: they follow the camera, so they change when the view turns. */
function camera(page) {
  return page.$$eval(".axis-label", (spans) => spans.map((s) => s.getAttribute("style")).join("|"));
}

/** A mouse drag from `from` to `to` in steps, with `modifier` held if given. */
async function drag(page, from, to, modifier) {
  if (modifier) await page.keyboard.down(modifier);
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(to.x, to.y, { steps: 12 });
  await page.mouse.up();
  if (modifier) await page.keyboard.up(modifier);
  await still(page);
}

function assertNear(text, want, what) {
  // The page's rounding for the target boxes: one decimal, in cm.
  assert.match(text, /^-?\d+\.\d$/, `${what} shows "${text}"`);
  assert.ok(Math.abs(Number(text) - want) <= CM_TOLERANCE, `${what}: ${text}, expected ${want}`);
}

describe("the target's handle in the 3D view (WebGL2)", () => {
  it("drags the target across the table and up and down without turning the view", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU });
    await ready(page);
    assert.match(await page.getAttribute("#scene", "aria-label"), /drag the target's ball/);

    // Across: from (20, 0, 8) to (26, -7, 8) by the ball.
    const to = await handleFor(page, [26, -7, 8]);
    const from = await handleFor(page, [20, 0, 8]);
    const view = await camera(page);
    await drag(page, from, to);
    let t = await target(page);
    assertNear(t.x, 26, "X after the drag across");
    assertNear(t.y, -7, "Y after the drag across");
    assert.equal(t.z, "8", "the drag across keeps Z (the box was not rewritten)");
    assert.equal(await camera(page), view, "the view did not turn while the handle moved");
    assert.equal(await page.getAttribute("#status", "data-code"), "ok");
    assert.equal(await page.getAttribute("#scene", "data-grab"), null, "let go, nothing is held");

    // Shift on the ball: up from 8 to 15; X and Y stay.
    const up = await handleFor(page, [26, -7, 15]);
    const ball = await handleFor(page, [26, -7, 8]);
    await drag(page, ball, up, "Shift");
    t = await target(page);
    assert.deepEqual([t.x, t.y], ["26", "-7"], "the shift-drag keeps X and Y");
    assertNear(t.z, 15, "Z after the shift-drag");
    assert.equal(await camera(page), view, "the shift-drag on the handle neither pans nor turns");

    // By the plumb line: grabbed 4 cm above the table, taken to 10 cm: the target goes up 6.
    const low = await handleFor(page, [26, -7, 4]);
    const high = await handleFor(page, [26, -7, 10]);
    await place(page, [26, -7, 15]);
    await drag(page, low, high);
    t = await target(page);
    assert.deepEqual([t.x, t.y], ["26", "-7"], "the line drag keeps X and Y");
    assertNear(t.z, 21, "Z after the line drag");
    assert.equal(await camera(page), view, "the line drag did not turn the view");

    // Out of reach: the drag is not refused; the status gives the reason.
    const far = await handleFor(page, [45, 0, 8]);
    const near = await handleFor(page, [20, 0, 8]);
    await drag(page, near, far);
    t = await target(page);
    assertNear(t.x, 45, "X dragged out of reach");
    assert.notEqual(await page.getAttribute("#status", "data-code"), "ok");
    assert.notEqual(await page.textContent("#status"), "Reachable.");
    await page.screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "handle-dragged.png") });

    // After the drags the slider and the number box still move the target, and the handle.
    const before = await handleAt(page);
    await page.fill("#target-x-range", "22");
    await still(page);
    assert.equal(await page.inputValue("#target-x"), "22", "the number box follows the slider");
    assert.equal(await page.getAttribute("#status", "data-code"), "ok");
    const moved = await handleAt(page);
    assert.ok(Math.hypot(moved.x - before.x, moved.y - before.y) > 20, "the handle follows the slider");
    await page.fill("#target-y", "5");
    await still(page);
    assert.notDeepEqual(await handleAt(page), moved, "the handle follows the number box");

    // A drag that starts away from the handle turns the view and leaves the target.
    const box = await page.locator("#scene").boundingBox();
    const start = { x: box.x + box.width * 0.15, y: box.y + box.height * 0.2 };
    const kept = await target(page);
    await drag(page, start, { x: start.x + 120, y: start.y + 30 });
    assert.notEqual(await camera(page), view, "a drag away from the handle turns the view");
    assert.deepEqual(await target(page), kept, "and does not move the target");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("drags the ball with a finger", async () => {
    const context = await browser.newContext({ viewport: { width: 900, height: 1000 }, hasTouch: true });
    await context.addInitScript(WITHOUT_WEBGPU);
    const page = await context.newPage();
    await page.goto(requireEnv("REACHLAB_URL"), { waitUntil: "load" });
    await page.waitForSelector("#status", { timeout: 15_000 });
    await ready(page);
    const to = await handleFor(page, [16, 8, 6]);
    const from = await handleFor(page, [22, 0, 6]);
    const view = await camera(page);
    // Touch events through the DevTools protocol: Chromium turns them into pointer events of
    // type "touch", as a tablet's finger gives.
    const cdp = await context.newCDPSession(page);
    const touch = (type, p) =>
      cdp.send("Input.dispatchTouchEvent", {
        type,
        touchPoints: type === "touchEnd" ? [] : [{ x: p.x, y: p.y, id: 1 }],
      });
    await touch("touchStart", from);
    for (let k = 1; k <= 10; k++) {
      await touch("touchMove", { x: from.x + ((to.x - from.x) * k) / 10, y: from.y + ((to.y - from.y) * k) / 10 });
    }
    await touch("touchEnd");
    await still(page);
    const t = await target(page);
    assertNear(t.x, 16, "X after the finger's drag");
    assertNear(t.y, 8, "Y after the finger's drag");
    assert.equal(t.z, "6");
    assert.equal(await camera(page), view, "the finger on the handle did not turn the view");
    await context.close();
  });
});
