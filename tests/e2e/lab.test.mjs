// The accuracy lab end to end, in the shipped page: its chunk loads on the first opening; an
// experiment runs on the virtual arm (Go, the arm moves and settles, its tip taken); actual
// positions typed in change the tables and the figures; a bad value is refused and the next good
// one lands; the summary is the one `reachlab stats` prints for the file the page exports; export
// → import → export gives the same bytes; a file with bad rows loads its good ones and names the
// bad ones' line and column; the figures download as SVG and PNG; a reload keeps every row.

import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, pageUrl, requireEnv } from "./lib/browser.mjs";
import { decodePng } from "./lib/png.mjs";

let browser;
let dir;

before(async () => {
  browser = await launch();
  dir = mkdtempSync(join(tmpdir(), "reachlab-lab-"));
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

/** The lab body's own wasm chunk (`#[lazy(accuracy_lab)]`, app/src/ui/lab.rs). */
const labChunk = (requests) =>
  requests.filter((u) => /\/pkg\/split_accuracy_lab_[^/]*\.wasm$/.test(new URL(u).pathname));

async function openPage(context) {
  const page = await context.newPage();
  const problems = [];
  const requests = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  page.on("request", (r) => requests.push(r.url()));
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#lab-details summary", { timeout: 15_000 });
  return { page, problems, requests };
}

/** Opens the lab and waits for its body. */
async function openLab(page) {
  await page.click("#lab-details summary");
  await page.waitForSelector("#lab-body", { timeout: 15_000 });
}

const rowCount = (page) => page.locator("#lab-rows tbody tr").count();
const notice = (page) => page.textContent("#lab-notice");
const circles = (page) => page.locator("#lab-figure svg circle").count();

/** The summary table as numbers: { class: [n, mean, std, max, success %] }. */
async function summary(page) {
  return page.evaluate(() => {
    const out = {};
    for (const tr of document.querySelectorAll("#lab-summary tbody tr")) {
      const cells = [...tr.querySelectorAll("td")].map((td) => parseFloat(td.textContent));
      out[tr.dataset.class] = cells;
    }
    return out;
  });
}

/** Types a measured position into a row's three boxes and keeps it with Enter. */
async function typeActual(page, no, [x, y, z]) {
  await page.fill(`#lab-actual-${no}-x`, String(x));
  await page.fill(`#lab-actual-${no}-y`, String(y));
  await page.fill(`#lab-actual-${no}-z`, String(z));
  await page.press(`#lab-actual-${no}-z`, "Enter");
}

async function download(page, selector) {
  const [d] = await Promise.all([page.waitForEvent("download"), page.click(selector)]);
  const path = join(dir, d.suggestedFilename());
  await d.saveAs(path);
  return { name: d.suggestedFilename(), path, bytes: readFileSync(path) };
}

// The paper's Table I, as the repository keeps it.
const TABLE_I = readFileSync(new URL("../data/table1-target-vs-actual.csv", import.meta.url), "utf8")
  .trim()
  .split("\n")
  .slice(1)
  .map((l) => l.split(",").map(Number));

describe("the accuracy lab", () => {
  it("runs the paper's experiment on the virtual arm, with tables, figures, files and a reload", async () => {
    const context = await browser.newContext({ viewport: { width: 1280, height: 1600 }, acceptDownloads: true });
    const { page, problems, requests } = await openPage(context);
    assert.deepEqual(labChunk(requests), [], "the lab's chunk waits for the lab to be opened");
    await openLab(page);
    assert.equal(labChunk(requests).length, 1, "opening the lab fetched its chunk once");
    assert.equal(await rowCount(page), 0);

    // Connect the virtual arm (the default device) and plan the paper's ten targets.
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    await page.click("#lab-plan-paper");
    assert.equal(await rowCount(page), 10);
    assert.equal(await circles(page), 10, "Fig. 2 shows ten targets and nothing measured");
    assert.match(await page.textContent("#lab-unmeasured"), /10 row\(s\) without a measured position/);

    // Before a run a row shows the joints it would be sent (the IK solution, marked as such).
    assert.ok(await page.locator("#lab-row-3 .lab-joints.solved").count(), "not sent yet: the IK solution");
    // Row 3 on the arm: the page's target goes there, the arm moves and settles.
    await page.click('#lab-row-3 .lab-go');
    assert.equal(await page.inputValue("#target-x"), "10");
    assert.equal(await page.inputValue("#target-z"), "30");
    await page.waitForSelector('#lab-run-state[data-state="arrived"]', { timeout: 15_000 });
    assert.match(await notice(page), /Row 3: the arm is there and has settled/);
    const joints = (await page.textContent("#lab-row-3 .lab-joints")).trim().split(/\s+/).map(Number);
    assert.equal(joints.length, 4, "the joints sent are recorded");
    assert.equal(await page.locator("#lab-row-3 .lab-joints.solved").count(), 0, "sent, no longer a prediction");
    assert.ok(joints.every(Number.isFinite));
    // The virtual arm's tip, by forward kinematics of what it reports: within its centidegree
    // steps of the target.
    await page.click('#lab-row-3 .lab-take');
    const err3 = parseFloat(await page.textContent("#lab-row-3 .lab-error"));
    assert.ok(err3 < 0.05, `the virtual arm lands on the target (error ${err3} cm)`);
    assert.equal(await circles(page), 11);

    // A bad value: refused, nothing changes; the next good value lands.
    await typeActual(page, 5, ["abc", "-7", "26"]);
    assert.match(await notice(page), /Row 5: actual_x_cm = "abc" is not a number.*unchanged/);
    assert.equal((await page.textContent("#lab-row-5 .lab-error")).trim(), "—");
    await typeActual(page, 5, ["6", "-7", "NaN"]);
    assert.match(await notice(page), /not a finite number/);
    assert.equal(await circles(page), 11, "the figure did not change");
    // Box by box is no edit: a row is kept when focus leaves it (or on Enter).
    await page.fill("#lab-actual-5-z", "26");
    assert.equal(await circles(page), 11, "nothing kept while the row is being typed in");
    await page.focus("#lab-add-x");
    assert.equal(await circles(page), 12, "kept on leaving the row");
    assert.equal((await page.textContent("#lab-row-5 .lab-error")).trim(), "4.58");

    // The paper's measurements typed in: the paper's Table II and the summary follow.
    for (const [no, , , , ax, ay, az] of TABLE_I) await typeActual(page, no, [ax, ay, az]);
    assert.equal(await circles(page), 20, "a target and an actual per row");
    assert.equal((await page.textContent("#lab-row-3 .lab-error")).trim(), "8.06");
    assert.equal((await page.textContent("#lab-row-9 .lab-error")).trim(), "9.49");
    const s = await summary(page);
    assert.deepEqual(s.overall, [10, 6.23, 3.19, 9.49, 10]);
    assert.deepEqual(s.vertical, [2, 1.5, 2.12, 3, 50]);
    assert.deepEqual(s.moderate, [3, 5, 1.03, 6.16, 0]);
    assert.deepEqual(s.extended, [5, 8.86, 0.55, 9.49, 0]);

    // Thresholds: a bad one is refused and the table keeps the last good ones; a good one applies.
    await page.fill("#lab-tolerance", "-1");
    assert.match(await page.textContent("#lab-thresholds-error"), /tolerance is not a distance/);
    assert.deepEqual((await summary(page)).overall, [10, 6.23, 3.19, 9.49, 10]);
    await page.fill("#lab-tolerance", "5");
    assert.ok(await page.isHidden("#lab-thresholds-error"));
    assert.equal((await summary(page)).overall[4], 40, "4 of 10 within 5 cm");

    // The same numbers from `reachlab stats` on the file the page exports.
    const first = await download(page, "#lab-export");
    assert.equal(first.name, "reachlab-experiment.csv");
    const text = first.bytes.toString("utf8");
    assert.ok(text.startsWith("# reachlab experiment, version 1\n"), text);
    assert.match(text.split("\n")[1], /j1_deg,j2_deg,j3_deg,j4_deg$/, "the joints sent are in the file");
    const cli = JSON.parse(
      execFileSync(requireEnv("REACHLAB_CLI"), ["--json", "stats", first.path, "--tolerance", "5"], {
        encoding: "utf8",
      }),
    );
    const cm = (v) => Math.round(v * 100) / 100;
    const page5 = await summary(page);
    for (const [name, want] of [["overall", cli.overall], ...Object.entries(cli.by_class)]) {
      assert.deepEqual(
        page5[name],
        [want.n, cm(want.mean_cm), cm(want.std_cm), cm(want.max_cm), Math.round(want.success_rate * 1000) / 10],
        name,
      );
    }

    const shots = process.env.REACHLAB_SCREENSHOTS;
    if (shots) await page.locator("#lab").screenshot({ path: join(shots, "lab.png") });

    // Figures: Fig. 3 with its trend; the value under the pointer; SVG and PNG.
    await page.click("#lab-figure-reach");
    assert.equal(await circles(page), 10);
    assert.match(await page.textContent("#lab-figure"), /R² = 0\.910 \(n = 10\)/);
    await page.locator("#lab-figure").scrollIntoViewIfNeeded();
    const dot = await page.locator("#lab-figure svg circle").nth(2).boundingBox();
    await page.mouse.move(dot.x + dot.width / 2 + 20, dot.y + dot.height / 2 + 20);
    await page.mouse.move(dot.x + dot.width / 2, dot.y + dot.height / 2, { steps: 4 });
    // The row, and the error model's band for it (on by default; its numbers are the model's,
    // checked in ik-core and in calibrate.test.mjs).
    const want = /^row 3: reach 10\.00 cm, error 8\.06 cm \(extended\); predicted \d\.\d\d-\d\.\d\d cm, median \d\.\d\d$/;
    await page
      .waitForFunction((w) => new RegExp(w).test(document.querySelector("#lab-pointer").textContent), want.source, { timeout: 5_000 })
      .catch(() => {});
    assert.match(await page.textContent("#lab-pointer"), want);
    const svg = await download(page, "#lab-figure-svg");
    assert.equal(svg.name, "reachlab-reach.svg");
    assert.ok(svg.bytes.toString("utf8").startsWith("<svg"));
    assert.equal((svg.bytes.toString("utf8").match(/<circle/g) ?? []).length, 10);
    const png = await download(page, "#lab-figure-png");
    assert.equal(png.name, "reachlab-reach.png");
    const image = decodePng(png.bytes);
    assert.deepEqual([image.width, image.height], [1800, 1200]);
    await page.click("#lab-figure-axes");
    assert.equal(await page.locator("#lab-figure svg rect").count() >= 30, true);
    assert.match(await page.textContent("#lab-figure"), /z: RMS 6\.31 cm/);

    // Export → import → export: the same bytes.
    await page.setInputFiles("#lab-import", first.path);
    await page.waitForFunction(() => /Imported 10 row/.test(document.querySelector("#lab-notice").textContent));
    assert.equal(await rowCount(page), 10, "replaced, not appended");
    const second = await download(page, "#lab-export");
    assert.ok(second.bytes.equals(first.bytes), "export → import → export changed the file");

    // A file with bad rows: the good rows load (appended), the bad ones are named by line and column.
    const bad = join(dir, "bad.csv");
    writeFileSync(
      bad,
      "no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm\n" +
        "11,12,0,20,12.5,0,19\n" +
        "12,abc,0,20,,,\n" +
        "13,5,5,20,5,5,1e40\n" +
        "14,8,-3,22,,,\n",
    );
    await page.uncheck("#lab-import-replace");
    await page.setInputFiles("#lab-import", bad);
    await page.waitForFunction(() => /left out/.test(document.querySelector("#lab-notice").textContent));
    const said = await notice(page);
    assert.match(said, /Imported 2 row\(s\) from bad\.csv; 2 row\(s\) were left out/);
    assert.match(said, /line 3, column 2/);
    assert.match(said, /line 4, column 7/);
    assert.equal(await rowCount(page), 12);

    // Delete and undo.
    await page.click('#lab-row-14 .lab-delete');
    assert.equal(await rowCount(page), 11);
    await page.click("#lab-undo");
    assert.equal(await rowCount(page), 12);
    assert.match(await notice(page), /Undid deleting a row/);

    // A reload keeps every row, typed and imported.
    await page.reload({ waitUntil: "load" });
    await page.waitForSelector("#lab-details summary");
    await openLab(page);
    assert.equal(await rowCount(page), 12);
    assert.equal((await page.textContent("#lab-row-9 .lab-error")).trim(), "9.49");
    assert.equal(await page.inputValue("#lab-tolerance"), "5", "the thresholds are kept too");
    assert.equal((await summary(page)).overall[0], 11, "eleven rows measured");

    assert.deepEqual(problems, []);
    await context.close();
  });

  it("plans a grid of what the arm reaches, and refuses a grid it cannot", async () => {
    const context = await browser.newContext({ viewport: { width: 1280, height: 1400 } });
    const { page, problems } = await openPage(context);
    await openLab(page);
    await page.click("#lab-plan-grid");
    // (5, 0, 20) needs a wrist pitch of -143.8°, beyond the wrist's ±90° (`reachlab solve 5 0 20`).
    assert.equal(await rowCount(page), 8, "the default 3 × 3 grid less the one point out of reach");
    assert.match(await notice(page), /Planned 8 grid targets \(1 of the grid's points are out of reach and left out\)\./);
    // Without an arm, Go moves the page's view only, and says so.
    await page.click('#lab-row-5 .lab-go');
    assert.match(await notice(page), /Connect an arm/);
    assert.equal(await page.getAttribute("#lab-run-state", "data-state"), "no-arm");
    for (const [id, v] of [["#lab-grid-x0", "80"], ["#lab-grid-x1", "90"]]) await page.fill(id, v);
    await page.click("#lab-plan-grid");
    assert.match(await notice(page), /none of the grid's 9 points is within the arm's reach/);
    assert.equal(await rowCount(page), 8, "nothing added");
    await page.fill("#lab-grid-nx", "x");
    await page.click("#lab-plan-grid");
    assert.match(await notice(page), /the grid has 0 points/);
    // The next good plan still lands.
    await page.fill("#lab-grid-x0", "5");
    await page.fill("#lab-grid-x1", "15");
    await page.fill("#lab-grid-nx", "2");
    await page.click("#lab-plan-grid");
    assert.equal(await rowCount(page), 13, "five of the 2 × 3 points are within reach");
    assert.deepEqual(problems, []);
    await context.close();
  });
});
