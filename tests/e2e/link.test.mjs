// The hardware link, end to end: the page's Connection panel against the firmware's own logic,
// both compiled into the page (the virtual arm) and natively (firmware-sim on a pseudo-terminal,
// reached through a stand-in `navigator.serial` whose byte streams node bridges to the pty).
//
// Expected pulses come from the fixture xtask writes by calling ik-core on the host
// (xtask/src/fixture.rs); nothing here hard-codes a number of the arm.

import assert from "node:assert/strict";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { openBridged, openPty, startSim } from "./lib/bridge.mjs";
import { standInPort } from "./lib/serial-bridge.mjs";
import { launch, loadFixture, pageUrl, requireEnv } from "./lib/browser.mjs";
import { settle } from "./lib/page.mjs";
import { decodePng } from "./lib/png.mjs";

// The device reports whole microseconds, of joints sent in centidegrees: within 1 µs of ik-core.
const DEVICE_US_TOLERANCE = 1;
// Soft start (six servos 250 ms apart) plus the slowest move at 90 °/s fits well inside this. A
// bound on waiting, not a timing check: on a loaded 2-core machine the Playwright bridge has
// needed more than 15 s.
const SETTLE_MS = 30_000;
const NO_WEB_SERIAL = "This browser has no Web Serial; use Chrome or Edge, or the virtual arm.";

const caseNamed = loadFixture();
let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

async function open({ init } = {}) {
  const context = await browser.newContext({ viewport: { width: 1200, height: 1400 } });
  const page = await context.newPage();
  const problems = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  if (init) await init(page);
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#link-connect", { timeout: 15_000 });
  return { context, page, problems };
}

async function enter(page, input) {
  await page.selectOption("#pitch-mode", input.mode);
  if (input.mode === "fixed") await page.fill("#pitch-deg", input.pitch);
  await page.fill("#target-x", input.x);
  await page.fill("#target-y", input.y);
  await page.fill("#target-z", input.z);
}

const devicePulses = (page) =>
  page.evaluate(() =>
    [1, 2, 3, 4, 5, 6].map((n) => Number(document.querySelector(`#device-servo-${n}`)?.textContent)),
  );

const text = (page, sel) => page.evaluate((s) => document.querySelector(s)?.textContent.trim(), sel);

function within(got, want, tol = DEVICE_US_TOLERANCE) {
  return got.length === want.length && got.every((g, i) => Number.isFinite(g) && Math.abs(g - want[i]) <= tol);
}

/** Waits until the device reports `want` (µs, ik-core's) on every servo; returns how long it took. */
async function waitForPulses(page, want, what) {
  const t0 = Date.now();
  let got;
  while (Date.now() - t0 < SETTLE_MS) {
    got = await devicePulses(page);
    if (within(got, want)) return Date.now() - t0;
    await page.waitForTimeout(50);
  }
  assert.fail(`${what}: device reports ${JSON.stringify(got)} µs, ik-core says ${JSON.stringify(want)}`);
}

/** The pulses the page solved for its target (µs, as `#servo-N` shows them: 0.1 µs). */
const pagePulses = (page) =>
  page.evaluate(() => [1, 2, 3, 4, 5, 6].map((n) => Number(document.querySelector(`#servo-${n}`)?.textContent)));

/** How many set-joints frames have had their first servo frame back (`#link-apply[data-applied]`). */
const appliedFrames = (page) => page.evaluate(() => Number(document.querySelector("#link-apply")?.dataset.applied));

// The device's whole microseconds against the page's pulses shown to 0.1 µs.
const PAGE_US_TOLERANCE = DEVICE_US_TOLERANCE + 0.05 + 1e-3;

/**
 * Target → first servo frame (ms), over `n` target changes: nudges X back and forth. After each
 * change it waits (bounded) until the panel counts one more set-joints frame answered by a servo
 * frame and the device reports the pulses the page solved for the new target, and only then reads
 * the panel's figure, which is therefore this change's own. A change that never reached the servo
 * fails here. Returns { mean, max, samples }.
 */
async function applyLatency(page, x, n = 10) {
  const samples = [];
  const poses = [];
  for (let i = 0; i < n; i++) {
    const before = await appliedFrames(page);
    const to = String(Number(x) + (i % 2 ? 0 : 0.5));
    await page.fill("#target-x", to);
    await settle(page);
    const want = await pagePulses(page);
    poses.push(want);
    const t0 = Date.now();
    for (;;) {
      const [got, count] = [await devicePulses(page), await appliedFrames(page)];
      if (count > before && within(got, want, PAGE_US_TOLERANCE)) break;
      if (Date.now() - t0 > SETTLE_MS) {
        assert.fail(
          `target change ${i + 1} of ${n} (X = ${to} cm) never reached the servo: ` +
            `${count - before} set-joints frames answered since, device reports ${JSON.stringify(got)} µs, ` +
            `the page solved ${JSON.stringify(want)}`,
        );
      }
      await page.waitForTimeout(20);
    }
    samples.push(Number(await text(page, "#link-apply")));
  }
  // The nudge moves some servo by more than the tolerance, so the device still holding the
  // previous pose could not pass for having reached this one.
  const moved = Math.max(...poses[0].map((p, k) => Math.abs(p - poses[1][k])));
  assert.ok(moved > 2 * PAGE_US_TOLERANCE, `a 0.5 cm nudge moves a servo by ${moved} µs, too little to tell apart`);
  await page.fill("#target-x", x);
  const mean = samples.reduce((a, b) => a + b, 0) / n;
  return { mean: Math.round(mean * 10) / 10, max: Math.max(...samples), samples };
}

async function connect(page) {
  await page.click("#link-connect");
  await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
}

/** Pixels of the 3D view near the device ghost's violet (0x7c3aed). */
async function violetPixels(page) {
  await page.waitForFunction(() => document.querySelector("#backend")?.textContent !== "starting…", null, {
    timeout: 20_000,
  });
  await page.waitForTimeout(300);
  const image = decodePng(await page.locator("#scene").screenshot());
  let n = 0;
  for (let i = 0; i < image.data.length; i += image.channels) {
    const [r, g, b] = [image.data[i], image.data[i + 1], image.data[i + 2]];
    if (Math.abs(r - 0x7c) < 40 && Math.abs(g - 0x3a) < 40 && Math.abs(b - 0xed) < 40) n++;
  }
  return n;
}

describe("the hardware link: virtual arm", () => {
  it("draws the pose the device reports as a ghost arm in the 3D view", async () => {
    const { context, page, problems } = await open();
    // Joint mode moves the drawn arm away while the device keeps the target's pose, so the ghost
    // (hidden inside the arm when the two agree) stands on its own.
    await page.click("#drive-joints");
    await page.fill("#joint-slider-base", "60");
    await page.waitForFunction(() => document.querySelector("#scene")?.dataset.moving !== "true", null, {
      timeout: 20_000,
    });
    const before = await violetPixels(page);
    await connect(page);
    await waitForPulses(page, caseNamed("default").expected.pulses_us, "default target");
    const during = await violetPixels(page);
    assert.ok(during > before + 30, `ghost arm: ${before} violet pixels before connecting, ${during} after`);
    await page.click("#link-disconnect");
    await page.waitForSelector('#link-phase:not([data-phase="connected"])', { timeout: 10_000 });
    const afterwards = await violetPixels(page);
    assert.ok(afterwards < during - 30, `ghost arm gone after disconnecting: ${afterwards} vs ${during}`);
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("connects, shows the hello, and the device reports ik-core's pulses for the target", async (t) => {
    const { context, page, problems } = await open();
    assert.equal(await page.inputValue("#link-device"), "virtual", "the virtual arm is the default");
    await connect(page);
    assert.match(await text(page, "#link-hello"), /reachlab firmware \d+\.\d+\.\d+ \(build unknown\) on virtual arm/);
    await waitForPulses(page, caseNamed("default").expected.pulses_us, "default target");

    const target = caseNamed("link-target");
    await enter(page, target.input);
    const settled = await waitForPulses(page, target.expected.pulses_us, "link target");
    const apply = await applyLatency(page, target.input.x);
    await waitForPulses(page, target.expected.pulses_us, "link target, again");
    assert.equal(await text(page, "#device-state"), "idle");
    const figures = {
      setJointsBytes: Number(await text(page, "#link-frame-bytes")),
      roundTripMs: Number(await text(page, "#link-latency")),
      targetToServoFrameMs: apply,
      settledMs: settled,
    };
    // Timing is reported (diagnostic below), not asserted: the machine is shared. Every change
    // reached the servo (applyLatency waited for each), with its own figure.
    assert.ok(
      apply.samples.length === 10 && apply.samples.every((ms) => Number.isFinite(ms) && ms >= 0),
      `every target change reached a servo frame: ${JSON.stringify(apply.samples)} ms`,
    );
    t.diagnostic(`virtual arm: ${JSON.stringify(figures)}`);
    assert.ok(figures.setJointsBytes >= 20 && figures.setJointsBytes <= 40, "a set-joints frame's size");
    assert.ok(Number(await text(page, "#link-acks")) > 0);
    assert.equal(await text(page, "#link-dropped"), "0");
    await page.locator("#connection").screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "link.png") });

    await page.click("#link-disconnect");
    await page.waitForSelector('#link-phase[data-phase="off"]');
    assert.deepEqual(problems, []);
    await context.close();
  });
});

describe("the hardware link: Stop", () => {
  it("Escape stops the arm at once, nothing moves while stopped, Resume goes on", async () => {
    const { context, page, problems } = await open();
    assert.ok(await page.isHidden("#stop-bar"), "no Stop without an arm");
    await connect(page);
    await waitForPulses(page, caseNamed("default").expected.pulses_us, "default target");
    assert.ok(await page.isVisible("#link-stop"), "Stop is in view while connected");
    // Scrolled to the other end of the page, Stop is still in the window.
    await page.evaluate(() => window.scrollTo(0, 0));
    const box = await page.locator("#link-stop").boundingBox();
    const viewport = page.viewportSize();
    assert.ok(box && box.y >= 0 && box.y + box.height <= viewport.height, `Stop at ${JSON.stringify(box)}`);

    // On the way to a far target, Escape.
    const target = caseNamed("link-target");
    await enter(page, target.input);
    await page.waitForFunction(() => document.querySelector("#device-state")?.textContent.trim() === "moving", null, {
      timeout: 10_000,
    });
    await page.keyboard.press("Escape");
    await page.waitForFunction(() => document.querySelector("#device-state")?.textContent.trim() === "stopped", null, {
      timeout: 5_000,
    });
    assert.ok(await page.isVisible("#link-resume"));
    assert.match(await text(page, "#link-stopped"), /nothing moves until you resume/);
    const held = await devicePulses(page);
    assert.ok(!within(held, target.expected.pulses_us), "stopped short of the target");
    // A new target while stopped: nothing moves, nothing is refused (nothing was sent).
    const nacks = Number(await text(page, "#link-nacks"));
    await enter(page, caseNamed("default").input);
    await page.waitForTimeout(1500);
    assert.deepEqual(await devicePulses(page), held, "nothing moved while stopped");
    assert.equal(await text(page, "#device-state"), "stopped");
    assert.equal(Number(await text(page, "#link-nacks")), nacks);
    // Resume: on to what the page wants now.
    await page.click("#link-resume");
    await waitForPulses(page, caseNamed("default").expected.pulses_us, "default target after resume");
    assert.ok(await page.isHidden("#link-resume"));
    // Within a microsecond of the target a tick before it holds there.
    await page.waitForFunction(() => document.querySelector("#device-state")?.textContent.trim() === "idle", null, {
      timeout: 5_000,
    });
    await page.click("#link-disconnect");
    await page.waitForSelector('#link-phase[data-phase="off"]');
    assert.ok(await page.isHidden("#stop-bar"));
    assert.deepEqual(problems, []);
    await context.close();
  });
});

describe("the hardware link: a browser without Web Serial", () => {
  it("says so clearly, and the virtual arm still works", async () => {
    const { context, page, problems } = await open({
      init: (p) =>
        p.addInitScript(() => {
          delete Navigator.prototype.serial;
          delete navigator.serial;
        }),
    });
    assert.equal(await page.evaluate(() => "serial" in navigator), false);
    await page.selectOption("#link-device", "serial");
    assert.equal(await text(page, "#link-no-serial"), NO_WEB_SERIAL);
    assert.ok(await page.isVisible("#link-no-serial"));
    await page.click("#link-connect");
    assert.equal(await text(page, "#link-message"), NO_WEB_SERIAL);
    assert.equal(await page.getAttribute("#link-phase", "data-phase"), "off");

    await page.selectOption("#link-device", "virtual");
    await connect(page);
    await waitForPulses(page, caseNamed("default").expected.pulses_us, "default target");
    assert.deepEqual(problems, []);
    await context.close();
  });
});

/** Asks the simulator where it is, as a person at a serial monitor would (M114). */
async function m114(path) {
  const pty = openPty(path);
  try {
    const lines = await new Promise((resolve, reject) => {
      let buf = "";
      // The firmware ignores text for 2 s after its last valid binary frame, so ask again every
      // 2.5 s until it answers (a loaded machine delays when that window ends).
      const ask = () => pty.write(Buffer.from("M114\n"));
      const again = setInterval(ask, 2_500);
      const timer = setTimeout(() => {
        clearInterval(again);
        reject(new Error(`no answer to M114: ${JSON.stringify(buf)}`));
      }, SETTLE_MS);
      pty.stream.on("data", (d) => {
        buf += d.toString("latin1");
        const ls = buf.split(/\r?\n/);
        if (ls.includes("ok") && ls.some((l) => l.startsWith("pulses_us:"))) {
          clearTimeout(timer);
          clearInterval(again);
          resolve(ls);
        }
      });
      ask();
    });
    const pulses = lines.find((l) => l.startsWith("pulses_us:")).slice("pulses_us:".length).trim().split(/\s+/).slice(0, 6).map(Number);
    const state = lines.find((l) => / state:/.test(l))?.match(/state:(\w+)/)?.[1];
    return { pulses, state };
  } finally {
    pty.close();
  }
}

describe("the hardware link: Web Serial bridged to firmware-sim", () => {
  let sim;
  before(async () => {
    sim = await startSim();
  });
  after(async () => {
    await sim?.stop();
  });

  it("streams the target and the device reports ik-core's pulses; a corrupted stream moves nothing", async (t) => {
    const { close, page, problems } = await openBridged(open, sim);
    await connect(page);
    assert.match(await text(page, "#link-hello"), /on firmware-sim/);
    // Opening the port released DTR and RTS once, so a board's auto-reset circuit leaves the chip
    // running its firmware (not reset, not in its bootloader).
    assert.deepEqual(await page.evaluate(() => window.__bridge.signals), [
      { dataTerminalReady: false, requestToSend: false },
    ]);
    const home = caseNamed("default").expected.pulses_us;
    await waitForPulses(page, home, "default target over serial");

    // Corrupt every frame the page sends: the device must drop them all and hold.
    await page.evaluate(() => (window.__bridge.corrupt = true));
    const errorsBefore = Number(await text(page, "#device-rx-errors"));
    const target = caseNamed("link-target");
    await enter(page, target.input);
    await page.waitForTimeout(1_500);
    assert.ok(within(await devicePulses(page), home), "corrupted set-joints frames moved nothing");
    assert.ok(Number(await text(page, "#device-rx-errors")) > errorsBefore, "the device counted them");
    assert.ok(Number(await text(page, "#link-dropped")) > 0, "the page counted them as dropped");

    // Clean again: the page sends the target again and the device goes there.
    await page.evaluate(() => (window.__bridge.corrupt = false));
    const settled = await waitForPulses(page, target.expected.pulses_us, "link target over serial");
    const apply = await applyLatency(page, target.input.x);
    await waitForPulses(page, target.expected.pulses_us, "link target over serial, again");
    const t0 = Date.now();
    const rx0 = await page.evaluate(() => window.__bridge.rxBytes);
    const tx0 = await page.evaluate(() => window.__bridge.txBytes);
    await page.waitForTimeout(2_000);
    const seconds = (Date.now() - t0) / 1000;
    const rx = (await page.evaluate(() => window.__bridge.rxBytes)) - rx0;
    const tx = (await page.evaluate(() => window.__bridge.txBytes)) - tx0;
    const figures = {
      setJointsBytes: Number(await text(page, "#link-frame-bytes")),
      roundTripMs: Number(await text(page, "#link-latency")),
      targetToServoFrameMs: apply,
      settledMs: settled,
      idleHostToDeviceBytesPerS: Math.round(tx / seconds),
      deviceToHostBytesPerS: Math.round(rx / seconds),
    };
    t.diagnostic(`serial bridge: ${JSON.stringify(figures)}`);
    await page.click("#link-disconnect");
    await page.waitForSelector('#link-phase[data-phase="off"]');
    assert.deepEqual(problems, []);
    await close();
  });

  it("pulling the cable mid-stream leaves the page usable and the device holding", async (t) => {
    const { close, page, problems, unplug } = await openBridged(open, sim);
    await connect(page);
    const target = caseNamed("link-target");
    await enter(page, target.input);
    await waitForPulses(page, target.expected.pulses_us, "link target over serial");

    await unplug();
    await page.waitForSelector('#link-phase[data-phase="off"]', { timeout: 5_000 });
    assert.match(await text(page, "#link-message"), /disconnected|unplugged/, "the page says what happened");
    assert.ok(!(await page.isDisabled("#link-connect")), "Connect is offered again");

    // The page still solves.
    const other = caseNamed("x-moved");
    await enter(page, other.input);
    await page.waitForFunction(
      (want) => Math.abs(Number(document.querySelector("#servo-1")?.textContent) - want) < 0.1,
      other.expected.pulses_us[0],
    );

    // The device holds its last pose. Its binary session ends 2 s after the last frame; then it
    // answers text again.
    await page.waitForTimeout(2_500);
    const report = await m114(sim.path);
    assert.ok(
      within(report.pulses, target.expected.pulses_us),
      `device holds ${JSON.stringify(report.pulses)}, want ${JSON.stringify(target.expected.pulses_us)}`,
    );
    // The watchdog fires 500 ms after the last frame and holds ("holding"). On a loaded machine the
    // bridge can still hand the pty a frame the page wrote just before the cable went; a valid frame
    // resumes a held arm ("idle", same pose). Either way the arm keeps its pose: it neither moves
    // nor goes limp. The watchdog's own timing is tested in firmware/src/controller/tests.rs.
    t.diagnostic(`device state after the cable was pulled: ${report.state}`);
    assert.ok(["holding", "idle"].includes(report.state), `the device holds still, not ${report.state}`);
    assert.deepEqual(problems, []);
    await close();
  });
});

describe("the hardware link: serial ports that cannot be had", () => {
  const cases = [
    ["no port chosen", { requestError: "NotFoundError" }, /No port was chosen/],
    ["permission denied", { requestError: "SecurityError" }, /Permission to use serial ports was denied/],
    ["the port is busy", { openError: "NetworkError" }, /would not open.*another program/],
  ];
  for (const [what, options, message] of cases) {
    it(`${what}: a clear message, and the virtual arm still works`, async () => {
      const { context, page, problems } = await open({
        init: (p) => p.addInitScript(standInPort, options),
      });
      await page.selectOption("#link-device", "serial");
      await page.click("#link-connect");
      await page.waitForFunction(() => document.querySelector("#link-message")?.textContent.trim() !== "");
      assert.match(await text(page, "#link-message"), message);
      assert.equal(await page.getAttribute("#link-phase", "data-phase"), "off");
      assert.ok(!(await page.isDisabled("#link-connect")), "Connect is offered again");

      await page.selectOption("#link-device", "virtual");
      await connect(page);
      assert.match(await text(page, "#link-hello"), /on virtual arm/);
      assert.equal(await text(page, "#link-message"), "", "the old message is gone");
      assert.deepEqual(problems, []);
      await context.close();
    });
  }
});
