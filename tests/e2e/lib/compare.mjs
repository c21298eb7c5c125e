// Comparing a rendered image with a reference, in the manner of wgpu's example tests: a pixel is
// an outlier when one of its channels differs by more than a threshold, and the images match when
// outliers are at most a given share of the pixels. Alpha is compared too.

/** What the render spec allows: a channel may be off by 16/255, and 0.5% of pixels may be off. */
export const TOLERANCE = { threshold: 16, maxOutlierShare: 0.005 };

/**
 * Compares two decoded images (`{ width, height, channels, data }`, RGB or RGBA). Returns
 * `{ pass, sameSize, maxDiff, meanDiff, outliers, outlierShare, diff }`: `maxDiff` is the
 * largest channel difference (0..255), `meanDiff` the mean of each pixel's largest channel
 * difference, and `diff` an RGBA image (`{ width, height, channels: 4, data }`) showing the
 * expected image faded to grey, differences within the threshold in amber and outliers in
 * magenta. Images of different sizes never pass (and have no diff image).
 */
export function compareImages(actual, expected, { threshold, maxOutlierShare } = TOLERANCE) {
  const pixels = expected.width * expected.height;
  if (actual.width !== expected.width || actual.height !== expected.height) {
    return { pass: false, sameSize: false, maxDiff: 255, meanDiff: 255, outliers: pixels, outlierShare: 1, diff: null };
  }
  const data = Buffer.alloc(pixels * 4);
  let maxDiff = 0;
  let sum = 0;
  let outliers = 0;
  for (let p = 0; p < pixels; p++) {
    const a = p * actual.channels;
    const e = p * expected.channels;
    let worst = 0;
    for (let k = 0; k < 4; k++) {
      const va = k < actual.channels ? actual.data[a + k] : 255;
      const ve = k < expected.channels ? expected.data[e + k] : 255;
      worst = Math.max(worst, Math.abs(va - ve));
    }
    maxDiff = Math.max(maxDiff, worst);
    sum += worst;
    const grey = (expected.data[e] + expected.data[e + 1] + expected.data[e + 2]) / 3;
    let rgb;
    if (worst > threshold) {
      outliers++;
      rgb = [255, 0, 255];
    } else if (worst > 0) {
      rgb = [255, 160 + (worst * 95) / Math.max(threshold, 1), 0];
    } else {
      const faded = 160 + grey * 0.35;
      rgb = [faded, faded, faded];
    }
    data.set([...rgb.map(Math.round), 255], p * 4);
  }
  const outlierShare = outliers / pixels;
  return {
    pass: outlierShare <= maxOutlierShare,
    sameSize: true,
    maxDiff,
    meanDiff: sum / pixels,
    outliers,
    outlierShare,
    diff: { width: expected.width, height: expected.height, channels: 4, data },
  };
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
