// Web Serial through a stand-in port bridged to firmware-sim: the simulator on a pseudo-terminal,
// a `navigator.serial` stand-in in the page, and node moving the bytes between them.

import { spawn } from "node:child_process";
import { constants, openSync } from "node:fs";
import tty from "node:tty";

import { requireEnv } from "./browser.mjs";

/** Runs firmware-sim (with `args` after `--no-banner`, e.g. `["--storage", file]`); resolves
 * with its pty path. It exits when its stdin closes. */
export async function startSim(args = []) {
  const child = spawn(requireEnv("FIRMWARE_SIM"), ["--no-banner", ...args], {
    stdio: ["pipe", "pipe", "inherit"],
  });
  const path = await new Promise((resolve, reject) => {
    let out = "";
    child.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/^PTY (\S+)\r?\n/);
      if (m) resolve(m[1]);
    });
    child.on("error", reject);
    child.on("exit", (code) => reject(new Error(`firmware-sim exited (${code}) before printing its PTY`)));
  });
  return {
    path,
    stop: () =>
      new Promise((resolve) => {
        child.on("exit", resolve);
        child.stdin.end();
      }),
  };
}

/** One client on the pty: raw bytes in and out. */
export function openPty(path) {
  const fd = openSync(path, constants.O_RDWR | constants.O_NOCTTY);
  const stream = new tty.ReadStream(fd);
  stream.setRawMode(true);
  const out = new tty.WriteStream(fd);
  return {
    stream,
    write: (bytes) => new Promise((r) => out.write(Buffer.from(bytes), r)),
    close: () => stream.destroy(),
  };
}

/** What runs in the page before its scripts: a `navigator.serial` with one port. */
export function standInSerial({ requestError = null, openError = null } = {}) {
  const bridge = { controller: null, corrupt: false, unplugged: false, rxBytes: 0, txBytes: 0, signals: [] };
  window.__bridge = bridge;
  class StandInPort extends EventTarget {
    constructor() {
      super();
      this.readable = null;
      this.writable = null;
    }
    async open({ baudRate }) {
      if (this.readable) throw new DOMException("The port is already open.", "InvalidStateError");
      if (bridge.unplugged || openError) throw new DOMException("Failed to open serial port.", openError ?? "NetworkError");
      await window.__simOpen(baudRate);
      this.readable = new ReadableStream({
        start(c) {
          bridge.controller = c;
        },
        cancel() {
          bridge.controller = null;
        },
      });
      this.writable = new WritableStream({
        async write(chunk) {
          if (bridge.unplugged) throw new DOMException("The device has been lost.", "NetworkError");
          let bytes = Array.from(chunk);
          bridge.txBytes += bytes.length;
          if (bridge.corrupt) bytes = bytes.map((b, i) => (b !== 0 && i % 5 === 2 ? b ^ 0x10 : b));
          await window.__simWrite(bytes);
        },
      });
    }
    async setSignals(signals) {
      if (!this.readable) throw new DOMException("The port is not open.", "InvalidStateError");
      bridge.signals.push({ ...signals });
    }
    async close() {
      this.readable = null;
      this.writable = null;
      bridge.controller = null;
      await window.__simClose();
    }
  }
  const port = new StandInPort();
  const serial = new EventTarget();
  serial.requestPort = async () => {
    if (requestError) throw new DOMException(`requestPort: ${requestError}`, requestError);
    return port;
  };
  serial.getPorts = async () => [port];
  Object.defineProperty(Navigator.prototype, "serial", { configurable: true, get: () => serial });
  window.__serialPush = (bytes) => {
    bridge.rxBytes += bytes.length;
    try {
      bridge.controller?.enqueue(new Uint8Array(bytes));
    } catch {
      // The page cancelled its reader.
    }
  };
  window.__serialUnplug = () => {
    bridge.unplugged = true;
    bridge.controller?.error(new DOMException("The device has been lost.", "NetworkError"));
    bridge.controller = null;
    port.dispatchEvent(new Event("disconnect"));
    serial.dispatchEvent(new Event("disconnect"));
  };
}

/** A page (opened by `open({ init })`, which resolves `{ context, page, problems }`) whose
 * stand-in port is bridged to `sim`. */
export async function openBridged(open, sim) {
  let pty = null;
  // Node → page, strictly in order: whatever arrived while the last push was under way goes in
  // the next one, so a slow page round trip never builds a backlog.
  let pending = [];
  let pushing = false;
  let pageRef;
  const pump = () => {
    if (pushing || pending.length === 0) return;
    pushing = true;
    const bytes = pending;
    pending = [];
    pageRef
      .evaluate((b) => window.__serialPush(b), bytes)
      .catch(() => {})
      .finally(() => {
        pushing = false;
        pump();
      });
  };
  const { context, page, problems } = await open({
    init: async (p) => {
      pageRef = p;
      await p.exposeFunction("__simOpen", async () => {
        pty = openPty(sim.path);
        pty.stream.on("data", (d) => {
          pending.push(...d);
          pump();
        });
      });
      await p.exposeFunction("__simWrite", async (bytes) => {
        await pty?.write(bytes);
      });
      await p.exposeFunction("__simClose", async () => {
        pty?.close();
        pty = null;
      });
      await p.addInitScript(standInSerial);
    },
  });
  await page.selectOption("#link-device", "serial");
  return {
    page,
    problems,
    /** Closes the page and node's end of the pty, whatever the page managed to close itself. */
    close: async () => {
      await context.close();
      pty?.close();
      pty = null;
    },
    /** Drops the bridge (the cable): the page's streams error and node stops talking to the pty. */
    unplug: async () => {
      pty?.close();
      pty = null;
      await page.evaluate(() => window.__serialUnplug());
    },
  };
}
