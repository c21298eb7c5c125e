// Comparing a rendered image with a reference, in the manner of wgpu's example tests: a pixel is
// an outlier when one of its channels (alpha too) differs by more than a threshold, and the images
// match when outliers are at most a given share of the pixels. The rule is counted here over the
// decoded RGBA bytes; pixelmatch (npm) draws the diff picture. pixelmatch's own rule (a perceptual
// OKLab distance, anti-aliased pixels not counted) is not the verdict: with its defaults a WebGPU
// render passes as the WebGL2 reference, which the per-channel rule tells apart (README.md).

import pixelmatch from "pixelmatch";

/** What the render spec allows: a channel may be off by 16/255, and 0.5% of pixels may be off. */
export const TOLERANCE = { threshold: 16, maxOutlierShare: 0.005 };

/** The diff picture's colours: outliers, and differences within the threshold. */
export const OUTLIER_COLOUR = [255, 0, 255];
export const WITHIN_COLOUR = [255, 176, 0];

/**
 * Compares two decoded RGBA images (`{ width, height, channels: 4, data }`). Returns
 * `{ pass, sameSize, maxDiff, meanDiff, outliers, outlierShare, diff }`: `maxDiff` is the
 * largest channel difference (0..255), `meanDiff` the mean of each pixel's largest channel
 * difference, and `diff` an RGBA image showing the expected image faded to grey, differences
 * within the threshold in amber and outliers in magenta. Images of different sizes never pass
 * (and have no diff image).
 */
export function compareImages(actual, expected, { threshold, maxOutlierShare } = TOLERANCE) {
  const { width, height } = expected;
  const pixels = width * height;
  if (actual.width !== width || actual.height !== height) {
    return { pass: false, sameSize: false, maxDiff: 255, meanDiff: 255, outliers: pixels, outlierShare: 1, diff: null };
  }
  for (const image of [actual, expected]) {
    if (image.channels !== 4 || image.data.length !== pixels * 4) throw new Error("compareImages takes RGBA8 images");
  }
  // Every differing pixel amber on the faded expected image; the outliers are painted over below.
  const diff = { width, height, channels: 4, data: Buffer.alloc(pixels * 4) };
  pixelmatch(expected.data, actual.data, diff.data, width, height, {
    threshold: 0,
    includeAA: true,
    alpha: 0.35,
    diffColor: WITHIN_COLOUR,
  });
  let maxDiff = 0;
  let sum = 0;
  let outliers = 0;
  for (let i = 0; i < pixels * 4; i += 4) {
    let worst = 0;
    for (let k = 0; k < 4; k++) worst = Math.max(worst, Math.abs(actual.data[i + k] - expected.data[i + k]));
    maxDiff = Math.max(maxDiff, worst);
    sum += worst;
    if (worst > threshold) {
      outliers++;
      diff.data.set(OUTLIER_COLOUR, i);
    }
  }
  const outlierShare = outliers / pixels;
  const pass = outlierShare <= maxOutlierShare;
  return { pass, sameSize: true, maxDiff, meanDiff: sum / pixels, outliers, outlierShare, diff };
}

/** One line of figures for the test output. */
export function describeComparison(result, { threshold, maxOutlierShare } = TOLERANCE) {
  if (!result.sameSize) return "the images differ in size";
  return (
    `max channel diff ${result.maxDiff}/255, mean ${result.meanDiff.toFixed(3)}, ` +
    `outliers (> ${threshold}) ${result.outliers} px = ${(result.outlierShare * 100).toFixed(3)}% ` +
    `(allowed ${(maxOutlierShare * 100).toFixed(3)}%)`
  );
}
