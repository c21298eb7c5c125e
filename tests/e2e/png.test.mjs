// The specs' own PNG encoder and image comparison (lib/png.mjs, lib/compare.mjs), without a
// browser: the render spec's verdicts are only as good as these.

import assert from "node:assert/strict";
import { describe, it } from "node:test";

import { TOLERANCE, compareImages } from "./lib/compare.mjs";
import { crc32, decodePng, encodePng } from "./lib/png.mjs";

/** A 5×3 RGBA image whose every byte differs from its neighbours'. */
function sample() {
  const width = 5;
  const height = 3;
  const data = Buffer.alloc(width * height * 4);
  for (let i = 0; i < data.length; i++) data[i] = (i * 37 + 11) & 0xff;
  return { width, height, channels: 4, data };
}

describe("PNG", () => {
  it("computes the standard CRC-32 check value", () => {
    assert.equal(crc32(Buffer.from("123456789", "ascii")), 0xcbf43926);
    assert.equal(crc32(Buffer.alloc(0)), 0);
  });

  it("decodes what it encodes, byte for byte", () => {
    const image = sample();
    const png = encodePng(image);
    assert.deepEqual([...png.subarray(1, 4)], [0x50, 0x4e, 0x47], "starts with the PNG signature");
    const back = decodePng(png);
    assert.deepEqual(
      { width: back.width, height: back.height, channels: back.channels },
      { width: 5, height: 3, channels: 4 },
    );
    assert.ok(back.data.equals(image.data), "same pixels");
  });

  it("refuses an image whose data does not match its size", () => {
    const image = sample();
    assert.throws(() => encodePng({ ...image, height: 4 }), /has 80 bytes, not 60/);
    assert.throws(() => encodePng({ ...image, width: 0 }), /whole and positive/);
    assert.throws(() => decodePng(Buffer.from("GIF89a not a png")), /not a PNG/);
  });
});

describe("image comparison", () => {
  it("passes identical images with no difference", () => {
    const result = compareImages(sample(), sample());
    assert.equal(result.pass, true);
    assert.equal(result.maxDiff, 0);
    assert.equal(result.outliers, 0);
  });

  it("counts a channel past the threshold as an outlier, and fails on too many", () => {
    const a = sample();
    const small = sample();
    small.data[0] = (small.data[0] + TOLERANCE.threshold) & 0xff;
    const within = compareImages(small, a);
    assert.equal(within.outliers, 0, "a difference at the threshold is allowed");
    assert.equal(within.maxDiff, TOLERANCE.threshold);
    const big = sample();
    big.data[6] = big.data[6] > 127 ? 0 : 255;
    const outside = compareImages(big, a);
    assert.equal(outside.outliers, 1);
    // One pixel of fifteen is far more than the share allowed.
    assert.equal(outside.pass, false);
    assert.deepEqual([...outside.diff.data.subarray(4, 8)], [255, 0, 255, 255], "the outlier is magenta");
    assert.equal(compareImages(big, a, { threshold: 16, maxOutlierShare: 0.1 }).pass, true);
  });

  it("never passes images of different sizes", () => {
    const a = sample();
    const b = { ...sample(), width: 3, height: 5 };
    const result = compareImages(a, b);
    assert.equal(result.pass, false);
    assert.equal(result.sameSize, false);
  });
});
