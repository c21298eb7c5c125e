// The page in the reader's language: English, Bahasa Indonesia and Spanish from the message
// catalogs (assets/locales/), chosen by the browser's locale or the picker, numbers written in the
// locale's style and read in either; the lessons in the language too; a catalog that cannot be
// loaded leaves an English page that says so and still works.

import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl } from "./lib/browser.mjs";
import { settle } from "./lib/page.mjs";

const catalog = (code) =>
  JSON.parse(readFileSync(new URL(`../../assets/locales/${code}.json`, import.meta.url), "utf8"));
const CATALOGS = { en: catalog("en"), id: catalog("id"), es: catalog("es") };

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

/** A page in a fresh context whose browser language is `locale`. */
async function openIn(locale, { route } = {}) {
  const context = await browser.newContext({ locale, viewport: { width: 1366, height: 900 } });
  if (route) await context.route(route.url, route.handler);
  const page = await context.newPage();
  const problems = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#status", { timeout: 15_000 });
  await settle(page);
  return { context, page, problems };
}

/** Every piece of text a reader sees on the first screen: visible text nodes, and the labels
 * read aloud or shown on hover (aria-label, title, placeholder). */
function visibleTexts(page) {
  return page.evaluate(() => {
    const found = new Set();
    const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
    for (let n = walker.nextNode(); n; n = walker.nextNode()) {
      const el = n.parentElement;
      const text = n.textContent.trim();
      // Code (a command, a file name) is the same in every language.
      if (!text || !el || el.closest("script, style, select, code")) continue;
      if (el.checkVisibility && !el.checkVisibility()) continue;
      found.add(text);
    }
    for (const el of document.querySelectorAll("[aria-label], [title], [placeholder]")) {
      if (el.checkVisibility && !el.checkVisibility()) continue;
      for (const a of ["aria-label", "title", "placeholder"]) {
        const v = el.getAttribute(a)?.trim();
        if (v) found.add(v);
      }
    }
    return [...found];
  });
}

/** Words: what makes a text language, not a number, a unit or a name. */
const hasWords = (text) => /[A-Za-z]{3,}/.test(text.replace(/reachlab|WebGPU|WebGL2|ESP32(-C3)?|USB|PWM|IK|FK|JSON|CSV|G-code|Web Serial/g, ""));

describe("the page in the reader's language", () => {
  it("opens in Bahasa Indonesia for id-ID: no English left on the first screen", async () => {
    const en = await openIn("en-US");
    const english = new Set((await visibleTexts(en.page)).filter(hasWords));
    assert.equal(await en.page.getAttribute("html", "lang"), "en");
    await en.context.close();

    const { context, page, problems } = await openIn("id-ID");
    assert.equal(await page.getAttribute("html", "lang"), "id");
    assert.equal(await page.inputValue("#language"), "id");
    assert.equal(await page.title(), CATALOGS.id["page.title"]);
    const shown = await visibleTexts(page);
    // A text shown in both the English and the Indonesian page, unchanged, is English left over
    // (the language names in the picker aside).
    // A word Indonesian writes as English does is the catalog's choice ("Target", "Baud"); an
    // arm branch's name (`front-elbow-up`) is ik-core's stable name, the same in the CLI.
    const idValues = new Set(Object.values(CATALOGS.id));
    const leftOver = shown.filter(
      (t) =>
        english.has(t) &&
        hasWords(t) &&
        !idValues.has(t) &&
        !/^(front|over)-elbow-(up|down)$/.test(t) &&
        !["English", "Bahasa Indonesia", "Español"].includes(t),
    );
    assert.deepEqual(leftOver, [], "English text on the Indonesian page");
    // And what it shows is the catalog's.
    assert.ok(shown.filter((t) => idValues.has(t)).length > 15, "few catalog texts shown");
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("writes numbers in the locale's style and reads them either way", async () => {
    const { context, page } = await openIn("id-ID");
    await page.fill("#target-x", "17,5");
    await page.waitForFunction(() => document.querySelector("#tip")?.textContent.includes("17,5"));
    // A point typed in an Indonesian page is read too.
    await page.fill("#target-x", "18.25");
    await page.waitForFunction(() => /18,(2|3)/.test(document.querySelector("#tip")?.textContent));
    assert.doesNotMatch(await page.textContent("#tip"), /\d\.\d/, "a point in an Indonesian readout");
    await context.close();

    // Spanish: Spain writes a comma, Mexico a point, in the same Spanish text.
    const spain = await openIn("es-ES");
    assert.equal(await spain.page.getAttribute("html", "lang"), "es");
    await spain.page.fill("#target-x", "17,5");
    await spain.page.waitForFunction(() => document.querySelector("#tip")?.textContent.includes("17,5"));
    const spanishTitle = await spain.page.textContent("#target-title");
    await spain.context.close();
    const mexico = await openIn("es-MX");
    assert.equal(await mexico.page.textContent("#target-title"), spanishTitle);
    await mexico.page.fill("#target-x", "17,5");
    await mexico.page.waitForFunction(() => document.querySelector("#tip")?.textContent.includes("17.5"));
    await mexico.context.close();
  });

  it("switches language with the picker, without a reload, and keeps the choice", async () => {
    const { context, page, problems } = await openIn("en-US");
    const englishTitle = await page.textContent("#target-title");
    await page.fill("#target-x", "16");
    await page.evaluate(() => (window.__samePage = true));
    await page.selectOption("#language", "es");
    await page.waitForFunction((t) => document.querySelector("#target-title")?.textContent !== t, englishTitle);
    assert.equal(await page.evaluate(() => window.__samePage), true, "the page reloaded");
    assert.equal(await page.getAttribute("html", "lang"), "es");
    // What was typed is kept.
    assert.equal(await page.inputValue("#target-x"), "16");
    const spanishTitle = await page.textContent("#target-title");
    assert.notEqual(spanishTitle, englishTitle);
    // The choice outlives a reload, over the browser's English.
    await page.reload({ waitUntil: "load" });
    await page.waitForSelector("#status");
    assert.equal(await page.textContent("#target-title"), spanishTitle);
    await page.selectOption("#language", "en");
    await page.waitForFunction((t) => document.querySelector("#target-title")?.textContent === t, englishTitle);
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("shows the lessons in the language", async () => {
    const { context, page } = await openIn("id-ID");
    await page.click("#lessons-details summary");
    await page.waitForSelector("#lessons-body", { timeout: 15_000 });
    const lesson = JSON.parse(
      readFileSync(new URL("../../assets/lessons/workspace-shell.json", import.meta.url), "utf8"),
    );
    assert.equal(typeof lesson.title, "object", "the shipped lesson has its text per language");
    const body = await page.textContent("#lessons-body");
    assert.ok(body.includes(lesson.steps[0].explanation.id), "the first step is not in Indonesian");
    assert.ok(!body.includes(lesson.steps[0].explanation.en), "the first step is in English");
    await page.selectOption("#language", "es");
    await page.waitForFunction(
      (t) => document.querySelector("#lessons-body")?.textContent.includes(t),
      lesson.steps[0].explanation.es,
    );
    await context.close();
  });

  it("stays English, says why and still works when a catalog cannot be loaded", async () => {
    for (const [what, handler, says] of [
      ["missing", (r) => r.fulfill({ status: 404, body: "not here" }), /404/],
      ["malformed", (r) => r.fulfill({ status: 200, contentType: "application/json", body: '{\n "a": 1\n}' }), /line 2/],
    ]) {
      const { context, page, problems } = await openIn("id-ID", {
        route: { url: "**/assets/locales/id.json", handler },
      });
      assert.equal(await page.getAttribute("html", "lang"), "en", what);
      assert.equal(await page.inputValue("#language"), "en", what);
      const notice = page.locator("#language-notice");
      await notice.waitFor({ state: "visible" });
      assert.match(await notice.textContent(), says, what);
      assert.ok(Object.values(CATALOGS.en).includes(await page.textContent("#target-title")), what);
      // The next good action is served: the page solves, and Spanish still loads.
      await page.fill("#target-x", "17");
      await page.waitForFunction(() => document.querySelector("#tip")?.textContent.includes("17.0"));
      await page.selectOption("#language", "es");
      await page.waitForFunction(() => document.documentElement.lang === "es");
      await notice.waitFor({ state: "hidden" });
      assert.deepEqual(problems, [], what);
      await context.close();
    }
  });

  it("keeps the chosen language offline", async () => {
    const { context, page } = await openIn("id-ID");
    await page.waitForFunction(() => navigator.serviceWorker?.controller, null, { timeout: 30_000 });
    const title = await page.textContent("#target-title");
    await context.setOffline(true);
    await page.reload({ waitUntil: "load" });
    await page.waitForSelector("#status", { timeout: 15_000 });
    assert.equal(await page.getAttribute("html", "lang"), "id");
    assert.equal(await page.textContent("#target-title"), title);
    // And a language first chosen offline comes from the same cache.
    await page.selectOption("#language", "es");
    await page.waitForFunction(() => document.documentElement.lang === "es");
    await context.close();
  });
});
