// The 3D view, the sliders, joint mode and the workspace maps, on both graphics backends.
// Expected numbers come from the fixture ik-core wrote on the host (xtask/src/fixture.rs).

import assert from "node:assert/strict";
import { readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, loadFixture, requireEnv } from "./lib/browser.mjs";
import { WITHOUT_WEBGPU, assertShows, open, read, settle } from "./lib/page.mjs";
import { changedShare, colourCount, decodePng } from "./lib/png.mjs";

const caseNamed = loadFixture();
const screenshots = () => requireEnv("REACHLAB_SCREENSHOTS");
// The tip shows two decimals: half a unit of the last digit, plus a little.
const TIP_TOLERANCE = 0.005 + 1e-3;
let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

/** A page script that takes both graphics APIs away before the page's own code runs. */
const WITHOUT_GRAPHICS = () => {
  delete Navigator.prototype.gpu;
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
    return kind === "2d" ? getContext.call(this, kind, ...rest) : null;
  };
};

/** Waits until the renderer has started (or given up) and the arm has stopped moving. */
async function ready(page) {
  await page.waitForFunction(() => document.querySelector("#backend")?.textContent !== "starting…", null, {
    timeout: 20_000,
  });
  await still(page);
}

/** Waits for the arm to finish its move and the last frame to be drawn. */
async function still(page) {
  // Effects and the first tick land within a couple of frames of an input.
  await settle(page);
  await page.waitForTimeout(100);
  await page.waitForFunction(() => document.querySelector("#scene")?.dataset.moving !== "true", null, {
    timeout: 20_000,
  });
  await settle(page);
}

async function canvasImage(page, selector = "#scene") {
  const png = await page.locator(selector).screenshot();
  return { png, image: decodePng(png) };
}

async function saveShot(page, name) {
  await page.screenshot({ path: join(screenshots(), name), fullPage: true });
}

for (const backend of ["WebGPU", "WebGL2"]) {
  describe(`3D view on ${backend}`, () => {
    const options = backend === "WebGL2" ? { init: WITHOUT_WEBGPU } : {};

    it("draws the arm and says which backend it got", async () => {
      const { page, problems } = await open(browser, options);
      await ready(page);
      assert.equal(await page.textContent("#backend"), backend);
      assert.ok(await page.isHidden("#scene-problem"), "no renderer problem shown");
      const { png, image } = await canvasImage(page);
      writeFileSync(join(screenshots(), `scene-${backend.toLowerCase()}.png`), png);
      const colours = colourCount(image);
      assert.ok(colours > 40, `the canvas shows ${colours} colours: blank?`);
      const first = Number(await page.getAttribute("#scene", "data-first-frame-ms"));
      assert.ok(first > 0, "the first frame was drawn");
      console.log(`${backend}: first frame ${first.toFixed(0)} ms after navigation start`);
      await saveShot(page, `page-${backend.toLowerCase()}.png`);
      assert.deepEqual(problems, []);
      await page.close();
    });

    it("moves the arm to ik-core's joints when the X slider moves", async () => {
      const { page, problems } = await open(browser, options);
      await ready(page);
      const before = await canvasImage(page);
      const moved = caseNamed("x-slider");
      assert.equal(await page.getAttribute("#target-x-range", "aria-label"), "Target X (cm) slider");
      await page.fill("#target-x-range", moved.input.x);
      await settle(page);
      assert.equal(await page.inputValue("#target-x"), moved.input.x, "the number box follows the slider");
      assertShows(await read(page), moved);
      await still(page);
      const after = await canvasImage(page);
      const share = changedShare(before.image, after.image);
      assert.ok(share > 0.001, `only ${(share * 100).toFixed(3)}% of the canvas changed`);
      assert.deepEqual(problems, []);
      await page.close();
    });
  });
}

describe("3D view interaction (WebGL2)", () => {
  it("sets the target where the table is clicked", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU });
    await ready(page);
    const box = await page.locator("#scene").boundingBox();
    const x0 = await page.inputValue("#target-x");
    const y0 = await page.inputValue("#target-y");
    // Below the centre of the view is table, in front of the base.
    await page.mouse.click(box.x + box.width * 0.62, box.y + box.height * 0.75);
    await settle(page);
    const x1 = Number(await page.inputValue("#target-x"));
    const y1 = Number(await page.inputValue("#target-y"));
    assert.ok(`${x1}` !== x0 || `${y1}` !== y0, "the click moved the target");
    assert.ok(Math.abs(x1) < 60 && Math.abs(y1) < 60, `target ${x1}, ${y1} lies on the table`);
    // The same spot again picks the same point: the click and the marker agree.
    await page.mouse.click(box.x + box.width * 0.62, box.y + box.height * 0.75);
    await settle(page);
    assert.equal(Number(await page.inputValue("#target-x")), x1);
    assert.equal(Number(await page.inputValue("#target-y")), y1);
    assert.equal(await page.inputValue("#target-z"), caseNamed("default").input.z, "Z is kept");
    // Alt-click sets the height on the vertical plane through the target, keeping X and Y.
    await page.locator("#scene").click({
      position: { x: box.width * 0.55, y: box.height * 0.3 },
      modifiers: ["Alt"],
    });
    await settle(page);
    assert.equal(Number(await page.inputValue("#target-x")), x1, "alt-click keeps X");
    assert.equal(Number(await page.inputValue("#target-y")), y1, "alt-click keeps Y");
    const z = Number(await page.inputValue("#target-z"));
    assert.ok(z > Number(caseNamed("default").input.z), `alt-click above the target raised Z to ${z}`);
    await still(page);
    await saveShot(page, "clicked.png");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("turns, zooms and resets the view from the keyboard and buttons", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU });
    await ready(page);
    const home = await canvasImage(page);
    await page.focus("#scene");
    await page.keyboard.press("ArrowLeft");
    await page.keyboard.press("+");
    await still(page);
    const turned = await canvasImage(page);
    assert.ok(changedShare(home.image, turned.image) > 0.01, "the keys turned the view");
    for (const id of ["#view-front", "#view-side", "#view-top"]) {
      await page.click(id);
      await still(page);
      const shot = await canvasImage(page);
      assert.ok(changedShare(home.image, shot.image) > 0.01, `${id} changed the view`);
    }
    await page.click("#view-reset");
    await still(page);
    const reset = await canvasImage(page);
    assert.ok(changedShare(home.image, reset.image) < 0.002, "reset brings back the opening view");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("drives forward kinematics from the joint sliders", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU });
    await ready(page);
    const fk = loadJointMode();
    await page.click("#drive-joints");
    assert.equal(await page.getAttribute("#drive-joints", "aria-pressed"), "true");
    assert.ok(await page.isDisabled("#target-x"), "the target form is off in joint mode");
    const ids = ["base", "shoulder", "elbow", "wrist-pitch"];
    for (const [i, id] of ids.entries()) {
      await page.fill(`#joint-slider-${id}`, fk.degrees[i]);
    }
    await settle(page);
    const tip = (await page.textContent("#fk-tip")).split(",").map(Number);
    tip.forEach((v, k) => {
      assert.ok(Math.abs(v - fk.tip_cm[k]) <= TIP_TOLERANCE, `tip ${k}: page ${v}, ik-core ${fk.tip_cm[k]}`);
    });
    await still(page);
    await saveShot(page, "joint-mode.png");
    await page.click("#drive-target");
    assert.ok(await page.isEnabled("#target-x"));
    assert.deepEqual(problems, []);
    await page.close();
  });
});

/** The fixture's joint-mode entry: slider angles and the tip ik-core's FK gives for them. */
function loadJointMode() {
  return JSON.parse(readFileSync(requireEnv("REACHLAB_FIXTURE"), "utf8")).joint_mode;
}

describe("workspace maps", () => {
  it("draws both sections with a legend and says how long they took", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU });
    await ready(page);
    for (const id of ["#map-vertical", "#map-horizontal"]) {
      const colours = await page.evaluate((sel) => {
        const c = document.querySelector(sel);
        const data = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
        const seen = new Set();
        for (let i = 0; i < data.length; i += 4) seen.add((data[i] << 16) | (data[i + 1] << 8) | data[i + 2]);
        return seen.size;
      }, id);
      assert.ok(colours > 20, `${id} shows ${colours} colours`);
    }
    assert.match(await page.textContent("#map-legend"), /cm\/°/);
    const ms = Number(await page.getAttribute("#workspace", "data-ms"));
    assert.ok(ms > 0, "data-ms holds the recompute time");
    console.log(`workspace maps: ${ms} ms`);
    const [vertical] = (await page.getAttribute("#workspace", "data-reachable")).split(" ").map(Number);
    // A fixed pitch straight down reaches less of the plane than auto.
    await page.selectOption("#pitch-mode", "fixed");
    await settle(page);
    const [fixed] = (await page.getAttribute("#workspace", "data-reachable")).split(" ").map(Number);
    assert.ok(fixed < vertical, `fixed pitch reaches ${fixed} cells, auto ${vertical}`);
    await saveShot(page, "workspace-fixed-pitch.png");

    // Dexterity: any pitch, so the pitch policy no longer narrows what is coloured; the vertical
    // section reaches what auto pitch reaches (the auto search finds a pitch wherever one exists).
    // A digest of the whole canvas (FNV-1a over its RGBA bytes).
    const pixels = (sel) =>
      page.evaluate((s) => {
        const c = document.querySelector(s);
        const data = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
        let h = 0x811c9dc5;
        for (let i = 0; i < data.length; i++) h = Math.imul(h ^ data[i], 0x01000193) >>> 0;
        return h;
      }, sel);
    const before = await pixels("#map-vertical");
    await page.selectOption("#map-mode", "dexterity");
    await page.waitForSelector('#workspace[data-mode="dexterity"]');
    await settle(page);
    const [dexterous] = (await page.getAttribute("#workspace", "data-reachable")).split(" ").map(Number);
    assert.equal(dexterous, vertical, "dexterity colours every point some pitch reaches");
    assert.match(await page.textContent("#map-legend"), /Range of tool pitches.*0° \(one pitch only\).*180° or more/);
    assert.match(await page.textContent("#map-dexterity-note"), /\d+ points of these sections are reached at one pitch only/);
    assert.ok(await page.isHidden("#map-dexterity-note") === false);
    assert.notEqual(await pixels("#map-vertical"), before, "the section was repainted");
    await saveShot(page, "workspace-dexterity.png");
    // Predicted error: the error model with the page's pitch policy (still fixed here).
    await page.selectOption("#map-mode", "predicted");
    await page.waitForSelector('#workspace[data-mode="predicted"]');
    await settle(page);
    const [predicted] = (await page.getAttribute("#workspace", "data-reachable")).split(" ").map(Number);
    assert.equal(predicted, fixed, "the prediction covers what the pitch policy reaches");
    assert.match(await page.textContent("#map-legend"), /Predicted tip error.*0 cm.*2\.0 cm or more/);
    assert.ok(await page.isVisible("#map-predicted-note"));
    assert.ok(await page.isHidden("#map-dexterity-note"));
    await saveShot(page, "workspace-predicted.png");
    await page.selectOption("#map-mode", "sensitivity");
    await page.waitForSelector('#workspace[data-mode="sensitivity"]');
    assert.match(await page.textContent("#map-legend"), /cm\/°/);
    assert.deepEqual(problems, []);
    await page.close();
  });
});

describe("without WebGPU and WebGL2", () => {
  it("says so and keeps the numbers and maps working", async () => {
    const { page } = await open(browser, { init: WITHOUT_GRAPHICS });
    await ready(page);
    assert.equal(await page.textContent("#backend"), "none");
    assert.ok(await page.isVisible("#scene-problem"));
    assert.match(await page.textContent("#scene-problem"), /neither WebGPU nor WebGL2|cannot be drawn/);
    const moved = caseNamed("x-slider");
    await page.fill("#target-x-range", moved.input.x);
    await settle(page);
    assertShows(await read(page), moved);
    assert.ok(Number(await page.getAttribute("#workspace", "data-ms")) > 0, "the maps still compute");
    await saveShot(page, "no-graphics.png");
    await page.close();
  });
});
