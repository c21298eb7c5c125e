// Launching Debian's Chromium for the specs, and reading what xtask hands them.
//
// There is no fallback browser and no skip: a spec that needs Chromium fails when it is missing.

import { existsSync, readFileSync } from "node:fs";
import { chromium } from "playwright-core";

/** Where Debian's chromium package installs the browser (`cargo xtask test` installs it). */
export const CHROMIUM = "/usr/bin/chromium";

/** Flags for headless Chromium in a root container without a GPU. */
export const CHROMIUM_ARGS = [
  "--no-sandbox",
  "--headless",
  "--disable-gpu-sandbox",
  // Software GL, so WebGL works without a GPU.
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
  // WebGPU on SwiftShader's Vulkan, for the renderer that comes later.
  "--enable-unsafe-webgpu",
  "--enable-features=Vulkan",
  "--use-vulkan=swiftshader",
  // Nothing but the page's own requests leaves the browser.
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--no-first-run",
  "--disable-quic",
  // English unless a spec asks for another locale (a context's `locale`): the machine's own
  // language must not change what the specs read.
  "--lang=en-US",
];

/**
 * Launches Chromium. Throws, naming the path and the fix, when the executable is missing.
 * @param {{ executablePath?: string }} [options]
 */
export async function launch({ executablePath = CHROMIUM } = {}) {
  if (!existsSync(executablePath)) {
    throw new Error(
      `Chromium not found at ${executablePath}: the browser tests need Debian's chromium ` +
        "(`apt-get install -y chromium`; `cargo xtask test` installs it when missing)",
    );
  }
  return chromium.launch({ executablePath, args: CHROMIUM_ARGS, headless: true, timeout: 60_000 });
}

/** An environment variable xtask sets; throws with the way to run the specs when it is missing. */
export function requireEnv(name) {
  const value = process.env[name];
  if (!value) {
    throw new Error(`${name} is not set: run the browser tests with \`cargo xtask test e2e\``);
  }
  return value;
}

/** The page's URL (dist/ served by xtask): the page as shipped, without test hooks. */
export const pageUrl = () => requireEnv("REACHLAB_URL");

/** The test-only page's URL (`cargo xtask dist --hooks`): the shipped page plus the JS hooks
 * (`renderReference`, `benchEnvelope`, `benchCartesian`); only specs that call a hook use it. */
export const hooksPageUrl = () => requireEnv("REACHLAB_HOOKS_URL");

/** The expected values ik-core computed on the host (xtask/src/fixture.rs). */
export function loadFixture() {
  const fixture = JSON.parse(readFileSync(requireEnv("REACHLAB_FIXTURE"), "utf8"));
  const byName = new Map(fixture.cases.map((c) => [c.name, c]));
  return (name) => {
    const found = byName.get(name);
    if (!found) throw new Error(`fixture has no case \`${name}\` (see xtask/src/fixture.rs)`);
    return found;
  };
}
