// The Programs panel end to end, in the shipped page: its chunk loads on the first opening; the
// keyboard jogs the arm (one step a press, on at a safe speed while held, stopping at the edge
// with the reason, never while typing in a box); waypoints are recorded, edited, saved and
// survive a reload; a malformed file is refused with its line and column and nothing is lost; a
// plan's refusal names the first bad waypoint and nothing moves; a program plays on the virtual
// arm and, through the Web Serial stand-in, on firmware-sim, each ending where `reachlab
// program` (ik-core's same trajectory) ends; Stop halts playback and nothing resumes by itself;
// a gamepad stand-in jogs. On the arm: a program is stored in the virtual arm's flash and runs
// there (Stop ends it, nothing resumes), one the arm's own planner refuses leaves the stored one
// in place and the next is served, and one stored in firmware-sim is still there after a power
// cycle.

import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { openBridged, startSim } from "./lib/bridge.mjs";
import { launch, pageUrl, requireEnv } from "./lib/browser.mjs";

const PROGRAMS = new URL("../../assets/programs/", import.meta.url);

let browser;
let dir;

before(async () => {
  browser = await launch();
  dir = mkdtempSync(join(tmpdir(), "reachlab-programs-"));
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

const programsChunk = (requests) =>
  requests.filter((u) => /\/pkg\/split_programs_[^/]*\.wasm$/.test(new URL(u).pathname));
const virtualArmChunk = (requests) =>
  requests.filter((u) => /\/pkg\/split_virtual_arm_[^/]*\.wasm$/.test(new URL(u).pathname));

async function open({ init, context } = {}) {
  context ??= await browser.newContext({ viewport: { width: 1200, height: 1600 }, acceptDownloads: true });
  const page = await context.newPage();
  const problems = [];
  const requests = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("request", (r) => requests.push(r.url()));
  if (init) await init(page);
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#programs-details summary", { timeout: 15_000 });
  return { context, page, problems, requests };
}

async function openPanel(page) {
  if (!(await page.isVisible("#programs-body"))) {
    await page.click("#programs-details summary");
  }
  await page.waitForSelector("#programs-body", { timeout: 15_000 });
}

const text = (page, sel) => page.evaluate((s) => document.querySelector(s)?.textContent.trim(), sel);
const attr = (page, sel, a) => page.evaluate(([s, a]) => document.querySelector(s)?.getAttribute(a), [sel, a]);
const tipNow = async (page) =>
  Promise.all(["data-x", "data-y", "data-z"].map(async (a) => Number(await attr(page, "#jog-pose", a))));
const rows = (page) => page.$$eval("#program-waypoints tbody tr", (trs) => trs.length);
const names = (page) =>
  page.$$eval("#program-waypoints tbody tr input[id^=program-wp-name-]", (ins) => ins.map((i) => i.value));

/** The last sample `reachlab program FILE --csv` prints: the six joints (°). */
function cliEnd(file) {
  const csv = execFileSync(requireEnv("REACHLAB_CLI"), ["program", file, "--csv"], { encoding: "utf8" });
  const last = csv.trim().split("\n").at(-1).split(",").map(Number);
  return last.slice(1, 7);
}

/** Waits until the device reports joints within `tol`° of `want`. */
async function waitForDevice(page, want, tol = 0.2) {
  await page.waitForFunction(
    ({ want, tol }) => {
      const j = document.querySelector("#program-device")?.getAttribute("data-joints");
      if (!j) return false;
      const got = j.split(",").map(Number);
      return got.length === 6 && got.every((v, i) => Math.abs(v - want[i]) <= tol);
    },
    { want, tol },
    { timeout: 60_000 },
  );
}

async function playToEnd(page) {
  await page.click("#program-play");
  await page.waitForSelector('#program-state[data-state="playing"]', { timeout: 5_000 });
  await page.waitForSelector('#program-state[data-state="finished"]', { timeout: 90_000 });
}

describe("the Programs panel", () => {
  it("loads its chunk on the first opening and plays an example on the virtual arm to where reachlab program ends", async () => {
    const { context, page, problems, requests } = await open();
    assert.deepEqual(programsChunk(requests), [], "the chunk waits for the panel to be opened");
    await openPanel(page);
    assert.equal(programsChunk(requests).length, 1, "opening the panel fetched its chunk once");
    await page.selectOption("#program-example", "square");
    await page.click("#program-open-example");
    assert.equal(await rows(page), 7);
    // The virtual arm (the firmware's controller) is a chunk of its own, fetched for Connect.
    assert.deepEqual(virtualArmChunk(requests), [], "the virtual arm waits for Connect");
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    assert.equal(virtualArmChunk(requests).length, 1, "Connect fetched the virtual arm's chunk once");
    await playToEnd(page);
    await waitForDevice(page, cliEnd(new URL("square.json", PROGRAMS).pathname));
    // The held pose is the last waypoint's; Back to the target hands the arm to the form.
    await page.click("#program-release");
    assert.equal(await attr(page, "#program-state", "data-state"), "idle");
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("jogs by keyboard: a step a press, on while held, stopped at the edge with the reason, never while typing", async () => {
    const { context, page, problems } = await open();
    await openPanel(page);
    await page.click("#jog-keys");
    assert.equal(await attr(page, "#jog-keys", "aria-pressed"), "true");
    await page.selectOption("#jog-step", "2"); // 1 cm
    const start = await tipNow(page);
    await page.focus("#scene");
    await page.keyboard.press("ArrowUp");
    await page.waitForFunction((x0) => Number(document.querySelector("#jog-pose").getAttribute("data-x")) > x0 + 0.9, start[0]);
    let now = await tipNow(page);
    assert.ok(Math.abs(now[0] - start[0] - 1) < 0.01, `x moved by the step: ${now} from ${start}`);
    assert.ok(Math.abs(now[1] - start[1]) < 0.01 && Math.abs(now[2] - start[2]) < 0.01);
    await page.keyboard.press("PageUp");
    await page.waitForFunction((z0) => Number(document.querySelector("#jog-pose").getAttribute("data-z")) > z0 + 0.9, now[2]);
    // Typing in a box moves the cursor, not the arm.
    now = await tipNow(page);
    await page.focus("#target-x");
    await page.keyboard.press("ArrowUp");
    await page.keyboard.press("ArrowDown");
    await page.waitForTimeout(300);
    assert.deepEqual(await tipNow(page), now);
    // Held: it moves on at no more than 3 cm/s, then stops at the rim and says why.
    await page.focus("#scene");
    await page.keyboard.down("ArrowUp");
    await page.waitForTimeout(1_300);
    const mid = await tipNow(page);
    assert.ok(mid[0] > now[0] + 1.5, `held, it moved on: ${mid[0]} from ${now[0]}`);
    assert.ok(mid[0] < now[0] + 1 + 3 * 1.3 + 0.5, "no faster than the safe speed");
    await page.waitForSelector("#jog-reason:not([hidden])", { timeout: 20_000 });
    await page.keyboard.up("ArrowUp");
    assert.match(await text(page, "#jog-reason"), /stopped at the edge: x \+.*(reach|limit|swing)/);
    const edge = await tipNow(page);
    assert.ok(edge[0] > mid[0], "it went on to the edge");
    // Back from the edge it moves.
    await page.keyboard.press("ArrowDown");
    await page.waitForFunction((x0) => Number(document.querySelector("#jog-pose").getAttribute("data-x")) < x0 - 0.05, edge[0]);
    // Joint space: 6 picks the gripper, → opens it by the step (5°).
    await page.selectOption("#jog-space", "joints");
    const g0 = Number(await attr(page, "#jog-pose", "data-gripper"));
    await page.focus("#scene");
    await page.keyboard.press("6");
    await page.keyboard.press("ArrowLeft");
    await page.waitForFunction((g) => Math.abs(Number(document.querySelector("#jog-pose").getAttribute("data-gripper")) - (g - 5)) < 0.01, g0);
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("records, edits, saves and downloads a program, and a reload loses nothing", async () => {
    const context = await browser.newContext({ viewport: { width: 1200, height: 1600 }, acceptDownloads: true });
    const { page, problems } = await open({ context });
    await openPanel(page);
    await page.click("#program-new");
    assert.equal(await rows(page), 0);
    await page.fill("#program-name", "teach test");
    await page.dispatchEvent("#program-name", "change");
    // From the target boxes …
    await page.fill("#target-x", "18");
    await page.fill("#target-y", "-6");
    await page.fill("#target-z", "8");
    await page.click("#program-record-target");
    // … and from a jogged pose.
    await page.click("#jog-z-minus");
    await page.click("#jog-grip-close");
    await page.click("#program-record-pose");
    await page.click("#jog-y-plus");
    await page.click("#program-record-pose");
    assert.equal(await rows(page), 3);
    assert.deepEqual(await names(page), ["waypoint 1", "waypoint 2", "waypoint 3"]);
    assert.match(await text(page, "#program-wp-0 .program-goal"), /^tip \(18\.0, -6\.0, 8\.0\) cm/);
    assert.match(await text(page, "#program-wp-1 .program-goal"), /^joints /);
    // Edits: a bad dwell is refused and changes nothing; the next good one lands.
    await page.fill("#program-wp-dwell-1", "-1");
    await page.dispatchEvent("#program-wp-dwell-1", "change");
    assert.match(await text(page, "#program-notice"), /0 or more seconds/);
    assert.equal(await page.inputValue("#program-wp-dwell-1"), "0");
    await page.fill("#program-wp-dwell-1", "0.5");
    await page.dispatchEvent("#program-wp-dwell-1", "change");
    await page.fill("#program-wp-name-2", "over");
    await page.dispatchEvent("#program-wp-name-2", "change");
    await page.click("#program-wp-up-2");
    assert.deepEqual(await names(page), ["waypoint 1", "over", "waypoint 2"]);
    await page.click("#program-wp-delete-0");
    assert.deepEqual(await names(page), ["over", "waypoint 2"]);
    await page.click("#program-save");
    assert.match(await text(page, "#program-notice"), /Saved "teach test"/);
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#program-download")]);
    assert.equal(download.suggestedFilename(), "teach-test.json");
    const file = join(dir, "teach-test.json");
    await download.saveAs(file);
    const saved = JSON.parse(readFileSync(file, "utf8"));
    assert.equal(saved.format, "reachlab program");
    assert.deepEqual(saved.waypoints.map((w) => w.name), ["over", "waypoint 2"]);
    assert.equal(saved.waypoints[1].dwell_s, 0.5);
    assert.equal(saved.waypoints[1].joints_deg.length, 6, "all six joints recorded");
    // The CLI reads the page's file: the one format.
    execFileSync(requireEnv("REACHLAB_CLI"), ["program", file], { encoding: "utf8" });
    // A reload: the draft and the saved program are both there.
    await page.reload({ waitUntil: "load" });
    await openPanel(page);
    assert.deepEqual(await names(page), ["over", "waypoint 2"]);
    assert.equal(await page.inputValue("#program-wp-dwell-1"), "0.5");
    await page.click("#program-new");
    assert.equal(await rows(page), 0);
    await page.selectOption("#program-saved", "teach test");
    await page.click("#program-open-saved");
    assert.deepEqual(await names(page), ["over", "waypoint 2"]);
    // And it plays on the page (the 3D view and no link): the run finishes.
    await playToEnd(page);
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("refuses a malformed file with its line and column, keeping the program shown, then opens a good one", async () => {
    const { context, page, problems } = await open();
    await openPanel(page);
    await page.selectOption("#program-example", "wave");
    await page.click("#program-open-example");
    const before = await names(page);
    const bad = join(dir, "bad.json");
    writeFileSync(bad, '{\n  "format": "reachlab program",\n  "version": 1,\n  "waypoints": [ { "tip": { "x_cm": 20 ] }\n}\n');
    await page.setInputFiles("#program-file", bad);
    await page.waitForFunction(() => /was not opened/.test(document.querySelector("#program-notice")?.textContent));
    assert.match(await text(page, "#program-notice"), /bad\.json was not opened: program file line 4, column \d+/);
    assert.deepEqual(await names(page), before, "nothing already there is lost");
    await page.setInputFiles("#program-file", new URL("square.json", PROGRAMS).pathname);
    await page.waitForFunction(() => /Opened square\.json/.test(document.querySelector("#program-notice")?.textContent));
    assert.equal(await rows(page), 7);
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("names the first bad waypoint when the plan refuses, and nothing moves", async () => {
    const { context, page, problems } = await open();
    await openPanel(page);
    const program = JSON.parse(readFileSync(new URL("square.json", PROGRAMS), "utf8"));
    program.waypoints[3].tip.z_cm = -2;
    const file = join(dir, "under.json");
    writeFileSync(file, JSON.stringify(program, null, 2));
    await page.setInputFiles("#program-file", file);
    await page.waitForFunction(() => /Opened under\.json/.test(document.querySelector("#program-notice")?.textContent));
    const tip = await tipNow(page);
    await page.click("#program-play");
    await page.waitForSelector("#program-refusal:not([hidden])");
    assert.match(await text(page, "#program-refusal"), /^Will not run: waypoint 4 "across", .*table/);
    assert.ok(await page.$eval("#program-wp-3", (tr) => tr.classList.contains("bad")), "the row is marked");
    assert.equal(await attr(page, "#program-state", "data-state"), "idle");
    await page.waitForTimeout(300);
    assert.deepEqual(await tipNow(page), tip, "nothing moved");
    // Fixed, it runs.
    await page.fill("#program-wp-name-3", "across, fixed");
    await page.dispatchEvent("#program-wp-name-3", "change");
    await page.click("#program-wp-delete-3");
    await page.click("#program-play");
    await page.waitForSelector('#program-state[data-state="playing"]');
    assert.ok(await page.isHidden("#program-refusal"));
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("halts playback on Stop and Escape, and nothing resumes by itself", async () => {
    const { context, page, problems } = await open();
    await openPanel(page);
    await page.selectOption("#program-example", "pick-and-place");
    await page.click("#program-open-example");
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    await page.click("#program-play");
    await page.waitForFunction(() => Number(document.querySelector("#program-state").getAttribute("data-t")) > 1);
    await page.keyboard.press("Escape");
    await page.waitForSelector('#program-state[data-state="paused"]');
    await page.waitForSelector("#link-resume:not([hidden])");
    const t = await attr(page, "#program-state", "data-t");
    await page.click("#link-resume");
    await page.waitForTimeout(800);
    assert.equal(await attr(page, "#program-state", "data-state"), "paused");
    assert.equal(await attr(page, "#program-state", "data-t"), t, "nothing resumed by itself");
    await page.click("#program-play");
    await page.waitForFunction((t) => Number(document.querySelector("#program-state").getAttribute("data-t")) > Number(t) + 0.3, t);
    // The stop bar's button too.
    await page.click("#link-stop");
    await page.waitForSelector('#program-state[data-state="paused"]');
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("plays through the Web Serial stand-in on firmware-sim, which ends where reachlab program ends", async () => {
    const sim = await startSim();
    const bridged = await openBridged(open, sim);
    const { page, problems } = bridged;
    try {
      await page.click("#link-connect");
      await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
      await page.waitForFunction(() => /simulator/.test(document.querySelector("#link-hello")?.textContent), null, { timeout: 10_000 });
      await openPanel(page);
      await page.selectOption("#program-example", "square");
      await page.click("#program-open-example");
      // Step: the safe start's slow move to the first waypoint, then a pause there.
      await page.click("#program-step");
      await page.waitForSelector('#program-state[data-state="paused"]', { timeout: 60_000 });
      assert.equal(await attr(page, "#program-state", "data-waypoint"), "0");
      await playToEnd(page);
      await waitForDevice(page, cliEnd(new URL("square.json", PROGRAMS).pathname));
      assert.deepEqual(problems, []);
    } finally {
      await bridged.close();
      await sim.stop();
    }
  });

  it("jogs from a gamepad stand-in, and stops when the stick is let go", async () => {
    const init = (p) =>
      p.addInitScript(() => {
        window.__pad = { axes: [0, 0, 0, 0], buttons: Array.from({ length: 16 }, () => ({ pressed: false, value: 0 })) };
        navigator.getGamepads = () => [{ id: "stand-in pad", connected: true, mapping: "standard", ...window.__pad }];
      });
    const { context, page, problems } = await open({ init });
    await openPanel(page);
    await page.click("#jog-keys");
    await page.waitForFunction(() => /stand-in pad/.test(document.querySelector("#jog-help")?.textContent));
    const start = await tipNow(page);
    await page.evaluate(() => (window.__pad.axes = [0, -1, 0, 0]));
    await page.waitForTimeout(700);
    await page.evaluate(() => (window.__pad.axes = [0, 0, 0, 0]));
    await page.waitForTimeout(100);
    const moved = await tipNow(page);
    assert.ok(moved[0] > start[0] + 0.5, `the stick pushed forward moved x: ${moved[0]} from ${start[0]}`);
    assert.ok(moved[0] < start[0] + 0.8 * 3 + 0.3, "no faster than the safe speed");
    await page.waitForTimeout(400);
    assert.deepEqual(await tipNow(page), moved, "let go, it stays");
    // The shoulder button opens the gripper.
    const g0 = Number(await attr(page, "#jog-pose", "data-gripper"));
    await page.evaluate(() => (window.__pad.buttons[5] = { pressed: true, value: 1 }));
    await page.waitForFunction((g) => Number(document.querySelector("#jog-pose").getAttribute("data-gripper")) > g + 1, g0);
    await page.evaluate(() => (window.__pad.buttons[5] = { pressed: false, value: 0 }));
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("stores a program in the virtual arm and runs it there; a refused one keeps the stored one; Stop ends a run", async () => {
    const { context, page, problems } = await open();
    await openPanel(page);
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    // Connected, the panel asks what the arm stores: a fresh virtual arm, nothing.
    await page.waitForFunction(() => /stores no program/.test(document.querySelector("#program-onboard-stored")?.textContent), null, { timeout: 10_000 });
    assert.ok(await page.isDisabled("#program-run"), "nothing to run yet");
    await page.selectOption("#program-example", "pick-and-place");
    await page.click("#program-open-example");
    const waypoints = await rows(page);
    await page.click("#program-store");
    await page.waitForFunction(() => /^Stored on the arm: “pick and place”/.test(document.querySelector("#program-onboard-result")?.textContent), null, { timeout: 20_000 });
    assert.match(await text(page, "#program-onboard-stored"), new RegExp(`stores “pick and place”: ${waypoints} waypoints, CRC [0-9A-F]{8}\\.$`));
    const stored = await text(page, "#program-onboard-stored");

    // A program through the table: the arm's planner refuses it at the store; it keeps its own.
    const bad = JSON.parse(readFileSync(new URL("square.json", PROGRAMS), "utf8"));
    bad.waypoints[3].tip.z_cm = -2;
    const file = join(dir, "through-the-table.json");
    writeFileSync(file, JSON.stringify(bad, null, 2));
    await page.setInputFiles("#program-file", file);
    await page.waitForFunction(() => /Opened through-the-table\.json/.test(document.querySelector("#program-notice")?.textContent));
    await page.click("#program-store");
    await page.waitForFunction(() => /^The arm refused/.test(document.querySelector("#program-onboard-result")?.textContent), null, { timeout: 20_000 });
    assert.match(await text(page, "#program-onboard-result"), /it keeps the program it had\.$/);
    assert.ok(await page.$eval("#program-onboard-result", (p) => p.classList.contains("fault")));
    assert.equal(await text(page, "#program-onboard-stored"), stored, "the stored program is the one it had");

    // Run what is stored. The arm runs it only from rest; it may still be in its soft start, or
    // on its way to the page's pose just after it: the run then waits for rest (the page says
    // so) instead of being refused. The 3D view follows the arm; Stop ends the run and nothing
    // resumes.
    await page.click("#program-run");
    await page.waitForFunction(() => /^(Running on the arm|Waiting for the arm to come to rest)/.test(document.querySelector("#program-onboard-result")?.textContent), null, { timeout: 10_000 });
    await page.waitForFunction(() => /^Running on the arm/.test(document.querySelector("#program-onboard-result")?.textContent), null, { timeout: 30_000 });
    await page.waitForFunction(() => /running \(waypoint \d+\)/.test(document.querySelector("#program-onboard-stored")?.textContent) || document.querySelector("#program-run")?.disabled, null, { timeout: 10_000 });
    const joints = () => attr(page, "#program-device", "data-joints");
    const first = await joints();
    await page.waitForFunction((was) => document.querySelector("#program-device")?.getAttribute("data-joints") !== was, first, { timeout: 10_000 });
    await page.keyboard.press("Escape");
    await page.waitForSelector("#link-resume:not([hidden])", { timeout: 5_000 });
    await page.waitForTimeout(300);
    const stopped = await joints();
    await page.waitForTimeout(1000);
    assert.equal(await joints(), stopped, "nothing moves after Stop");
    assert.ok(!(await page.isDisabled("#program-run")), "the stored program can be run again");
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("stores a program in firmware-sim through Web Serial, still there after a power cycle", async () => {
    const storage = join(dir, "sim-flash.bin");
    let sim = await startSim(["--storage", storage]);
    let bridged = await openBridged(open, sim);
    try {
      await bridged.page.click("#link-connect");
      await bridged.page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
      await openPanel(bridged.page);
      await bridged.page.selectOption("#program-example", "square");
      await bridged.page.click("#program-open-example");
      await bridged.page.click("#program-store");
      await bridged.page.waitForFunction(() => /^Stored on the arm: “square on the table”, 7 waypoints/.test(document.querySelector("#program-onboard-result")?.textContent), null, { timeout: 30_000 });
      assert.deepEqual(bridged.problems, []);
    } finally {
      await bridged.close();
      await sim.stop();
    }
    // Power cycle: a new simulator on the same flash, a fresh page.
    sim = await startSim(["--storage", storage]);
    bridged = await openBridged(open, sim);
    try {
      await bridged.page.click("#link-connect");
      await bridged.page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
      await openPanel(bridged.page);
      await bridged.page.waitForFunction(() => /stores “square on the table”: 7 waypoints/.test(document.querySelector("#program-onboard-stored")?.textContent), null, { timeout: 10_000 });
      assert.deepEqual(bridged.problems, []);
    } finally {
      await bridged.close();
      await sim.stop();
    }
  });
});
