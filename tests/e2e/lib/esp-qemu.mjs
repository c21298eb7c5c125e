// The ESP32-C3 emulator for the install specs: Espressif's QEMU machine `esp32c3` on a flash
// file, its UART0 on a TCP socket; in the ROM's download mode (the boot strap a held BOOT button
// gives) or booting the flash, as tests/serial/chip.py does.
//
// xtask finds the emulator (xtask/src/chip.rs) and passes it in REACHLAB_ESP_QEMU (and its ROM
// folder in REACHLAB_ESP_QEMU_BIOS when QEMU would not find it by itself).

import { spawn } from "node:child_process";
import net from "node:net";

import { requireEnv } from "./browser.mjs";

/** The flash every C3 module this project targets has (xtask/src/firmware.rs). */
export const FLASH_BYTES = 4 * 1024 * 1024;
/** GPIO strapping for the ROM's download mode (GPIO9 low, GPIO8 high). */
const DOWNLOAD_STRAP = "0x02";
/** How long the emulated chip may take to boot to its banner (a bound on waiting). */
const BOOT_TIMEOUT_MS = 60_000;

/** A free TCP port on 127.0.0.1. */
function freePort() {
  return new Promise((resolve, reject) => {
    const server = net.createServer();
    server.once("error", reject);
    server.listen(0, "127.0.0.1", () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

/** Connects to 127.0.0.1:`port`, retrying while QEMU is still starting (bounded). */
async function connectWhenUp(port, proc, stderr) {
  const until = Date.now() + 10_000;
  for (;;) {
    try {
      return await new Promise((resolve, reject) => {
        const s = net.connect(port, "127.0.0.1");
        s.once("connect", () => resolve(s));
        s.once("error", reject);
      });
    } catch (e) {
      if (proc.exitCode !== null || Date.now() > until) {
        throw new Error(`the emulator did not open its serial port ${port}: ${e.message}; it said: ${stderr()}`);
      }
      await new Promise((r) => setTimeout(r, 50));
    }
  }
}

/**
 * Starts the emulated chip on `flash` (a 4 MiB file QEMU writes through to). `download`: strapped
 * into the ROM's download mode, the UART served without waiting (the page connects when it
 * will); otherwise booting the flash, the emulator waiting for `connect()` so nothing it says at
 * power-up is missed. Returns { port, connect, stop }.
 */
export async function startChip({ flash, download }) {
  const port = await freePort();
  const args = ["-machine", "esp32c3", "-display", "none", "-monitor", "none"];
  const bios = process.env.REACHLAB_ESP_QEMU_BIOS;
  if (bios) args.unshift("-L", bios);
  args.push("-drive", `file=${flash},if=mtd,format=raw`);
  if (download) args.push("-global", `driver=esp32c3.gpio,property=strap_mode,value=${DOWNLOAD_STRAP}`);
  args.push("-serial", `tcp:127.0.0.1:${port},server=on,wait=${download ? "off" : "on"}`);
  const proc = spawn(requireEnv("REACHLAB_ESP_QEMU"), args, { stdio: ["ignore", "ignore", "pipe"] });
  let err = "";
  proc.stderr.on("data", (d) => (err += d));
  const exited = new Promise((resolve) => proc.once("exit", resolve));
  return {
    port,
    /** A socket on the chip's UART0. */
    connect: () => connectWhenUp(port, proc, () => err),
    /** Stops the emulator; resolves once it has exited (the flash file is then complete). */
    stop: async () => {
      if (proc.exitCode === null) proc.kill("SIGTERM");
      await exited;
    },
  };
}

/**
 * Boots `flash` normally and returns { banner, about }: the firmware's power-up line and its
 * answer to M115 (the line naming FIRMWARE_NAME, BUILD, …). With `keepRunning` the emulator is
 * left running, its UART free for the next client, and returned as `chip` (stop it yourself).
 */
export async function bootAndAskM115(flash, { keepRunning = false } = {}) {
  const chip = await startChip({ flash, download: false });
  const socket = await chip.connect();
  let answered = false;
  try {
    return await new Promise((resolve, reject) => {
      let text = "";
      let banner = null;
      const timer = setTimeout(
        () => reject(new Error(`the chip did not boot and answer M115 within ${BOOT_TIMEOUT_MS} ms; it said ${JSON.stringify(text.slice(-600))}`)),
        BOOT_TIMEOUT_MS,
      );
      socket.on("data", (d) => {
        text += d.toString("latin1");
        // Complete lines only: a line can arrive in pieces, and its first piece alone (say
        // "reachlab firmware 0.1.0" without the rest of the banner) must not be taken for it.
        const lines = text.split(/\r?\n/).slice(0, -1);
        if (banner === null) {
          banner = lines.find((l) => l.startsWith("reachlab firmware ")) ?? null;
          if (banner !== null) socket.write("M115\n");
        }
        const about = lines.find((l) => l.startsWith("FIRMWARE_NAME:"));
        if (banner !== null && about && lines.includes("ok")) {
          clearTimeout(timer);
          answered = true;
          resolve({ banner, about, chip: keepRunning ? chip : null });
        }
      });
    });
  } finally {
    socket.destroy();
    if (!(keepRunning && answered)) await chip.stop();
  }
}
