// The page's firmware installer: esptool-js (npm, pinned in app/js/package.json, vendored into
// dist/vendor/esptool-js/ by `cargo xtask dist`) writing the image's parts to an ESP32-C3 over a
// Web Serial port. Reached from Rust through wasm-bindgen (app/src/link/install.rs), which
// fetches the parts, computes their MD5s and turns a rejection into words for a person.
//
// esptool-js is imported only here, and only when installFirmware runs (the Install click): the
// page's first load never fetches it. Its URL is relative to the document, as every URL of dist/
// is, so the page works from any sub-path.

const FLASHER = "vendor/esptool-js/bundle.js";
/** The only chip this page has an image for (esptool-js's CHIP_NAME). */
const CHIP = "ESP32-C3";
/**
 * The block size the ROM loader is given. esptool-js 0.7.0 keeps its stub's 16 KiB for the ROM
 * as well, which the C3's ROM refuses ("Failed to enter compressed flash mode failed with status
 * 1,5"); 1 KiB is what Python esptool gives a ROM.
 */
const ROM_BLOCK = 0x400;
/**
 * How long the ROM loader may take to write a block, per MB of uncompressed data (ms), given
 * to esptool-js as its ERASE_WRITE_TIMEOUT_PER_MB (0.7.0's own: 40 000, with a 3 s floor per
 * block). The ROM acks a block only once it is in flash; a 1 KiB block of compressed image holds
 * a few KiB, so 4 000 000 ms/MB gives it 8–16 s before the write counts as stalled. With the
 * floor alone, the emulated chip missed it once ("Serial data stream stopped") in a CI run on a
 * 2-core machine that was compiling at the same time; a board on a USB cable answers in
 * milliseconds either way.
 */
const ROM_WRITE_MS_PER_MB = 4_000_000;
/** How long a disconnect may take before the port is closed regardless (ms). */
const RELEASE_MS = 3000;

let flasher = null;

/** esptool-js, imported once (again after a failed import, so a retry can work). */
function loadFlasher() {
  flasher ??= import(new URL(FLASHER, document.baseURI).href).catch((e) => {
    flasher = null;
    throw e;
  });
  return flasher;
}

/** An Error for Rust: the stage reached, the part, the chip, and what esptool-js said. */
function failure(stage, cause, extra = {}) {
  const message = typeof cause?.message === "string" ? cause.message : String(cause);
  const error = new Error(message, { cause });
  error.name = typeof cause?.name === "string" ? cause.name : "Error";
  return Object.assign(error, { stage }, extra);
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** esptool's log, line by line (its `write` continues a line, `writeLine` ends one). */
function terminal(log) {
  let line = "";
  return {
    clean() {},
    write(text) {
      line += text;
    },
    writeLine(text) {
      const whole = (line + text).trim();
      line = "";
      if (whole) log(whole);
    },
  };
}

/**
 * The C3 ROM answers SPI_FLASH_MD5 with the digest as 32 ASCII hex digits (Python esptool's
 * flash_md5sum reads it as text); esptool-js 0.7.0 hex-encodes those 32 bytes again. Undo that,
 * so the ROM's digest is compared as the digest it is.
 */
function romDigest(hex) {
  const text = hex.match(/../g)?.map((h) => String.fromCharCode(parseInt(h, 16))).join("") ?? "";
  return /^[0-9a-f]{32}$/i.test(text) ? text.toLowerCase() : hex;
}

/**
 * Python esptool's hard reset: EN low (RTS asserted, DTR released so IO9/IO0 stay high), then
 * released after 100 ms, so the chip boots from flash. esptool-js 0.7.0's `after("hard_reset")`
 * only does the second half, which resets nothing unless RTS was already asserted.
 */
async function hardReset(transport, loader) {
  await transport.setDTR(false);
  await transport.setRTS(true);
  await loader.after("hard_reset", false);
}

/** Disconnects and closes the port, whatever state esptool-js left it in. */
async function release(transport, port) {
  const done = transport.disconnect().then(
    () => true,
    () => false,
  );
  if (!(await Promise.race([done, sleep(RELEASE_MS).then(() => false)]))) {
    try {
      await port.close();
    } catch {
      // Already closed, or gone with its cable.
    }
  }
}

/**
 * Installs `parts` ([{ name, address, data: Uint8Array }], flash order) on the ESP32-C3 at
 * `port` (a SerialPort, closed). `options`: { baudRate, romLoader } (romLoader: the chip's ROM
 * alone, no flasher stub). `hooks`: { md5(Uint8Array) → lowercase hex, progress(part, sent,
 * total), log(line) }.
 *
 * Resolves with { chip } once every part is written and verified and the board was reset into
 * it. Rejects with an Error whose `stage` says how far it got — "load" (esptool-js did not
 * load), "open" (the port), "connect" (no answer from the ROM: not in download mode), "chip"
 * (not an ESP32-C3; `chip` names it), "write" or "verify" (`part` is the index), "reset" — and
 * whose name and message are esptool-js's or the browser's. The port is closed either way.
 */
export async function installFirmware(port, parts, options, hooks) {
  let esptool;
  try {
    esptool = await loadFlasher();
  } catch (e) {
    throw failure("load", e);
  }
  const { ESPError, ESPLoader, Transport } = esptool;

  class PageTransport extends Transport {
    /** Opening the port is its own stage: a busy port is not a board out of download mode. */
    async connect(baud, serialOptions) {
      try {
        await super.connect(baud, serialOptions);
      } catch (e) {
        throw failure("open", e);
      }
    }
  }

  const transport = new PageTransport(port, false);
  const loader = new ESPLoader({
    transport,
    baudrate: options.baudRate,
    romBaudrate: options.baudRate,
    terminal: terminal(hooks.log),
  });
  let stage = "connect";
  let part;
  let chip;
  // Chrome fires `disconnect` on a port whose USB device went away; esptool-js then only sees
  // reads that time out, so this is what says the cable was pulled.
  let unplugged = false;
  const onDisconnect = () => {
    unplugged = true;
  };
  port.addEventListener?.("disconnect", onDisconnect);
  try {
    // "default_reset": esptool-js picks the USB-Serial-JTAG sequence for an Espressif
    // 303a:1001 port and the classic DTR/RTS one (EN and IO0 through a bridge) otherwise.
    await loader.detectChip("default_reset");
    chip = loader.chip?.CHIP_NAME ?? "unknown chip";
    if (chip !== CHIP) {
      stage = "chip";
      // Back to its own firmware, untouched.
      await hardReset(transport, loader).catch(() => {});
      throw failure("chip", new Error(`the board is an ${chip}, not an ${CHIP}`), { chip });
    }
    if (options.romLoader) {
      // What Python esptool does with --no-stub: attach the SPI flash, ROM-sized blocks, and
      // read the ROM's MD5 as text.
      await loader.flashSpiAttach(0);
      loader.FLASH_WRITE_SIZE = ROM_BLOCK;
      loader.ERASE_WRITE_TIMEOUT_PER_MB = ROM_WRITE_MS_PER_MB;
      const flashMd5sum = loader.flashMd5sum.bind(loader);
      loader.flashMd5sum = async (address, size) => romDigest(await flashMd5sum(address, size));
    } else {
      await loader.runStub();
    }
    stage = "write";
    let index = -1;
    await loader.writeFlash({
      fileArray: parts.map((p) => ({ data: p.data, address: p.address })),
      flashMode: "keep",
      flashFreq: "keep",
      flashSize: "keep",
      eraseAll: false,
      compress: true,
      // Called once per part, before its erase: the part being written.
      calculateMD5Hash: (image) => {
        index += 1;
        part = index;
        stage = "write";
        return hooks.md5(image);
      },
      reportProgress: (i, sent, total) => {
        hooks.progress(i, sent, total);
        // Every block sent: what follows is the chip's MD5 of the part.
        if (sent >= total) stage = "verify";
      },
    });
    stage = "reset";
    await hardReset(transport, loader);
  } catch (e) {
    await release(transport, port);
    if (typeof e?.stage === "string") throw e;
    const cause = unplugged
      ? new DOMException("the serial port disconnected: the cable was pulled or the board lost power", "NetworkError")
      : e;
    const error = failure(stage, cause, { part, chip });
    // The bundle's class names are minified ("A"); say what it is.
    if (cause instanceof ESPError) error.name = "ESPError";
    throw error;
  } finally {
    port.removeEventListener?.("disconnect", onDisconnect);
  }
  await release(transport, port);
  return { chip };
}
