// The browser tests need Debian's Chromium and must fail, not skip, without it.

import assert from "node:assert/strict";
import { existsSync } from "node:fs";
import { it } from "node:test";

import { CHROMIUM, launch } from "./lib/browser.mjs";

it("throws, naming the path, when Chromium is missing", async () => {
  await assert.rejects(launch({ executablePath: "/nonexistent/chromium" }), (error) => {
    assert.match(error.message, /Chromium not found at \/nonexistent\/chromium/);
    assert.match(error.message, /apt-get install -y chromium/);
    return true;
  });
});

it("finds Debian's Chromium where the specs launch it", async () => {
  assert.ok(existsSync(CHROMIUM), `${CHROMIUM} is missing`);
  const browser = await launch();
  try {
    assert.match(browser.version(), /^\d+\./);
  } finally {
    await browser.close();
  }
});
