// The one stand-in Web Serial port of the browser specs, and node's end of it.
//
// `standInPort` runs in the page before its scripts (page.addInitScript): a `navigator.serial`
// whose port answers getInfo() with the USB ids it is given and records every setSignals call
// (only the keys passed: esptool-js sets DTR and RTS one at a time). Its bytes go to node
// through exposed functions, where `bridgePort` hands them to a device: `silentBoard()` (a board
// that never answers, as one out of download mode), `tcpBoard(port)` (the emulator's UART0 on
// a TCP socket) or `ptyBoard(path)` (firmware-sim's pseudo-terminal, `lib/bridge.mjs`). The page
// can set `window.__bridge.corrupt` to damage what it sends on the way to the device. Pulling the cable (`unplug`) errors both streams, drops them (port.readable and
// port.writable read null, as Chrome's do once a device is lost) and fires `disconnect`; plugging
// it back (`replug`) offers a new port object, as a re-enumerated USB device is.

import net from "node:net";

/**
 * Page side. `info`: what getInfo() says, e.g. { usbVendorId: 0x303a, usbProductId: 0x1001 };
 * `requestError` / `openError`: the DOMException name requestPort() / open() fail with (no port
 * chosen, a busy port, …), when given.
 */
export function standInPort({ info = {}, requestError = null, openError = null } = {}) {
  const bridge = { signals: [], opens: 0, closes: 0, txBytes: 0, rxBytes: 0, port: null, corrupt: false };
  window.__bridge = bridge;
  class StandInPort extends EventTarget {
    constructor() {
      super();
      this.readable = null;
      this.writable = null;
      this.lost = false;
      this.source = null;
      this.sink = null;
    }
    getInfo() {
      return { ...info };
    }
    async open({ baudRate }) {
      if (this.readable) throw new DOMException("The port is already open.", "InvalidStateError");
      if (this.lost || openError) throw new DOMException("Failed to open serial port.", openError ?? "NetworkError");
      await window.__standInOpen(baudRate);
      bridge.opens++;
      const port = this;
      this.readable = new ReadableStream({
        start(c) {
          port.source = c;
        },
        cancel() {
          port.source = null;
        },
      });
      this.writable = new WritableStream({
        start(c) {
          port.sink = c;
        },
        async write(chunk) {
          if (port.lost) throw new DOMException("The device has been lost.", "NetworkError");
          let bytes = Array.from(chunk);
          bridge.txBytes += bytes.length;
          if (bridge.corrupt) bytes = bytes.map((b, i) => (b !== 0 && i % 5 === 2 ? b ^ 0x10 : b));
          await window.__standInWrite(bytes);
        },
      });
    }
    async setSignals(signals) {
      if (!this.readable) throw new DOMException("The port is not open.", "InvalidStateError");
      const call = {};
      for (const key of ["dataTerminalReady", "requestToSend", "break"]) {
        if (signals[key] !== undefined) call[key] = signals[key];
      }
      bridge.signals.push(call);
    }
    async close() {
      if (this.lost) return;
      if (!this.readable) throw new DOMException("The port is already closed.", "InvalidStateError");
      if (this.readable.locked || this.writable.locked) {
        throw new DOMException("Cannot close a port whose streams are locked.", "InvalidStateError");
      }
      this.readable = null;
      this.writable = null;
      this.source = null;
      bridge.closes++;
      await window.__standInClose();
    }
    push(bytes) {
      bridge.rxBytes += bytes.length;
      try {
        this.source?.enqueue(new Uint8Array(bytes));
      } catch {
        // The page cancelled its reader.
      }
    }
    unplug() {
      this.lost = true;
      const lost = () => new DOMException("The device has been lost.", "NetworkError");
      try {
        this.source?.error(lost());
      } catch {}
      try {
        this.sink?.error(lost());
      } catch {}
      this.readable = null;
      this.writable = null;
      this.source = null;
      this.dispatchEvent(new Event("disconnect"));
      serial.dispatchEvent(new Event("disconnect"));
    }
  }
  const serial = new EventTarget();
  bridge.port = new StandInPort();
  serial.requestPort = async () => {
    if (requestError) throw new DOMException(`requestPort: ${requestError}`, requestError);
    return bridge.port;
  };
  serial.getPorts = async () => [bridge.port];
  Object.defineProperty(Navigator.prototype, "serial", { configurable: true, get: () => serial });
  window.__standInPush = (bytes) => bridge.port.push(bytes);
  window.__standInUnplug = () => bridge.port.unplug();
  window.__standInReplug = () => {
    bridge.port = new StandInPort();
  };
}

/** A board that never says a word (not in download mode, or no board at all). */
export function silentBoard() {
  return { open: async () => {}, write: async () => {}, close: () => {} };
}

/** A board on a TCP socket (QEMU's `-serial tcp:…`): bytes both ways. */
export function tcpBoard(port) {
  let socket = null;
  return {
    open: (push) =>
      new Promise((resolve, reject) => {
        socket = net.connect(port, "127.0.0.1");
        socket.once("connect", resolve);
        socket.once("error", reject);
        socket.on("data", (d) => push(d));
      }),
    write: (bytes) => new Promise((resolve) => (socket ? socket.write(Buffer.from(bytes), resolve) : resolve())),
    close: () => {
      socket?.destroy();
      socket = null;
    },
  };
}

/**
 * Bridges `page`'s stand-in port to `board` (call before page.goto; it adds the page side, with
 * `options` for standInPort).
 * Returns { setBoard, unplug, replug, state }: `setBoard` swaps the device behind the next open,
 * `unplug` pulls the cable (node's end closes too), `replug` offers a fresh port, `state` reads
 * the page's record ({ signals, opens, closes, txBytes, rxBytes }).
 */
export async function bridgePort(page, info, board, options = {}) {
  let current = board;
  let pending = [];
  let pushing = false;
  // Node → page, strictly in order: whatever arrived while the last push was under way goes in
  // the next one, so a slow page round trip never builds a backlog.
  const pump = () => {
    if (pushing || pending.length === 0) return;
    pushing = true;
    const bytes = pending;
    pending = [];
    page
      .evaluate((b) => window.__standInPush(b), bytes)
      .catch(() => {})
      .finally(() => {
        pushing = false;
        pump();
      });
  };
  await page.exposeFunction("__standInOpen", async () => {
    pending = [];
    await current.open((data) => {
      pending.push(...data);
      pump();
    });
  });
  await page.exposeFunction("__standInWrite", async (bytes) => {
    await current.write(bytes);
  });
  await page.exposeFunction("__standInClose", async () => {
    current.close();
  });
  await page.addInitScript(standInPort, { ...options, info });
  return {
    setBoard: (b) => {
      current = b;
    },
    unplug: async () => {
      current.close();
      pending = [];
      await page.evaluate(() => window.__standInUnplug());
    },
    replug: () => page.evaluate(() => window.__standInReplug()),
    state: () =>
      page.evaluate(() => {
        const { signals, opens, closes, txBytes, rxBytes } = window.__bridge;
        return { signals, opens, closes, txBytes, rxBytes };
      }),
  };
}

/**
 * The DTR and RTS line states a list of setSignals calls goes through, as "D0R1" (DTR released,
 * RTS asserted) and so on, each change once; calls before both lines are known are skipped.
 */
export function lineStates(calls) {
  let dtr;
  let rts;
  const states = [];
  for (const call of calls) {
    if ("dataTerminalReady" in call) dtr = call.dataTerminalReady;
    if ("requestToSend" in call) rts = call.requestToSend;
    if (dtr === undefined || rts === undefined) continue;
    const state = `D${dtr ? 1 : 0}R${rts ? 1 : 0}`;
    if (states.at(-1) !== state) states.push(state);
  }
  return states;
}
