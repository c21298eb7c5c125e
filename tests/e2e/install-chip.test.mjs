// Install firmware against the ESP32-C3's own ROM, in the emulator: the page's Install button,
// esptool-js and the chip's ROM loader, over a stand-in Web Serial port bridged to the emulated
// UART0 (tests/e2e/lib/serial-bridge.mjs, lib/esp-qemu.mjs).
//
// The flash starts blank (0xFF) but for the nvs partition (0x9000..0xEFFF), filled with a known
// pattern standing for an arm's stored configuration. First the cable is pulled part-way through
// the app: the page must say the board needs flashing again, with nvs untouched. Then a second
// install on the same flash must leave `dist/firmware/`'s parts at their offsets byte for byte and
// nvs still untouched, and the flash, booted, must run the firmware with the build id
// `dist/firmware/manifest.json` records.
//
// The ROM loader option is ticked: with esptool-js's flasher stub (the page's default, as for
// esptool) the emulated chip stops answering part-way through the app, reproducibly, while its
// ROM writes and verifies every part (app/src/link/install.rs).
//
// Needs REACHLAB_ESP_QEMU (xtask's e2e step sets it, or reports this spec as not run).

import assert from "node:assert/strict";
import { mkdtempSync, readFileSync, rmSync, writeFileSync, copyFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl, requireEnv } from "./lib/browser.mjs";
import { bootAndAskM115, FLASH_BYTES, startChip } from "./lib/esp-qemu.mjs";
import { bridgePort, silentBoard, tcpBoard } from "./lib/serial-bridge.mjs";

/** The nvs partition of the image's partition table (xtask/src/firmware.rs checks parts keep off it). */
const NVS = { start: 0x9000, end: 0xf000 };
/** A bound on waiting for one install in the emulator (one takes 20 to 40 s here). */
const INSTALL_MS = 300_000;
/** Where the first install's cable is pulled: this share of the whole image, inside the app. */
const PULL_AT = 0.4;
const USB_JTAG = { usbVendorId: 0x303a, usbProductId: 0x1001 };

const nvsByte = (address) => (address * 7 + 0x5a) & 0xff;

let browser;
let dir;
let flash;
let manifest;
let parts;

before(async () => {
  requireEnv("REACHLAB_ESP_QEMU");
  browser = await launch();
  // The image as the page serves it.
  manifest = await (await fetch(new URL("firmware/manifest.json", pageUrl()))).json();
  const build = manifest.builds.find((b) => b.chipFamily === "ESP32-C3");
  parts = await Promise.all(
    build.parts.map(async (p) => ({
      ...p,
      data: Buffer.from(await (await fetch(new URL(`firmware/${p.path}`, pageUrl()))).arrayBuffer()),
    })),
  );
  dir = mkdtempSync(join(tmpdir(), "reachlab-install-"));
  flash = join(dir, "flash.bin");
  const image = Buffer.alloc(FLASH_BYTES, 0xff);
  for (let a = NVS.start; a < NVS.end; a++) image[a] = nvsByte(a);
  writeFileSync(flash, image);
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

const text = (page, sel) => page.evaluate((s) => document.querySelector(s)?.textContent.trim(), sel);

/** Where nvs differs from the pattern, or null. */
function nvsChange(image) {
  for (let a = NVS.start; a < NVS.end; a++) {
    if (image[a] !== nvsByte(a)) return `0x${a.toString(16)} holds 0x${image[a].toString(16)}`;
  }
  return null;
}

/** Whether `image` holds `part` at its offset. */
const holds = (image, part) => image.subarray(part.offset, part.offset + part.data.length).equals(part.data);

/** Waits (bounded) until the page reports how the install ended. */
async function outcome(page) {
  await page.waitForSelector('#install-result:is([data-outcome="ok"], [data-outcome="error"])', {
    timeout: INSTALL_MS,
  });
  return {
    outcome: await page.getAttribute("#install-result", "data-outcome"),
    error: await page.getAttribute("#install-result", "data-error"),
    text: await text(page, "#install-result"),
  };
}

describe("Install firmware: the emulated ESP32-C3's ROM", () => {
  let context;
  let page;
  let port;
  let problems;

  before(async () => {
    context = await browser.newContext({ viewport: { width: 1200, height: 1400 } });
    page = await context.newPage();
    problems = [];
    page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
    page.on("console", (m) => {
      if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
    });
    port = await bridgePort(page, USB_JTAG, silentBoard());
    await page.goto(pageUrl(), { waitUntil: "load" });
    await page.waitForSelector("#install-button", { timeout: 15_000 });
    await page.check("#install-rom");
  });

  after(async () => {
    await context?.close();
  });

  it("the cable pulled part-way through the app: the page says flash again, and nvs is untouched", async (t) => {
    const chip = await startChip({ flash, download: true });
    try {
      port.setBoard(tcpBoard(chip.port));
      await page.click("#install-button");
      // Until the write is far enough into the app, or the install has ended before it (then
      // the assertion says how, rather than waiting out the bound).
      await page.waitForFunction(
        (at) => {
          const bar = document.querySelector("#install-progress");
          const ended = document.querySelector('#install-result:is([data-outcome="ok"], [data-outcome="error"])');
          return ended || (bar?.dataset.part === "reachlab.bin" && Number(bar.value) >= at);
        },
        PULL_AT,
        { timeout: INSTALL_MS, polling: 20 },
      );
      const early = await page.getAttribute("#install-result", "data-outcome");
      assert.equal(early, "running", `the install ended before the cable was pulled: ${await text(page, "#install-result")}`);
      const pulledAt = await page.getAttribute("#install-progress", "value");
      await port.unplug();
      const result = await outcome(page);
      t.diagnostic(`pulled at ${(Number(pulledAt) * 100).toFixed(0)} % of the image: ${result.text}`);
      assert.equal(result.outcome, "error");
      assert.equal(result.error, "interrupted", result.text);
      assert.match(result.text, /^The write stopped in reachlab\.bin \(/);
      assert.match(result.text, /The board needs flashing again/);
      assert.match(result.text, /stored configuration was not touched/);
    } finally {
      await chip.stop();
    }
    const image = readFileSync(flash);
    assert.equal(nvsChange(image), null, "nvs holds its pattern");
    const [bootloader, table, app] = parts;
    assert.ok(holds(image, bootloader) && holds(image, table), "the parts before the app were written whole");
    assert.ok(!holds(image, app), "the app was cut short");
    assert.deepEqual(problems, []);
  });

  it("installing again writes every part byte for byte, keeps nvs, and the chip boots the build the manifest names", async (t) => {
    const chip = await startChip({ flash, download: true });
    let seconds;
    let result;
    try {
      // The board plugged back in: a new port, bridged to the chip powered up again.
      port.setBoard(tcpBoard(chip.port));
      await port.replug();
      const t0 = Date.now();
      await page.click("#install-button");
      result = await outcome(page);
      seconds = (Date.now() - t0) / 1000;
    } finally {
      await chip.stop();
    }
    assert.equal(result.outcome, "ok", result.text);
    assert.equal(
      result.text,
      `Installed reachlab firmware ${manifest.version} (build ${manifest.build}) on the ESP32-C3: ${parts.length} parts written, each verified by the chip's MD5; the stored configuration kept. Connect to see its hello.`,
    );
    assert.equal(await page.getAttribute("#install-progress", "value"), "1");
    t.diagnostic(`ROM install through the page: ${seconds.toFixed(1)} s for ${parts.map((p) => p.data.length).join(" + ")} bytes`);

    const image = readFileSync(flash);
    for (const p of parts) {
      assert.ok(holds(image, p), `${p.path} at 0x${p.offset.toString(16)}, byte for byte`);
    }
    assert.equal(nvsChange(image), null, "nvs holds its pattern");

    // A copy boots the way a board does after the flasher's reset (not strapped into the ROM).
    const boot = join(dir, "boot.bin");
    copyFileSync(flash, boot);
    const { banner, about, chip: booted } = await bootAndAskM115(boot, { keepRunning: true });
    try {
      t.diagnostic(`booted: ${banner} / ${about}`);
      assert.match(banner, /^reachlab firmware \d+\.\d+\.\d+ protocol \d+ on esp32c3:/);
      assert.ok(about.includes(` BUILD:${manifest.build} `), `M115 names build ${manifest.build}: ${about}`);
      // And the page's Connect, over the same stand-in port now bridged to the booted chip: its
      // hello names the installed build and the page's protocol.
      port.setBoard(tcpBoard(booted.port));
      await page.selectOption("#link-device", "serial");
      await page.click("#link-connect");
      await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 15_000 });
      const hello = (await page.textContent("#link-hello")).trim();
      t.diagnostic(`the page's hello: ${hello}`);
      assert.ok(hello.includes(`(build ${manifest.build}) on ESP32-C3, protocol 3,`), hello);
      await page.click("#link-disconnect");
      await page.waitForSelector('#link-phase[data-phase="off"]');
    } finally {
      await booted.stop();
    }
    assert.deepEqual(problems, []);
  });
});
