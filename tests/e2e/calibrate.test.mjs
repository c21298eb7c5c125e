// The lab's error model and calibration end to end, in the shipped page. Rows "measured" on an
// arm whose joints land a known offset away from what was commanded (made with the reachlab CLI:
// its IK for the commanded joints, its FK of the offset joints for the tips) are imported; the
// fit recovers the offsets, as `reachlab calibrate` does on the same file; Figure 3 carries the
// error model's band; "Use in the page" puts the corrected arm in (saved, exported); and against
// firmware-sim with a flash record, "Write to the arm" stores the zero pulses, read back, kept
// across a power cycle — while an arm the rows were not measured on is refused and nothing moves.

import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { openBridged, startSim } from "./lib/bridge.mjs";
import { launch, pageUrl, requireEnv } from "./lib/browser.mjs";

/** The offsets the "real" arm has (actual joint = commanded + offset), base first (°). */
const OFFSETS = [1.5, -2.0, 2.5, -1.0];

let browser;
let dir;
let csv;

const cli = (args) => JSON.parse(execFileSync(requireEnv("REACHLAB_CLI"), ["--json", ...args], { encoding: "utf8" }));

/** A data set of targets spread over x, y and z, measured on the offset arm. */
function measuredCsv() {
  const lines = ["no,target_x_cm,target_y_cm,target_z_cm,actual_x_cm,actual_y_cm,actual_z_cm,j1_deg,j2_deg,j3_deg,j4_deg"];
  let no = 0;
  for (const x of [10, 16, 22, 27]) {
    for (const y of [-9, 0, 8]) {
      for (const z of [5, 16]) {
        let solved;
        try {
          solved = cli(["solve", String(x), String(y), String(z)]);
        } catch {
          continue; // out of reach: not a row
        }
        const j = solved.joints_deg;
        const landed = cli(["fk", ...j.map((d, i) => String(d + OFFSETS[i]))]).tip_cm;
        no += 1;
        lines.push([no, x, y, z, ...landed.map((v) => v.toFixed(3)), ...j.map((v) => v.toFixed(4))].join(","));
      }
    }
  }
  assert.ok(no >= 16, `only ${no} targets reachable`);
  return lines.join("\n") + "\n";
}

before(async () => {
  browser = await launch();
  dir = mkdtempSync(join(tmpdir(), "reachlab-calibrate-"));
  csv = join(dir, "offset-arm.csv");
  writeFileSync(csv, measuredCsv());
});

after(async () => {
  await browser?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

async function open({ init } = {}) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 1600 }, acceptDownloads: true });
  const page = await context.newPage();
  const problems = [];
  page.on("pageerror", (e) => problems.push(`uncaught: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") problems.push(`console.error: ${m.text()}`);
  });
  if (init) await init(page);
  await page.goto(pageUrl(), { waitUntil: "load" });
  await page.waitForSelector("#lab-details summary", { timeout: 15_000 });
  return { context, page, problems };
}

/** Opens the lab and imports the data set (replacing what is there). */
async function importRows(page) {
  if (!(await page.isVisible("#lab-body"))) {
    await page.click("#lab-details summary");
    await page.waitForSelector("#lab-body", { timeout: 15_000 });
  }
  await page.setInputFiles("#lab-import", csv);
  await page.waitForFunction(() => /Imported \d+ row/.test(document.querySelector("#lab-notice").textContent));
}

/** The fitted parameters as { name: value }. */
async function fitted(page) {
  return page.evaluate(() => {
    const out = {};
    for (const tr of document.querySelectorAll("#lab-cal-parameters tbody tr")) {
      out[tr.querySelector("th").textContent] = parseFloat(tr.querySelector("td").textContent);
    }
    return out;
  });
}

const cm = async (page, sel) => parseFloat(await page.textContent(sel));

async function download(page, selector) {
  const [d] = await Promise.all([page.waitForEvent("download"), page.click(selector)]);
  return readFileSync(await d.path(), "utf8");
}

describe("the error model and calibration in the lab", () => {
  it("fits the offsets the CLI fits, draws the predicted band, and uses the corrected arm", async () => {
    const { context, page, problems } = await open();
    await importRows(page);

    // Figure 3 with the error model's band: one bar per row behind the points, counted in the
    // legend; off, and the bars go.
    await page.click("#lab-figure-reach");
    const rows = await page.locator("#lab-rows tbody tr").count();
    assert.ok(await page.isChecked("#lab-predicted"), "the band is on by default");
    await page.waitForFunction(() => /rows inside/.test(document.querySelector("#lab-figure").textContent));
    const bars = () => page.locator('#lab-figure svg rect[fill="#17BECF"]').count();
    assert.equal(await bars(), rows + 1, "a bar per row and the legend's swatch");
    assert.match(await page.textContent("#lab-figure"), new RegExp(`\\d+ of ${rows} rows inside`));
    await page.uncheck("#lab-predicted");
    assert.equal(await bars(), 0);
    await page.check("#lab-predicted");
    assert.equal(await bars(), rows + 1);

    // The fit, offsets only (sag and lengths off): the offsets come back.
    await page.uncheck("#lab-cal-sag");
    await page.uncheck("#lab-cal-lengths");
    await page.click("#lab-cal-fit");
    await page.waitForSelector("#lab-cal-parameters");
    const got = await fitted(page);
    const names = ["base offset", "shoulder offset", "elbow offset", "wrist pitch offset"];
    names.forEach((name, i) => assert.ok(Math.abs(got[name] - OFFSETS[i]) < 0.05, `${name}: ${got[name]} vs ${OFFSETS[i]}`));
    assert.ok((await cm(page, "#lab-cal-before")) > 0.3, `the offsets move the tip: ${await page.textContent("#lab-cal-before")}`);
    assert.ok((await cm(page, "#lab-cal-after")) < 0.05, await page.textContent("#lab-cal-after"));
    assert.ok((await cm(page, "#lab-cal-cv")) < 0.05, "the fit carries over to rows left out");

    // The same numbers as the CLI on the file the page exports.
    const exported = join(dir, "exported.csv");
    writeFileSync(exported, await download(page, "#lab-export"));
    const json = cli(["calibrate", exported, "--no-sag", "--no-lengths"]);
    json.offsets_deg.forEach((o, i) => assert.ok(Math.abs(o - got[names[i]]) < 0.01, `${names[i]}: CLI ${o}, page ${got[names[i]]}`));

    // Use in the page: the arm's zero pulses carry the offsets (exported and kept over a reload).
    const before = JSON.parse(await download(page, "#arm-export"));
    const saved = JSON.parse(await download(page, "#lab-cal-download"));
    await page.click("#lab-cal-use");
    assert.match(await page.textContent("#lab-cal-note"), /now carries the calibration/);
    const afterUse = JSON.parse(await download(page, "#arm-export"));
    const joints = ["base", "shoulder", "elbow", "wrist_pitch"];
    joints.forEach((j, i) => {
      const s = before[j].servo;
      const want = s.pulse_at_zero_us - (s.reversed ? -1 : 1) * s.us_per_deg * OFFSETS[i];
      assert.ok(Math.abs(afterUse[j].servo.pulse_at_zero_us - want) < 0.2, `${j}: ${afterUse[j].servo.pulse_at_zero_us} vs ${want}`);
    });
    assert.deepEqual(saved, afterUse, "the saved arm file is the arm now in use");
    // The fit was made on the old arm: it is withdrawn (fit again to see what is left).
    assert.equal(await page.locator("#lab-cal-parameters").count(), 0, "a fit on the old arm is withdrawn");
    await page.reload({ waitUntil: "load" });
    await page.waitForSelector("#arm-export");
    const reloaded = JSON.parse(await download(page, "#arm-export"));
    assert.equal(reloaded.base.servo.pulse_at_zero_us, afterUse.base.servo.pulse_at_zero_us, "kept over a reload");
    assert.deepEqual(problems, []);
    await context.close();
  });

  it("writes the calibration to a USB arm, read back and kept across a power cycle; refuses another arm", async () => {
    const storage = join(dir, "flash-record.bin");
    const sim = await startSim(["--storage", storage]);
    let bridged = await openBridged(open, sim);
    let { page } = bridged;
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    await importRows(page);
    await page.uncheck("#lab-cal-sag");
    await page.uncheck("#lab-cal-lengths");
    await page.click("#lab-cal-fit");
    await page.waitForSelector("#lab-cal-parameters");
    const got = await fitted(page);

    // A page arm other than the device's: refused, and nothing is stored.
    await page.fill("#arm-l2", "13");
    await page.dispatchEvent("#arm-l2", "change");
    await page.waitForFunction(() => !document.querySelector("#lab-cal-parameters"));
    await page.click("#lab-cal-fit");
    await page.waitForSelector("#lab-cal-parameters");
    await page.click("#lab-cal-write");
    await page.waitForFunction(() => /differ from the page's arm/.test(document.querySelector("#lab-cal-note").textContent));

    // Back to the device's arm: the write goes through and is read back.
    await page.fill("#arm-l2", "12");
    await page.dispatchEvent("#arm-l2", "change");
    await page.waitForFunction(() => !document.querySelector("#lab-cal-parameters"));
    await page.click("#lab-cal-fit");
    await page.waitForSelector("#lab-cal-parameters");
    await page.click("#lab-cal-write");
    await page.waitForFunction(() => /Written to the arm and read back/.test(document.querySelector("#lab-cal-note").textContent), null, {
      timeout: 15_000,
    });

    // Power-cycle the simulator: its own configuration has the shifted zero pulses.
    await bridged.close();
    await sim.stop();
    const again = await startSim(["--storage", storage]);
    bridged = await openBridged(open, again);
    page = bridged.page;
    await page.click("#link-connect");
    await page.waitForSelector('#link-phase[data-phase="connected"]', { timeout: 10_000 });
    await page.click("#setup summary");
    for (const id of ["#setup-check-supply", "#setup-check-ground", "#setup-check-park"]) {
      await page.check(id);
    }
    await page.waitForFunction(() => document.querySelector("#setup-zero")?.value !== "", null, { timeout: 10_000 });
    const zero = Number(await page.inputValue("#setup-zero"));
    assert.equal(zero, Math.round(1500 - 11.111 * got["base offset"]), `base zero pulse ${zero}`);
    // Only the fit's write reached the flash: the lengths are the device's own, not the refused
    // page arm's, and the other joints' zero pulses moved by their own offsets.
    const device = JSON.parse(await download(page, "#setup-export"));
    assert.equal(device.l2_cm, 12);
    const joints = ["base", "shoulder", "elbow", "wrist_pitch"];
    const factory = [1500, 500, 1500, 1500];
    joints.forEach((j, i) => {
      const want = Math.round(factory[i] - 11.111 * got[`${j.replace("_", " ")} offset`]);
      assert.equal(device[j].servo.pulse_at_zero_us, want, `${j} zero pulse`);
    });
    assert.deepEqual(bridged.problems, []);
    await bridged.close();
    await again.stop();
  });
});
