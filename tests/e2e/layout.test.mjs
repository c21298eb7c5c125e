// The page's layout on the screens a class has — the school laptop (1366×768), the 1280×800
// Chromebook, a tablet in portrait (820×1180, touch) and a phone (390×844, touch) — with a
// screenshot of each: on the laptops the 3D view and the target controls are both on the first
// screen, the view at least half of it; nothing is wider than the screen; on touch screens every
// button is at least 44 px tall. And an axe-core audit of the page (with the lessons and the lab
// open) with no serious or critical violations.

import assert from "node:assert/strict";
import { createRequire } from "node:module";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl, requireEnv } from "./lib/browser.mjs";
import { decodePng } from "./lib/png.mjs";

const require = createRequire(import.meta.url);
const AXE = require.resolve("axe-core/axe.min.js");

const SCREENS = [
  { name: "laptop-1366x768", width: 1366, height: 768, laptop: true },
  { name: "chromebook-1280x800", width: 1280, height: 800, laptop: true },
  { name: "tablet-820x1180", width: 820, height: 1180, touch: true },
  { name: "phone-390x844", width: 390, height: 844, touch: true },
];

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

async function open(screen) {
  const context = await browser.newContext({
    viewport: { width: screen.width, height: screen.height },
    hasTouch: Boolean(screen.touch),
    isMobile: Boolean(screen.touch),
  });
  const page = await context.newPage();
  const problems = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#scene", { timeout: 15_000 });
  await page.waitForFunction(() => document.querySelector("#scene")?.dataset.firstFrameMs, null, { timeout: 30_000 });
  return { context, page, problems };
}

/** The share of the first screen an element covers, and whether it is wholly on it. */
function onFirstScreen(page, selector) {
  return page.evaluate((sel) => {
    const r = document.querySelector(sel).getBoundingClientRect();
    const w = Math.max(0, Math.min(r.right, innerWidth) - Math.max(r.left, 0));
    const h = Math.max(0, Math.min(r.bottom, innerHeight) - Math.max(r.top, 0));
    return {
      share: (w * h) / (innerWidth * innerHeight),
      whole: r.top >= 0 && r.left >= 0 && r.bottom <= innerHeight && r.right <= innerWidth,
    };
  }, selector);
}

describe("the layout on a class's screens", () => {
  for (const screen of SCREENS) {
    it(`${screen.name}: ${screen.laptop ? "the view and the target on the first screen" : "fits, with finger-sized controls"}`, async () => {
      const { context, page, problems } = await open(screen);
      await page.screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), `layout-${screen.name}.png`) });
      const view = await onFirstScreen(page, "#scene");
      console.log(`${screen.name}: the 3D view covers ${(view.share * 100).toFixed(1)} % of the first screen`);
      const overflow = await page.evaluate(() => document.documentElement.scrollWidth - innerWidth);
      assert.ok(overflow <= 0, `the page is ${overflow}px wider than the screen`);
      if (screen.laptop) {
        assert.ok(view.share >= 0.5, `the view covers only ${(view.share * 100).toFixed(1)} %`);
        for (const sel of ["#target-x", "#target-y", "#target-z", "#pitch-mode"]) {
          assert.ok((await onFirstScreen(page, sel)).whole, `${sel} is not on the first screen`);
        }
      } else {
        assert.ok(view.share > 0.15, `the view covers only ${(view.share * 100).toFixed(1)} %`);
        const small = await page.evaluate(() =>
          [...document.querySelectorAll("button, select, summary")]
            .filter((e) => e.offsetParent !== null)
            .map((e) => [e.id || e.textContent.trim().slice(0, 30), e.getBoundingClientRect().height])
            .filter(([, h]) => h < 44),
        );
        assert.deepEqual(small, [], "controls under 44 px tall on a touch screen");
        // The target boxes take a tap and typing.
        await page.locator("#target-x").scrollIntoViewIfNeeded();
        await page.tap("#target-x");
        await page.fill("#target-x", "18");
        await page.waitForFunction(() => document.querySelector("#tip")?.textContent.includes("18.0"));
      }
      assert.deepEqual(problems, []);
      await context.close();
    });
  }

  it("saves the 3D view and the maps as PNG for a worksheet", async () => {
    const { context, page, problems } = await open(SCREENS[1]);
    const save = async (selector) => {
      const [d] = await Promise.all([page.waitForEvent("download"), page.click(selector)]);
      const { readFileSync } = await import("node:fs");
      return { name: d.suggestedFilename(), image: decodePng(readFileSync(await d.path())) };
    };
    const distinct = (image) => {
      const seen = new Set();
      for (let i = 0; i < image.data.length; i += 4 * 97) seen.add(image.data.readUInt32BE(i));
      return seen.size;
    };
    const view = await save("#view-png");
    assert.equal(view.name, "reachlab-view.png");
    const canvas = await page.evaluate(() => [document.querySelector("#scene").width, document.querySelector("#scene").height]);
    assert.deepEqual([view.image.width, view.image.height], canvas, "the PNG is the view's drawing buffer");
    assert.ok(distinct(view.image) > 20, `the view's PNG is blank (${distinct(view.image)} colours)`);
    assert.match(await page.textContent("#view-png-note"), /Downloaded reachlab-view\.png/);
    await page.locator("#map-png").scrollIntoViewIfNeeded();
    const maps = await save("#map-png");
    assert.equal(maps.name, "reachlab-maps.png");
    const sizes = await page.evaluate(() => ["#map-vertical", "#map-horizontal"].map((s) => [document.querySelector(s).width, document.querySelector(s).height]));
    assert.equal(maps.image.width, sizes[0][0] + 16 + sizes[1][0]);
    assert.ok(distinct(maps.image) > 20, "the maps' PNG has the maps' colours");
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("passes an axe-core audit with no serious or critical violations", async () => {
    const { context, page, problems } = await open(SCREENS[0]);
    await page.click("#lessons-details summary");
    await page.waitForSelector("#lessons-body");
    await page.click("#lab-details summary");
    await page.waitForSelector("#lab-body");
    await page.addScriptTag({ path: AXE });
    const violations = await page.evaluate(async () => {
      // eslint-disable-next-line no-undef
      const r = await axe.run(document, { resultTypes: ["violations"] });
      return r.violations.map((v) => ({
        id: v.id,
        impact: v.impact,
        help: v.help,
        nodes: v.nodes.slice(0, 3).map((n) => n.target.join(" ")),
      }));
    });
    for (const v of violations) console.log(`axe: ${v.impact} ${v.id}: ${v.help} (${v.nodes.join(", ")})`);
    const bad = violations.filter((v) => v.impact === "serious" || v.impact === "critical");
    assert.deepEqual(bad, [], "serious or critical accessibility violations");
    // Keyboard: Tab reaches the target boxes, and the focus is visible there.
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.focus("#target-x");
    const outline = await page.evaluate(() => {
      const s = getComputedStyle(document.activeElement);
      return s.outlineStyle !== "none" || s.boxShadow !== "none";
    });
    assert.ok(outline, "the focused box shows its focus");
    assert.deepEqual(problems, []);
    await context.close();
  });
});
