// PNG in and out for the specs, through pngjs (npm): decoding whatever Chromium or a reference
// file holds to 8-bit RGBA, and encoding 8-bit RGBA. What is left here is the specs' own
// shape for an image, `{ width, height, channels: 4, data }` (data: a Buffer, RGBA rows, top row
// first), and two measures of a picture that the scene specs use.

import pngjs from "pngjs";

const { PNG } = pngjs;

/** Decodes a PNG (any colour type or depth pngjs reads) to `{ width, height, channels: 4, data }`. */
export function decodePng(buffer) {
  let png;
  try {
    png = PNG.sync.read(buffer);
  } catch (e) {
    throw new Error(`not a PNG pngjs can read: ${e.message}`, { cause: e });
  }
  return { width: png.width, height: png.height, channels: 4, data: png.data };
}

/** Encodes `{ width, height, data }` (exactly width × height × 4 bytes of RGBA) as an 8-bit RGBA PNG. */
export function encodePng({ width, height, data }) {
  if (!(Number.isInteger(width) && Number.isInteger(height) && width > 0 && height > 0)) {
    throw new Error(`cannot encode a ${width}×${height} PNG: both sides must be whole and positive`);
  }
  if (data.length !== width * height * 4) {
    throw new Error(`a ${width}×${height} RGBA image has ${width * height * 4} bytes, not ${data.length}`);
  }
  // Rows unfiltered, zlib's default strategy at level 9: a third the size of pngjs's defaults
  // (adaptive filters, Z_RLE) on the renders, and the committed references byte for byte.
  const image = { width, height, data: Buffer.from(data.buffer, data.byteOffset, data.length) };
  return PNG.sync.write(image, { filterType: 0, deflateLevel: 9, deflateStrategy: 0 });
}

/** How many distinct colours (quantised to 4 bits a channel) an image holds. */
export function colourCount(image) {
  const seen = new Set();
  for (let i = 0; i < image.data.length; i += image.channels) {
    seen.add(((image.data[i] >> 4) << 8) | ((image.data[i + 1] >> 4) << 4) | (image.data[i + 2] >> 4));
  }
  return seen.size;
}

/** The share of pixels (0..1) that differ by more than `threshold` in some channel. */
export function changedShare(a, b, threshold = 24) {
  if (a.width !== b.width || a.height !== b.height) return 1;
  let changed = 0;
  for (let i = 0; i < a.data.length; i += a.channels) {
    for (let k = 0; k < 3; k++) {
      if (Math.abs(a.data[i + k] - b.data[i + k]) > threshold) {
        changed++;
        break;
      }
    }
  }
  return changed / (a.width * a.height);
}
