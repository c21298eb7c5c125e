// Share links end to end, in the shipped page: a teacher sets a situation (a longer upper arm,
// a lesson's step, a target at a fixed pitch, the dexterity map, the view turned and zoomed),
// Copy link puts it on the clipboard and in the read-only box; a fresh browser opens the link and
// shows every part — the boxes, the map, the lesson step, and a link made again from what it
// shows carries the same camera — without writing a byte of it to its storage until Keep this,
// after which it survives a reload without the hash. A student with a target and an arm of their
// own visits a link (pasted into the open page: the hashchange) and, reloaded without it, has
// their own back. Hostile links — garbage, base64 of broken JSON, NaN, an arm with L1 = 1e9, a
// negative version, a megabyte of hash — each give the notice naming what was wrong, write
// nothing, and leave a page that solves the next target.

import assert from "node:assert/strict";
import { after, before, describe, it } from "node:test";

import { launch, loadFixture, pageUrl } from "./lib/browser.mjs";
import { assertShows, enter, read, settle } from "./lib/page.mjs";

const caseNamed = loadFixture();
/** The keys the page keeps of a student's own situation. */
const OWN_KEYS = ["reachlab.arm", "reachlab.situation", "reachlab.lessons"];

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

/** A fresh browser context (its own storage) and a page in it, collecting what went wrong. */
async function fresh(url = pageUrl()) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 1600 } });
  await context.grantPermissions(["clipboard-read", "clipboard-write"], { origin: new URL(pageUrl()).origin });
  const page = await context.newPage();
  const problems = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  await go(page, url);
  return { context, page, problems };
}

async function go(page, url) {
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("#status", { timeout: 15_000 });
  await settle(page);
}

/** The page's own records in this context's storage. */
const stored = (page) =>
  page.evaluate((keys) => Object.fromEntries(keys.map((k) => [k, localStorage.getItem(k)])), OWN_KEYS);

const nothingStored = Object.fromEntries(OWN_KEYS.map((k) => [k, null]));

/** The situation a link carries, decoded as any reader would (base64url of JSON). */
function situationOf(link) {
  const hash = new URL(link).hash;
  assert.match(hash, /^#s=[A-Za-z0-9_-]+$/, `a share link: ${link.slice(0, 80)}`);
  return JSON.parse(Buffer.from(hash.slice(3), "base64url").toString("utf8"));
}

const linkOf = (json) => `${pageUrl()}#s=${Buffer.from(json, "utf8").toString("base64url")}`;

/** Copy link: the link from the read-only box, checked against the clipboard. */
async function copyLink(page) {
  await page.click("#share-copy");
  await page.waitForFunction(() => document.querySelector("#share-said")?.textContent.startsWith("Copied"), null, {
    timeout: 5_000,
  });
  const link = await page.inputValue("#share-link");
  assert.ok(await page.isVisible("#share-link"), "the link is shown for copying by hand");
  assert.equal(await page.evaluate(() => navigator.clipboard.readText()), link, "the clipboard holds the link");
  return link;
}

async function setTarget(page, [x, y, z]) {
  await page.fill("#target-x", String(x));
  await page.fill("#target-y", String(y));
  await page.fill("#target-z", String(z));
  await settle(page);
}

async function boxes(page) {
  const value = (sel) => page.inputValue(sel);
  return {
    l1: await value("#arm-l1"),
    l2: await value("#arm-l2"),
    target: [await value("#target-x"), await value("#target-y"), await value("#target-z")],
    mode: await value("#pitch-mode"),
    pitch: await value("#pitch-deg"),
    map: await value("#map-mode"),
  };
}

async function lessonShown(page) {
  await page.waitForSelector("#lessons-body", { timeout: 15_000 });
  const select = await page.inputValue("#lesson-select");
  const title = await page.$eval("#lesson-select", (s) => s.selectedOptions[0]?.textContent ?? "");
  const step = await page.$$eval("#lesson-steps button", (bs) =>
    bs.findIndex((b) => b.getAttribute("aria-pressed") === "true"),
  );
  return { select, title, step: step + 1 };
}

/** The same but for numbers within the last bits of an f32 (the arm keeps radians, the link
 * degrees: 170° may come back as 169.99997°). */
function assertAlike(got, want, what) {
  if (typeof want === "number") {
    assert.ok(Math.abs(got - want) <= 1e-6 * Math.max(1, Math.abs(want)), `${what}: ${got}, want ${want}`);
  } else if (want && typeof want === "object") {
    assert.deepEqual(Object.keys(got ?? {}).sort(), Object.keys(want).sort(), what);
    for (const k of Object.keys(want)) assertAlike(got[k], want[k], `${what}.${k}`);
  } else {
    assert.equal(got, want, what);
  }
}

function assertClose(got, want, what, tolerance = 1e-3) {
  assert.ok(Math.abs(got - want) <= tolerance, `${what}: ${got}, want ${want}`);
}

describe("share links", () => {
  let teachersLink;
  let teachers;

  it("carries every part to a fresh browser, which writes none of it until Keep this", async () => {
    const { context, page, problems } = await fresh();
    // A lesson's step first: its setup moves the target and the map, which come after.
    await page.click("#lessons-details summary");
    await page.waitForSelector("#lessons-body", { timeout: 15_000 });
    const index = await page.$eval("#lesson-select", (s) =>
      [...s.options].findIndex((o) => o.textContent.startsWith("Joint limits")),
    );
    assert.ok(index >= 0, "the joint-limits lesson is listed");
    await page.selectOption("#lesson-select", String(index));
    await page.click("#lesson-step-2");
    await page.fill("#arm-l1", "14.5");
    await page.selectOption("#pitch-mode", "fixed");
    await page.fill("#pitch-deg", "-30");
    await setTarget(page, [25.5, 4, 11.25]);
    await page.selectOption("#map-mode", "dexterity");
    // Turn and zoom the view from the keyboard.
    await page.focus("#scene");
    for (const key of ["ArrowLeft", "ArrowLeft", "ArrowLeft", "ArrowUp", "+", "+"]) await page.keyboard.press(key);
    await settle(page);

    teachersLink = await copyLink(page);
    teachers = situationOf(teachersLink);
    assert.equal(teachers.v, 1);
    assert.equal(teachers.arm.l1_cm, 14.5);
    assert.deepEqual(teachers.target_cm, [25.5, 4, 11.25]);
    assert.equal(teachers.pitch_deg, -30);
    assert.equal(teachers.map, "dexterity");
    assert.deepEqual(teachers.lesson, { id: "joint-limits", step: 2 });
    assert.notEqual(teachers.view.yaw_deg.toFixed(2), "-51.57", "the view was turned");
    assert.ok(teachers.view.distance_cm < 82, "and zoomed in");
    assert.ok(teachersLink.length < 2048, `a link under 2 KB: ${teachersLink.length}`);
    const shownThere = await boxes(page);
    const lessonThere = await lessonShown(page);
    assert.deepEqual(problems, []);
    await context.close();

    // A fresh browser opens the link.
    const student = await fresh(teachersLink);
    const p = student.page;
    assert.equal(await p.getAttribute("#share-notice", "data-state"), "visiting");
    assert.match(await p.textContent("#share-notice"), /your own is kept; Keep this to make it yours/);
    assert.deepEqual(await boxes(p), shownThere, "the boxes and the map as the teacher had them");
    assert.equal((await boxes(p)).l1, "14.5");
    assert.deepEqual(await lessonShown(p), lessonThere, "the lesson and its step");
    assert.equal((await lessonShown(p)).step, 2);
    // The camera: a link made from what this page shows carries the teacher's view.
    const again = situationOf(await copyLink(p));
    for (const k of ["yaw_deg", "pitch_deg", "distance_cm"]) assertClose(again.view[k], teachers.view[k], k);
    assert.deepEqual(again.view.focus_cm, teachers.view.focus_cm);
    assertAlike({ ...again, view: null }, { ...teachers, view: null }, "every other part");
    // Nothing of it was written, even after a change during the visit.
    assert.deepEqual(await stored(p), nothingStored);
    await p.fill("#target-x", "24");
    await settle(p);
    assert.deepEqual(await stored(p), nothingStored, "a change during the visit is not saved either");
    await p.fill("#target-x", "25.5");
    await settle(p);

    // Keep this: it is the student's own, and survives a reload without the hash.
    await p.click("#share-keep");
    await settle(p);
    assert.equal(await p.getAttribute("#share-notice", "data-state"), "kept");
    assert.equal(await p.evaluate(() => location.hash), "", "the hash leaves the address");
    const kept = await stored(p);
    assert.equal(JSON.parse(kept["reachlab.arm"]).l1_cm, 14.5);
    assert.deepEqual(JSON.parse(kept["reachlab.situation"]).target_cm, [25.5, 4, 11.25]);
    assert.equal(JSON.parse(kept["reachlab.lessons"]).current, "joint-limits");
    await go(p, pageUrl());
    assert.equal(await p.getAttribute("#share-notice", "data-state"), "none");
    assert.ok(await p.isHidden("#share-notice"));
    assert.deepEqual(await boxes(p), shownThere, "kept over a reload without the hash");
    await p.click("#lessons-details summary");
    assert.deepEqual(await lessonShown(p), lessonThere);
    assert.deepEqual(student.problems, []);
    await student.context.close();
  });

  it("leaves a student's own target and arm as they were: the link pasted in, then a reload", async () => {
    assert.ok(teachersLink, "the first test made the link");
    const { context, page, problems } = await fresh();
    await setTarget(page, [10, 10, 20]);
    await page.fill("#arm-l2", "13");
    await settle(page);
    const own = await stored(page);
    assert.deepEqual(JSON.parse(own["reachlab.situation"]).target_cm, [10, 10, 20]);
    assert.equal(JSON.parse(own["reachlab.arm"]).l2_cm, 13);
    const ownBoxes = await boxes(page);

    // Pasted into the open page's address bar: the hashchange.
    await page.evaluate((hash) => {
      location.hash = hash;
    }, new URL(teachersLink).hash);
    await page.waitForFunction(() => document.querySelector("#share-notice")?.dataset.state === "visiting");
    await settle(page);
    const visiting = await boxes(page);
    assert.deepEqual(visiting.target, ["25.5", "4", "11.25"]);
    assert.equal(visiting.l1, "14.5");
    assert.equal(visiting.l2, "12", "the link's arm: the paper's L2");
    assert.equal((await lessonShown(page)).step, 2, "the lesson panel opened at the link's step");
    assert.deepEqual(await stored(page), own, "the student's own records untouched");

    await page.goto("about:blank");
    await go(page, pageUrl());
    assert.deepEqual(await boxes(page), ownBoxes, "their own again after a reload without the hash");
    assert.deepEqual(await stored(page), own);
    assert.deepEqual(problems, []);
    await context.close();
  });

  /** The paper's arm as a link made by the page carries it. */
  async function paperArm() {
    const { context, page } = await fresh();
    const { arm } = situationOf(await copyLink(page));
    await context.close();
    return arm;
  }
  const hostile = [
    { name: "garbage", link: () => `${pageUrl()}#s=%%%not-base64***`, state: "refused", says: /not base64url/ },
    { name: "base64 of broken JSON", link: () => linkOf('{"v": 1, "target_cm": [1, 2'), state: "refused", says: /not a situation this page reads/ },
    { name: "NaN", link: () => linkOf('{"v": 1, "target_cm": [NaN, 0, 0]}'), state: "refused", says: /not a situation this page reads/ },
    {
      name: "an arm with L1 = 1e9",
      link: async () => linkOf(JSON.stringify({ v: 1, arm: { ...(await paperArm()), l1_cm: 1e9 }, target_cm: [20, 5, 10] })),
      state: "visiting",
      says: /its arm is not one the page can use .*the paper's arm is shown/,
      shows: { l1: "12", target: ["20", "5", "10"] },
    },
    { name: "a negative version", link: () => linkOf('{"v": -1}'), state: "refused", says: /version -1, and this page reads version 1/ },
    { name: "an unknown map and lesson", link: () => linkOf('{"v": 1, "map": "heat", "lesson": {"id": "no-such-lesson", "step": 1}}'), state: "visiting", says: /map “heat” is not one of[\s\S]*lesson “no-such-lesson” is not one this page ships/ },
    { name: "a megabyte of hash", link: () => `${pageUrl()}#s=${"A".repeat(1 << 20)}`, state: "refused", says: /1048579 bytes long, more than the 16384/ },
  ];
  for (const c of hostile) {
    it(`a hostile link (${c.name}): the notice says why, nothing is written, the page solves on`, async () => {
      const { context, page, problems } = await fresh(await c.link());
      // A lesson's problem comes once the lessons' chunk has looked: wait for the whole notice.
      await page.waitForFunction(
        ({ state, source }) => {
          const n = document.querySelector("#share-notice");
          return n?.dataset.state === state && new RegExp(source).test(n.textContent);
        },
        { state: c.state, source: c.says.source },
        { timeout: 15_000 },
      ).catch(() => {});
      const notice = await page.textContent("#share-notice");
      assert.equal(await page.getAttribute("#share-notice", "data-state"), c.state, notice);
      assert.match(notice, c.says, notice);
      if (c.shows) {
        const shown = await boxes(page);
        for (const [k, v] of Object.entries(c.shows)) assert.deepEqual(shown[k], v, k);
      } else {
        const opening = caseNamed("default").input;
        assert.deepEqual((await boxes(page)).target, [opening.x, opening.y, opening.z], "the student's own (the opening target)");
      }
      assert.deepEqual(await stored(page), nothingStored, "nothing written");
      // The next good input is served (a case off the base axis, where the base angle is the
      // solver's own and not the one the arm came from).
      const next = caseNamed("fixed-pitch");
      await enter(page, next.input);
      assertShows(await read(page), next);
      const after = await stored(page);
      assert.equal(after["reachlab.arm"], null, "the link's arm was never saved");
      if (c.state === "refused") {
        // Not a visit: the student's own typing is kept as ever, and it is the typed target.
        const own = JSON.parse(after["reachlab.situation"]);
        assert.deepEqual(own.target_cm, [next.input.x, next.input.y, next.input.z].map(Number));
      } else {
        assert.equal(after["reachlab.situation"], null, "a visit writes nothing");
      }
      assert.deepEqual(problems, []);
      await context.close();
    });
  }
});
