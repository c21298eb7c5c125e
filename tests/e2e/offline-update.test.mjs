// A new build replaces the offline cache as a whole. The shipped build is copied, file by file
// as its service worker lists them, into a folder served here; a tab opens it (the first build's
// worker and cache). The folder then becomes the next build: its worker's VERSION and one file
// change, as `cargo xtask dist` changes them. The next worker installs beside the running page
// and waits: that page still gets the first build's files, never a mix. Once no tab runs the
// first build, a new visit is served by the next worker, whose cache is then the only one and
// holds the changed file.

import assert from "node:assert/strict";
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { createServer } from "node:http";
import { tmpdir } from "node:os";
import { dirname, extname, join, normalize } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl } from "./lib/browser.mjs";

const TYPES = {
  ".html": "text/html",
  ".js": "text/javascript",
  ".wasm": "application/wasm",
  ".css": "text/css",
  ".json": "application/json",
  ".webmanifest": "application/manifest+json",
  ".svg": "image/svg+xml",
  ".bin": "application/octet-stream",
};

let browser;
let dir;
let server;
let origin;

before(async () => {
  browser = await launch();
  dir = mkdtempSync(join(tmpdir(), "reachlab-builds-"));
  // The shipped build, as its worker lists it.
  const base = pageUrl();
  const sw = await (await fetch(new URL("sw.js", base))).text();
  const files = JSON.parse(sw.match(/const FILES = (\[.*?\]);/)[1]).filter((f) => f !== "./");
  for (const f of ["sw.js", ...files]) {
    const body = Buffer.from(await (await fetch(new URL(f, base))).arrayBuffer());
    const path = join(dir, normalize(f));
    mkdirSync(dirname(path), { recursive: true });
    writeFileSync(path, body);
  }
  server = createServer((req, res) => {
    let path = decodeURIComponent(new URL(req.url, "http://x").pathname);
    if (path.endsWith("/")) path += "index.html";
    const file = join(dir, normalize(path));
    if (!file.startsWith(dir)) return res.writeHead(403).end();
    try {
      const body = readFileSync(file);
      res.writeHead(200, { "content-type": TYPES[extname(file)] ?? "application/octet-stream", "cache-control": "no-cache" });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  await new Promise((r) => server.listen(0, "127.0.0.1", r));
  origin = `http://127.0.0.1:${server.address().port}/`;
});

after(async () => {
  await browser?.close();
  server?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

const MARK = "/* the next build */";

describe("a new build of the page", () => {
  it("replaces the offline cache as a whole, and a running page keeps its own build's files", async () => {
    const context = await browser.newContext();
    const problems = [];
    const watch = (p) => p.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
    const first = await context.newPage();
    watch(first);
    await first.goto(origin, { waitUntil: "load" });
    await first.waitForFunction(() => navigator.serviceWorker?.controller, null, { timeout: 30_000 });
    const sw = readFileSync(join(dir, "sw.js"), "utf8");
    const v1 = sw.match(/const VERSION = "([^"]+)"/)[1];
    assert.deepEqual(await first.evaluate(() => caches.keys()), [v1]);

    // The next build: another version, and one file changed.
    const v2 = `${v1}-next`;
    writeFileSync(join(dir, "sw.js"), sw.replace(`const VERSION = "${v1}"`, `const VERSION = "${v2}"`));
    const css = readFileSync(join(dir, "assets/style.css"), "utf8");
    writeFileSync(join(dir, "assets/style.css"), `${css}\n${MARK}\n`);

    // It installs beside the running page and waits; the page still gets its own build's files.
    await first.evaluate(async () => (await navigator.serviceWorker.getRegistration()).update());
    await first.waitForFunction(async () => Boolean((await navigator.serviceWorker.getRegistration())?.waiting), null, {
      timeout: 30_000,
      polling: 200,
    });
    assert.deepEqual((await first.evaluate(() => caches.keys())).sort(), [v1, v2].sort());
    const seen = await first.evaluate(async () => (await fetch("./assets/style.css")).text());
    assert.ok(!seen.includes("the next build"), "the running page was handed a file of the next build");

    // No tab on the first build any more: the next worker activates (asked of the workers
    // themselves), and the next visit is the next build, from its own cache only.
    await first.close();
    const activated = async () => {
      for (const w of context.serviceWorkers()) {
        const [version, state] = await w.evaluate(() => [VERSION, self.serviceWorker?.state]).catch(() => []);
        if (version === v2 && state === "activated") return true;
      }
      return false;
    };
    for (let i = 0; i < 150 && !(await activated()); i++) {
      await new Promise((r) => setTimeout(r, 200));
    }
    assert.ok(await activated(), "the next build's worker activated once the first build's tab closed");
    const next = await context.newPage();
    watch(next);
    await next.goto(origin, { waitUntil: "load" });
    await next.waitForFunction(
      async (v2) => {
        const names = await caches.keys();
        return names.length === 1 && names[0] === v2 && navigator.serviceWorker.controller;
      },
      v2,
      { timeout: 30_000, polling: 200 },
    );
    // The tab that saw the swap may have started under the first build's worker (claimed since):
    // a load now is the next build's from its first request, and it loads offline too, wholly
    // from the next build's cache.
    await next.reload({ waitUntil: "load" });
    await next.waitForFunction(() => navigator.serviceWorker?.controller, null, { timeout: 30_000 });
    assert.deepEqual(await next.evaluate(() => caches.keys()), [v2], "the first build's cache is gone");
    const cached = await next.evaluate(async (v2) => {
      const cache = await caches.open(v2);
      const hit = await cache.match(new URL("assets/style.css", location.href).href);
      return hit ? hit.text() : null;
    }, v2);
    assert.ok(cached?.includes("the next build"), "the next build's cache holds its file");
    await context.setOffline(true);
    await next.reload({ waitUntil: "load" });
    const now = await next.evaluate(async () => (await fetch("./assets/style.css")).text());
    assert.ok(now.includes("the next build"), "offline, the page gets the next build's file");
    // And the page works on it: it solves its opening target.
    await next.waitForSelector("#status", { timeout: 15_000 });
    assert.deepEqual(problems, []);
    await context.close();
  });
});
