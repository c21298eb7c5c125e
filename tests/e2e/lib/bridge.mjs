// Web Serial bridged to firmware-sim: the simulator on a pseudo-terminal, the stand-in
// `navigator.serial` of `serial-bridge.mjs` in the page, and node moving the bytes between them.

import { spawn } from "node:child_process";
import { constants, openSync } from "node:fs";
import tty from "node:tty";

import { requireEnv } from "./browser.mjs";
import { bridgePort } from "./serial-bridge.mjs";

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

/** A board that is firmware-sim's pseudo-terminal at `path`, for `bridgePort`. */
export function ptyBoard(path) {
  let pty = null;
  return {
    open: async (push) => {
      pty = openPty(path);
      pty.stream.on("data", (d) => push(d));
    },
    write: async (bytes) => {
      await pty?.write(bytes);
    },
    close: () => {
      pty?.close();
      pty = null;
    },
  };
}

/** A page (opened by `open({ init })`, which resolves `{ context, page, problems }`) whose
 * stand-in port (`lib/serial-bridge.mjs`) is bridged to `sim`. */
export async function openBridged(open, sim) {
  const board = ptyBoard(sim.path);
  let port;
  const { context, page, problems, requests } = await open({
    init: async (p) => {
      port = await bridgePort(p, {}, board);
    },
  });
  await page.selectOption("#link-device", "serial");
  return {
    page,
    problems,
    /** The page's requests, where `open` records them. */
    requests,
    /** Closes the page and node's end of the pty, whatever the page managed to close itself. */
    close: async () => {
      await context.close();
      board.close();
    },
    /** Pulls the cable: the page's streams error and node stops talking to the pty. */
    unplug: () => port.unplug(),
  };
}
