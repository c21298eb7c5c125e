// The guided lessons end to end, in the shipped page: the panel's chunk loads on the first
// opening; every shipped lesson is completed by doing its tasks the way a student would (the
// target boxes, the pitch select, the arm panel's limits, the map select, the answers), a
// wrong try first wherever the step's start does not already pass — and it shows the hint and
// what the check saw; progress survives a reload; a teacher's lesson opens from a file, from a
// URL and from the page's address (`?lesson=`); a malformed one is refused with its line and
// column while the lesson shown stays.

import assert from "node:assert/strict";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl } from "./lib/browser.mjs";

const LESSONS = new URL("../../assets/lessons/", import.meta.url);
const index = JSON.parse(readFileSync(new URL("index.json", LESSONS), "utf8")).lessons;
// A lesson's text: a plain string, or one per language (the shipped lessons); these specs read
// the English (i18n.test.mjs reads the others).
const english = (text) => (typeof text === "string" ? text : text.en);
const lessonFile = (id) =>
  JSON.parse(readFileSync(new URL(`${id}.json`, LESSONS), "utf8"), (key, value) =>
    value && typeof value === "object" && !Array.isArray(value) && typeof value.en === "string" ? english(value) : value,
  );

/** What a student does to pass each step, lesson by lesson (the hints say as much). */
const SOLUTIONS = {
  "workspace-shell": [{ target: [40, 0, 15] }, { target: [2, 0, 12] }, { target: [33, 0, 11] }, { answer: "fold" }],
  "joint-limits": [{ target: [-10, 0, 30] }, { limits: { elbow: [-30, 30] } }, { answer: "wrist_pitch" }],
  "pitch-and-reach": [{ target: [20, 0, 5] }, { target: [20, 0, 5] }, { target: [30, 0, 5] }, { answer: "out" }],
  "elbow-branches": [{ target: [30, 0, 5] }, { target: [20, 0, 5] }, { target: [-15, 0, 20] }],
  sensitivity: [{ map: "sensitivity" }, { target: [15, 0, 5] }, { target: [33, 0, 11] }, { answer: "lever" }],
  "servo-pulses": [{ answer: "us1500" }, { target: [10, 15, 5] }, { target: [0, 0, 46] }],
  dexterity: [{ map: "dexterity" }, { target: [30, 0, 5] }, { target: [15, 0, 5] }, { answer: "edge" }],
};

let browser;
let dir;

before(async () => {
  browser = await launch();
  dir = mkdtempSync(join(tmpdir(), "reachlab-lessons-"));
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

const lessonsChunk = (requests) =>
  requests.filter((u) => /\/pkg\/split_lessons_[^/]*\.wasm$/.test(new URL(u).pathname));

async function open(context, url = pageUrl()) {
  const page = await context.newPage();
  const problems = [];
  const requests = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("request", (r) => requests.push(r.url()));
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("#lessons-details summary", { timeout: 15_000 });
  return { page, problems, requests };
}

async function openLessons(page) {
  if (!(await page.isVisible("#lessons-body"))) {
    await page.click("#lessons-details summary");
  }
  await page.waitForSelector("#lessons-body", { timeout: 15_000 });
}

async function setTarget(page, [x, y, z]) {
  for (const [id, v] of [
    ["#target-x", x],
    ["#target-y", y],
    ["#target-z", z],
  ]) {
    await page.fill(id, String(v));
  }
}

async function setLimit(page, joint, [lo, hi]) {
  await page.fill(`#arm-${joint}-min`, String(lo));
  await page.fill(`#arm-${joint}-max`, String(hi));
}

async function check(page) {
  await page.click("#lesson-check");
  await page.waitForFunction(() => document.querySelector("#lesson-result")?.dataset.passed !== undefined);
  return (await page.getAttribute("#lesson-result", "data-passed")) === "true";
}

describe("the guided lessons", () => {
  it("completes every shipped lesson by doing its tasks, with a hint after each wrong try", async () => {
    const context = await browser.newContext({ viewport: { width: 1280, height: 1800 } });
    const { page, problems, requests } = await open(context);
    assert.deepEqual(lessonsChunk(requests), [], "the lessons' chunk waits for the panel to be opened");
    await openLessons(page);
    assert.equal(lessonsChunk(requests).length, 1, "opening the panel fetched its chunk once");
    assert.ok(index.length >= 6);
    let wrongTries = 0;
    const elbowRange = [Number(await page.inputValue("#arm-elbow-min")), Number(await page.inputValue("#arm-elbow-max"))];
    for (const [n, id] of index.entries()) {
      const lesson = lessonFile(id);
      const solutions = SOLUTIONS[id];
      assert.equal(solutions.length, lesson.steps.length, `${id}: a solution per step`);
      await page.selectOption("#lesson-select", String(n));
      if (n === index.indexOf("joint-limits") + 1) {
        // Leaving the lesson that narrowed the elbow puts the arm's ranges back.
        assert.match(await page.textContent("#lesson-notice"), /joint ranges are back/);
        assert.equal(Number(await page.inputValue("#arm-elbow-min")), elbowRange[0]);
        assert.equal(Number(await page.inputValue("#arm-elbow-max")), elbowRange[1]);
      }
      await page.waitForFunction((t) => document.querySelector("#lesson-select option:checked")?.textContent.startsWith(t), lesson.title);
      for (const [i, step] of lesson.steps.entries()) {
        await page.waitForFunction(
          (e) => document.querySelector("#lesson-explanation")?.textContent === e,
          step.explanation,
        );
        assert.equal(await page.textContent("#lesson-task"), `Task: ${step.task}`);
        assert.ok(await page.isHidden("#lesson-hint"), `${id} ${i + 1}: no hint before a try`);
        // A wrong try first (the step as set up), where that does not already pass.
        const s = solutions[i];
        if (!(await check(page))) {
          wrongTries += 1;
          assert.ok(await page.isVisible("#lesson-hint"), `${id} ${i + 1}: the hint after a wrong try`);
          assert.match(await page.textContent("#lesson-hint"), new RegExp(step.hint.slice(0, 20).replace(/[.*+?^${}()|[\]\\]/g, "\\$&")));
          assert.match(await page.textContent("#lesson-result"), /Not yet\. What the check saw: /);
        }
        if (s.target) await setTarget(page, s.target);
        if (s.limits) for (const [j, r] of Object.entries(s.limits)) await setLimit(page, j, r);
        if (s.map) await page.selectOption("#map-mode", s.map);
        if (s.answer) await page.check(`#lesson-choice-${s.answer}`);
        assert.ok(await check(page), `${id} step ${i + 1}: ${await page.textContent("#lesson-result")}`);
        assert.ok(await page.isHidden("#lesson-hint"), "the hint goes once the step is done");
        assert.equal(await page.getAttribute(`#lesson-step-${i + 1}`, "data-done"), "true");
        if (i + 1 < lesson.steps.length) await page.click("#lesson-next");
        else assert.ok(await page.isDisabled("#lesson-next"), "the last step has no next");
      }
      assert.match(
        await page.textContent("#lesson-select option:checked"),
        new RegExp(`${lesson.steps.length}/${lesson.steps.length}$`),
        `${id}: every step counted`,
      );
    }
    assert.ok(wrongTries >= 20, `only ${wrongTries} wrong tries`);

    // A step's setup puts the page where the task starts: the target boxes and the pitch.
    await page.selectOption("#lesson-select", String(index.indexOf("pitch-and-reach")));
    await page.click("#lesson-step-1");
    await page.waitForFunction(() => Number(document.querySelector("#target-x").value) === 30);
    assert.equal(await page.inputValue("#pitch-mode"), "fixed");
    assert.equal(Number(await page.inputValue("#pitch-deg")), -90);

    // Progress survives a reload.
    await page.reload({ waitUntil: "load" });
    await openLessons(page);
    for (const [n, id] of index.entries()) {
      const steps = lessonFile(id).steps.length;
      const text = await page.textContent(`#lesson-select option[value="${n}"]`);
      assert.match(text, new RegExp(`${steps}/${steps}$`), `${id} after a reload: ${text}`);
    }
    await page.click("#lesson-reset");
    await page.waitForFunction(() => /— 0\//.test(document.querySelector("#lesson-select option:checked").textContent));
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("opens a teacher's lesson from a file, a URL and a link, and refuses a malformed one with its line", async () => {
    const teachers = {
      format: "reachlab lesson",
      version: 1,
      id: "far-left",
      title: "Far to the left",
      steps: [
        {
          explanation: "The base turns the whole arm.",
          task: "Put the target on the left (y at least 10 cm) where the arm reaches it.",
          hint: "Try (5, 20, 10).",
          check: { all: [{ quantity: "target.y_cm", at_least: 10 }, { quantity: "reachable", is: true }] },
        },
      ],
    };
    const good = join(dir, "far-left.json");
    writeFileSync(good, JSON.stringify(teachers, null, 2));
    const bad = join(dir, "broken.json");
    const broken = JSON.stringify(teachers, null, 2).replace('"reachable"', '"reachable_from_mars"');
    writeFileSync(bad, broken);
    const badLine = broken.split("\n").findIndex((l) => l.includes("reachable_from_mars")) + 1;

    const context = await browser.newContext({ viewport: { width: 1280, height: 1600 } });
    const { page, problems } = await open(context);
    await openLessons(page);
    const shownBefore = await page.textContent("#lesson-select option:checked");

    // A malformed file: its line, and the lesson shown stays.
    await page.setInputFiles("#lesson-import", bad);
    await page.waitForFunction(() => /not a lesson/.test(document.querySelector("#lesson-notice").textContent));
    const said = await page.textContent("#lesson-notice");
    assert.match(said, new RegExp(`line ${badLine}`), said);
    assert.match(said, /reachable_from_mars/);
    assert.equal(await page.textContent("#lesson-select option:checked"), shownBefore);

    // The good file: shown, done by its task, kept over a reload.
    await page.setInputFiles("#lesson-import", good);
    await page.waitForFunction(() => /Far to the left \(teacher's\)/.test(document.querySelector("#lesson-select option:checked").textContent));
    assert.equal(await check(page), false);
    await setTarget(page, [5, 20, 10]);
    assert.equal(await check(page), true);
    await page.reload({ waitUntil: "load" });
    await openLessons(page);
    assert.match(await page.textContent("#lesson-select"), /Far to the left \(teacher's\) — 1\/1/);

    // From a URL typed in (served beside the page), and from a link to the page.
    const served = new URL("lessons-test/far-left.json", pageUrl()).href;
    await page.route(served, (route) => route.fulfill({ status: 200, contentType: "application/json", body: JSON.stringify({ ...teachers, title: "From the web" }) }));
    await page.click(".lesson-teacher summary");
    await page.fill("#lesson-url", served);
    await page.click("#lesson-open-url");
    await page.waitForFunction(() => /From the web/.test(document.querySelector("#lesson-select option:checked").textContent));
    const missing = new URL("lessons-test/missing.json", pageUrl()).href;
    await page.route(missing, (route) => route.fulfill({ status: 404, body: "no" }));
    await page.fill("#lesson-url", missing);
    await page.click("#lesson-open-url");
    await page.waitForFunction(() => /HTTP 404/.test(document.querySelector("#lesson-notice").textContent));
    assert.match(await page.textContent("#lesson-select option:checked"), /From the web/, "a failed fetch keeps the lesson shown");

    const linked = await context.newPage();
    await linked.route(served, (route) => route.fulfill({ status: 200, contentType: "application/json", body: JSON.stringify({ ...teachers, title: "From a link" }) }));
    await linked.goto(`${pageUrl()}?lesson=${encodeURIComponent(served)}`, { waitUntil: "load" });
    await linked.waitForSelector("#lessons-body", { timeout: 15_000 });
    await linked.waitForFunction(() => /From a link/.test(document.querySelector("#lesson-select option:checked")?.textContent ?? ""));
    // The one console error is the browser's own line about the 404 the test served.
    assert.deepEqual(problems.filter((p) => !/status of 404/.test(p)), []);
    await context.close();
  });
});
