// The renderer against stored reference images, on both backends: the test-only page's
// `renderReference` hook (app/src/render/reference.rs; `cargo xtask dist --hooks`, served at
// REACHLAB_HOOKS_URL — the shipped page has no hooks, which the last spec here checks) draws a fixed scene into an offscreen texture and reads it
// back; the pixels are compared with tests/e2e/reference/<backend>.png within lib/compare.mjs's
// tolerance (per channel; pixelmatch draws the diff). PNGs are read and written with pngjs
// (lib/png.mjs). The actual image and a diff image go to REACHLAB_SCREENSHOTS on every run.
//
// Refresh the references with REACHLAB_UPDATE_REFERENCE=1 (see README.md), then look at them.

import assert from "node:assert/strict";
import { existsSync, mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { fileURLToPath } from "node:url";
import { after, before, describe, it } from "node:test";

import { launch, requireEnv } from "./lib/browser.mjs";
import { TOLERANCE, compareImages, describeComparison } from "./lib/compare.mjs";
import { WITHOUT_WEBGPU, open, rendererStarted } from "./lib/page.mjs";
import { colourCount, decodePng, encodePng } from "./lib/png.mjs";

const REFERENCE_DIR = fileURLToPath(new URL("./reference/", import.meta.url));
const UPDATE = process.env.REACHLAB_UPDATE_REFERENCE === "1";
const screenshots = () => requireEnv("REACHLAB_SCREENSHOTS");
let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});


/** Calls the page's `renderReference(pose)` and returns `{ backend, image }` (image as decodePng's). */
async function renderOffscreen(page, pose) {
  const out = await page.evaluate(async (pose) => {
    // The module index.html loaded (same URL, same instance), already initialised.
    const app = await import(new URL("pkg/app.js", document.baseURI).href);
    const { width, height, backend, rgba } = await app.renderReference(pose);
    let binary = "";
    for (let i = 0; i < rgba.length; i += 0x8000) {
      binary += String.fromCharCode(...rgba.subarray(i, i + 0x8000));
    }
    return { width, height, backend, base64: btoa(binary) };
  }, pose);
  const data = Buffer.from(out.base64, "base64");
  assert.equal(data.length, out.width * out.height * 4, `${pose}: tightly packed RGBA8 rows`);
  return { backend: out.backend, image: { width: out.width, height: out.height, channels: 4, data } };
}

/** Fails unless the image shows a picture: many colours, and not one colour nearly everywhere. */
function assertNotBlank(image, what) {
  const colours = colourCount(image);
  assert.ok(colours > 40, `${what} shows ${colours} colours: blank?`);
  const counts = new Map();
  for (let i = 0; i < image.data.length; i += 4) {
    const key = image.data.readUInt32BE(i);
    counts.set(key, (counts.get(key) ?? 0) + 1);
  }
  const commonest = Math.max(...counts.values()) / (image.width * image.height);
  assert.ok(commonest < 0.9, `${what} is ${(commonest * 100).toFixed(1)}% one colour: nearly uniform`);
}

function save(name, image) {
  const path = join(screenshots(), name);
  writeFileSync(path, encodePng(image));
  return path;
}

for (const backend of ["WebGPU", "WebGL2"]) {
  describe(`offscreen render on ${backend}`, () => {
    const slug = backend.toLowerCase();
    const referencePath = join(REFERENCE_DIR, `${slug}.png`);
    const options = backend === "WebGL2" ? { init: WITHOUT_WEBGPU, hooks: true } : { hooks: true };

    it("matches the reference image, and a moved arm does not", async () => {
      const { page, problems } = await open(browser, options);
      // The page's own renderer has chosen its backend; the hook's renderer chooses the same way.
      assert.equal(await rendererStarted(page), backend);
      const { backend: got, image } = await renderOffscreen(page, "reference");
      assert.equal(got, backend, "the offscreen renderer runs on the backend under test");
      const actualPath = save(`render-${slug}.png`, image);
      assertNotBlank(image, `the ${backend} render (${actualPath})`);

      if (UPDATE) {
        mkdirSync(REFERENCE_DIR, { recursive: true });
        writeFileSync(referencePath, encodePng(image));
        console.log(`REACHLAB_UPDATE_REFERENCE=1: wrote ${referencePath}; look at it before committing it`);
      }
      assert.ok(
        existsSync(referencePath),
        `${referencePath} is missing. Create it with \`REACHLAB_UPDATE_REFERENCE=1 cargo xtask test e2e\`, ` +
          `look at it (the arm, the table, the green target ball) and commit it.`,
      );
      const reference = decodePng(readFileSync(referencePath));
      const result = compareImages(image, reference);
      if (result.diff) save(`render-${slug}-diff.png`, result.diff);
      console.log(`${backend} vs ${referencePath}: ${describeComparison(result)}`);
      assert.ok(
        result.pass,
        `the ${backend} render differs from the reference: ${describeComparison(result)}; see ` +
          `${actualPath} and render-${slug}-diff.png (magenta: outliers). If the change is meant, ` +
          "refresh the reference with REACHLAB_UPDATE_REFERENCE=1 (tests/e2e/README.md).",
      );

      // The comparison can fail: the same scene with the arm elsewhere is far outside it.
      const moved = await renderOffscreen(page, "moved");
      save(`render-${slug}-moved.png`, moved.image);
      assertNotBlank(moved.image, `the ${backend} render of the moved pose`);
      const against = compareImages(moved.image, reference);
      console.log(`${backend} moved pose vs reference: ${describeComparison(against)}`);
      assert.ok(!against.pass, `the moved pose passes as the reference: ${describeComparison(against)}`);
      assert.ok(
        against.outlierShare > 4 * TOLERANCE.maxOutlierShare,
        `the moved pose differs in only ${(against.outlierShare * 100).toFixed(3)}% of pixels`,
      );

      assert.deepEqual(problems, []);
      await page.close();
    });
  });
}

describe("renderReference", () => {
  it("rejects an unknown pose with a message", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU, hooks: true });
    const message = await page.evaluate(async () => {
      const app = await import(new URL("pkg/app.js", document.baseURI).href);
      return app.renderReference("sideways").then(
        () => "resolved",
        (e) => String(e),
      );
    });
    assert.match(message, /no reference pose `sideways`/);
    assert.deepEqual(problems, []);
    await page.close();
  });
});

describe("the shipped page", () => {
  it("exports none of the test hooks, and its page still works", async () => {
    const { page, problems } = await open(browser, { init: WITHOUT_WEBGPU });
    const exported = await page.evaluate(async () => {
      const app = await import(new URL("pkg/app.js", document.baseURI).href);
      return ["renderReference", "benchEnvelope", "benchCartesian"].filter((name) => name in app);
    });
    assert.deepEqual(exported, [], "the shipped page's module exports test hooks");
    assert.equal(await rendererStarted(page), "WebGL2");
    assert.deepEqual(problems, []);
    await page.close();
  });
});
