// Install firmware, without a chip: the page's flasher (app/js/install.js over esptool-js) on a
// stand-in Web Serial port whose board never answers, as a board that is not in its ROM's
// download mode does. What esptool-js does to the port's DTR and RTS lines is recorded and
// checked against the reset sequence it must pick for the port, and the page must say what to do
// and stay usable. The emulator specs (install-chip.test.mjs) write a real image.

import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl } from "./lib/browser.mjs";
import { bridgePort, lineStates, silentBoard } from "./lib/serial-bridge.mjs";

/** What esptool-js 0.7.0's detectChip("default_reset") tries before it gives up. */
const ESPTOOL_CONNECT_ATTEMPTS = 7;
/**
 * esptool-js's UsbJtagSerialReset (lib/reset.js), as line states: from both released, DTR
 * (IO9 low), both, RTS alone (reset with IO9 still held), both released: the C3's USB-Serial-JTAG
 * reads that as "reset into download mode". 14 setSignals calls a try (each RTS change re-sends
 * DTR, esptool's workaround for usbser.sys).
 */
const USB_JTAG_TRY = ["D1R0", "D1R1", "D0R1", "D0R0"];
const USB_JTAG_CALLS = 14;
/** esptool-js's ClassicReset through a USB-UART bridge: EN low, then IO0 low with EN high, then released. */
const CLASSIC_TRY = ["D0R1", "D1R0", "D0R0"];
const CLASSIC_CALLS = 3;
/** Espressif's USB-Serial-JTAG (the C3's own USB port), and a CP2102 USB-UART bridge. */
const USB_JTAG = { usbVendorId: 0x303a, usbProductId: 0x1001 };
const CP2102 = { usbVendorId: 0x10c4, usbProductId: 0xea60 };
/** A bound on waiting for esptool-js to give up on a silent board (it takes about 6 s). */
const GIVE_UP_MS = 60_000;
const FLASHER = "vendor/esptool-js/bundle.js";
/** The install's own wasm chunk: `cargo xtask dist` splits it off at `#[lazy(install_firmware)]`
 * (app/src/link/install.rs), and the page fetches it, beside pkg/app.js, on the first click. */
const INSTALL_CHUNK = /\/pkg\/split_install_firmware_[^/]*\.wasm$/;
const NO_WEB_SERIAL =
  "This browser has no Web Serial, so it cannot install firmware (Safari and browsers on iPad have none): use Chrome, Edge or Firefox 151 or later on a computer.";

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

const text = (page, sel) => page.evaluate((s) => document.querySelector(s)?.textContent.trim(), sel);
const repeat = (list, n) => Array.from({ length: n }, () => list).flat();

/** A fresh page: with a stand-in port (`info`) behind a silent board, or `init` instead. */
async function open({ info, init } = {}) {
  const context = await browser.newContext({ viewport: { width: 1200, height: 1400 } });
  const page = await context.newPage();
  const problems = [];
  const requests = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("request", (r) => requests.push(r.url()));
  page.on("response", (r) => {
    if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`);
  });
  const port = info ? await bridgePort(page, info, silentBoard()) : null;
  if (init) await page.addInitScript(init);
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#install-button", { timeout: 15_000 });
  return { context, page, port, problems, requests };
}

/** Clicks Install and waits (bounded) until the page reports how it ended. `holdsPort`: the
 * install gets a port (so Connect must wait while it runs). */
async function install(page, { holdsPort = true } = {}) {
  await page.click("#install-button");
  // While the flasher holds the port, Connect waits (as Install waits for a session).
  if (holdsPort) await page.waitForSelector("#link-connect:disabled", { timeout: 5_000 });
  await page.waitForSelector('#install-result:is([data-outcome="ok"], [data-outcome="error"])', {
    timeout: GIVE_UP_MS,
  });
  return {
    outcome: await page.getAttribute("#install-result", "data-outcome"),
    error: await page.getAttribute("#install-result", "data-error"),
    text: await text(page, "#install-result"),
  };
}

async function connectVirtualArm(page) {
  await page.selectOption("#link-device", "virtual");
  await page.click("#link-connect");
  await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
  assert.match(await text(page, "#link-hello"), /on virtual arm/);
  await page.click("#link-disconnect");
  await page.waitForSelector('#link-phase[data-phase="off"]');
}

const flasherRequests = (requests) => requests.filter((u) => u.includes(FLASHER));
const chunkRequests = (requests) => requests.filter((u) => INSTALL_CHUNK.test(new URL(u).pathname));

describe("Install firmware: the section", () => {
  it("loads nothing of the flasher until Install is clicked, and waits while a link holds the port", async () => {
    const { context, page, problems, requests } = await open({ info: CP2102 });
    assert.deepEqual(flasherRequests(requests), [], "the first load fetches no esptool-js");
    assert.deepEqual(chunkRequests(requests), [], "nor the install's wasm chunk");
    assert.ok(
      requests.some((u) => new URL(u).pathname.endsWith("/pkg/app_bg.wasm")),
      "the first load fetches the main wasm",
    );
    assert.ok(
      requests.some((u) => /\/snippets\/.*\/js\/install\.js$/.test(u)),
      "the glue (wasm-bindgen's snippet) is loaded with the page",
    );
    assert.equal(await page.isDisabled("#install-button"), false);
    assert.equal(await page.isVisible("#install-offer"), false, "no offer before a device failed to answer");

    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    assert.equal(await page.isDisabled("#install-button"), true, "Install waits while the virtual arm is connected");
    assert.match(await text(page, "#install-busy"), /^Disconnect first/);
    assert.ok(await page.isVisible("#install-busy"));
    await page.click("#link-disconnect");
    await page.waitForSelector('#link-phase[data-phase="off"]');
    assert.equal(await page.isDisabled("#install-button"), false);
    assert.equal(await page.isVisible("#install-busy"), false);
    assert.deepEqual(flasherRequests(requests), [], "still no esptool-js");
    assert.deepEqual(chunkRequests(requests), [], "nor the install's chunk: a session is not an install");
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("without Web Serial says so, and the virtual arm still works", async () => {
    const { context, page, problems } = await open({
      init: () => {
        delete Navigator.prototype.serial;
      },
    });
    assert.equal(await page.evaluate(() => "serial" in navigator), false);
    assert.ok(await page.isVisible("#install-no-serial"));
    assert.equal(await text(page, "#install-no-serial"), NO_WEB_SERIAL);
    const result = await install(page, { holdsPort: false });
    assert.deepEqual(result, { outcome: "error", error: "no-web-serial", text: NO_WEB_SERIAL });
    await connectVirtualArm(page);
    assert.deepEqual(problems, []);
    await context.close();
  });
});

describe("Install firmware: a board that never answers", () => {
  it("over the C3's USB-Serial-JTAG: offered after no hello, esptool-js's USB-Serial-JTAG reset, hold BOOT and press RESET; the page stays usable", async () => {
    const { context, page, port, problems, requests } = await open({ info: USB_JTAG });
    // Connect first, as a maker with a blank board would: no hello, so the page offers the install.
    await page.selectOption("#link-device", "serial");
    await page.click("#link-connect");
    await page.waitForSelector("#install-offer:not([hidden])", { timeout: 15_000 });
    assert.equal(await page.getAttribute("#link-phase", "data-phase"), "off");
    assert.equal(
      await text(page, "#install-offer"),
      "The device on that port does not speak this page's protocol. Install the firmware (your arm's stored configuration is kept).",
    );
    const before = await port.state();
    assert.equal(before.closes, before.opens, "the link closed the port it opened");
    const signalsBefore = before.signals.length;
    assert.deepEqual(flasherRequests(requests), [], "no esptool-js before the click");
    assert.deepEqual(chunkRequests(requests), [], "nor the install's wasm chunk");

    const result = await install(page);
    assert.equal(result.outcome, "error");
    assert.equal(result.error, "no-download-mode", result.text);
    assert.match(result.text, /not in download mode and nothing was written/);
    assert.match(result.text, /Hold its BOOT button, press and release RESET, let go of BOOT/);
    assert.equal(flasherRequests(requests).length, 1, "esptool-js was fetched once, on the click");
    const chunks = chunkRequests(requests);
    assert.equal(chunks.length, 1, `the install's wasm chunk was fetched once, on the click: ${chunks}`);
    assert.ok(
      chunks[0].startsWith(new URL("pkg/", pageUrl()).href),
      `the chunk is fetched beside pkg/app.js under the page's sub-path: ${chunks[0]}`,
    );

    const after = await port.state();
    const calls = after.signals.slice(signalsBefore);
    assert.deepEqual(
      lineStates(calls),
      ["D0R0", ...repeat(USB_JTAG_TRY, ESPTOOL_CONNECT_ATTEMPTS)],
      `esptool-js's USB-Serial-JTAG reset, ${ESPTOOL_CONNECT_ATTEMPTS} times: ${JSON.stringify(calls)}`,
    );
    assert.equal(calls.length, USB_JTAG_CALLS * ESPTOOL_CONNECT_ATTEMPTS);
    assert.equal(after.opens, before.opens + 1, "the flasher opened the port once");
    assert.equal(after.closes, after.opens, "and closed it again");
    assert.ok(after.txBytes > before.txBytes, "it sent its sync packets");

    // The next good action is still served: the port opens again for a link, and the virtual
    // arm connects.
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="off"]', { timeout: 15_000 });
    assert.equal((await port.state()).opens, after.opens + 1, "the link could open the port again");
    await connectVirtualArm(page);
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("through a USB-UART bridge: esptool-js's classic DTR/RTS reset, the same advice, and the virtual arm connects", async () => {
    const { context, page, port, problems } = await open({ info: CP2102 });
    const result = await install(page);
    assert.equal(result.error, "no-download-mode", result.text);
    assert.match(result.text, /Hold its BOOT button, press and release RESET/);
    const { signals, opens, closes } = await port.state();
    assert.deepEqual(
      lineStates(signals),
      repeat(CLASSIC_TRY, ESPTOOL_CONNECT_ATTEMPTS),
      `esptool-js's classic reset, ${ESPTOOL_CONNECT_ATTEMPTS} times: ${JSON.stringify(signals)}`,
    );
    assert.equal(signals.length, CLASSIC_CALLS * ESPTOOL_CONNECT_ATTEMPTS);
    assert.deepEqual([opens, closes], [1, 1], "opened once and closed again");
    await connectVirtualArm(page);
    assert.equal(await page.isDisabled("#install-button"), false, "Install is offered again");
    assert.deepEqual(problems, []);
    await context.close();
  });
});
