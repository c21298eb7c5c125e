// The render spec's image comparison (lib/compare.mjs) and the specs' PNG helpers over pngjs
// (lib/png.mjs), without a browser: the render spec's verdicts are only as good as these.

import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { describe, it } from "node:test";

import pngjs from "pngjs";

import { OUTLIER_COLOUR, TOLERANCE, WITHIN_COLOUR, compareImages } from "./lib/compare.mjs";
import { decodePng, encodePng } from "./lib/png.mjs";

/** A 100×100 RGBA image (10 000 pixels, so 0.5% is 50) with many colours and opaque alpha. */
function sample() {
  const width = 100;
  const height = 100;
  const data = Buffer.alloc(width * height * 4);
  for (let i = 0; i < data.length; i++) data[i] = i % 4 === 3 ? 255 : 40 + ((i * 37 + 11) % 170);
  return { width, height, channels: 4, data };
}

/** The diff image's pixel `p` as [r, g, b, a]. */
const diffPixel = (result, p) => [...result.diff.data.subarray(p * 4, p * 4 + 4)];

/** A copy of `image` with channel `channel` of the first `count` pixels raised by `by`. */
function offBy(image, by, count = 1, channel = 0) {
  const data = Buffer.from(image.data);
  for (let p = 0; p < count; p++) data[p * 4 + channel] += by;
  return { ...image, data };
}

describe("image comparison", () => {
  it("passes identical images, with no difference in the diff picture", () => {
    const result = compareImages(sample(), sample());
    assert.equal(result.pass, true);
    assert.deepEqual([result.maxDiff, result.meanDiff, result.outliers], [0, 0, 0]);
    for (let p = 0; p < 10_000; p++) {
      const [r, g, b, a] = diffPixel(result, p);
      assert.ok(r === g && g === b && a === 255, `pixel ${p} is grey in the diff picture`);
    }
  });

  it("allows a channel off by the threshold, and counts one off by one more as an outlier", () => {
    const within = compareImages(offBy(sample(), TOLERANCE.threshold), sample());
    assert.equal(within.maxDiff, 16);
    assert.equal(within.outliers, 0, "16/255 is allowed");
    assert.deepEqual(diffPixel(within, 0), [...WITHIN_COLOUR, 255], "a difference within the threshold is amber");
    assert.deepEqual(diffPixel(compareImages(offBy(sample(), 1), sample()), 0), [...WITHIN_COLOUR, 255]);

    const outside = compareImages(offBy(sample(), TOLERANCE.threshold + 1), sample());
    assert.equal(outside.maxDiff, 17);
    assert.equal(outside.outliers, 1, "17/255 is an outlier");
    assert.equal(outside.pass, true, "one outlier in 10 000 pixels is within 0.5%");
    assert.deepEqual(diffPixel(outside, 0), [...OUTLIER_COLOUR, 255], "the outlier is magenta");
    const [r, g, b] = diffPixel(outside, 1);
    assert.ok(r === g && g === b, "its unchanged neighbour is grey");

    // Every channel counts, alpha too, and in either direction.
    for (const channel of [1, 2, 3]) {
      assert.equal(compareImages(offBy(sample(), -17, 1, channel), sample()).outliers, 1, `channel ${channel}`);
    }
  });

  it("passes 0.5% outliers and fails 0.6%", () => {
    const atLimit = compareImages(offBy(sample(), 40, 50), sample());
    assert.equal(atLimit.outliers, 50);
    assert.equal(atLimit.outlierShare, 0.005);
    assert.equal(atLimit.pass, true);
    const over = compareImages(offBy(sample(), 40, 60), sample());
    assert.equal(over.outliers, 60);
    assert.equal(over.pass, false);
    assert.equal(compareImages(offBy(sample(), 40, 60), sample(), { threshold: 16, maxOutlierShare: 0.01 }).pass, true);
    // Many small differences are not outliers at all.
    const faint = compareImages(offBy(sample(), 16, 10_000), sample());
    assert.deepEqual([faint.outliers, faint.pass, faint.meanDiff], [0, true, 16]);
  });

  it("never passes images of different sizes", () => {
    const result = compareImages(sample(), { ...sample(), width: 50, height: 200 });
    assert.equal(result.pass, false);
    assert.equal(result.sameSize, false);
  });
});

describe("PNG helpers (pngjs)", () => {
  it("decodes what it encodes, byte for byte, as RGBA", () => {
    const image = offBy(sample(), -200, 7, 3); // some translucent pixels, kept as they are
    const png = encodePng(image);
    assert.ok(png.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a])));
    const back = decodePng(png);
    assert.deepEqual([back.width, back.height, back.channels], [100, 100, 4]);
    assert.ok(Buffer.isBuffer(back.data) && back.data.equals(image.data), "same pixels");
  });

  it("writes the committed references back byte for byte (a refresh of the same pixels changes no file)", () => {
    for (const name of ["webgpu.png", "webgl2.png"]) {
      const file = readFileSync(new URL(`./reference/${name}`, import.meta.url));
      const image = decodePng(file);
      assert.deepEqual([image.width, image.height], [320, 240], name);
      assert.ok(encodePng(image).equals(file), `${name} re-encodes to the same bytes`);
    }
  });

  it("reads an RGB PNG (as Chromium may write) as opaque RGBA", () => {
    const rgb = pngjs.PNG.sync.write(sample(), { colorType: 2 });
    const back = decodePng(rgb);
    assert.equal(back.channels, 4);
    assert.ok(back.data.equals(sample().data));
  });

  it("refuses an image whose data does not match its size, and what is not a PNG", () => {
    const image = { width: 5, height: 3, data: Buffer.alloc(60) };
    assert.throws(() => encodePng({ ...image, height: 4 }), /has 80 bytes, not 60/);
    assert.throws(() => encodePng({ ...image, width: 0 }), /whole and positive/);
    assert.throws(() => decodePng(Buffer.from("GIF89a not a png")), /not a PNG/);
  });
});
