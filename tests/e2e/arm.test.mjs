// The arm panel: editing the arm changes what it reaches and how it reaches it; bad values are
// refused with ik-core's reason; reset, the copy kept in the browser, export and import.
//
// Expected numbers, files and reasons come from the fixture xtask writes by calling ik-core on the
// host (xtask/src/fixture.rs, `arm_panel`); nothing here hard-codes a number of the arm.

import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, loadFixture, requireEnv } from "./lib/browser.mjs";
import { assertNumber, assertShows, open as openPage, read, settle } from "./lib/page.mjs";

/** An arm file of the first format (version 0: no `version` field), as `reachlab arm` printed it
 * before there were versions; ik-core's, the CLI's and the page's host tests read it too. */
const V0_FILE = readFileSync(new URL("../data/arm-v0.json", import.meta.url), "utf8");

const caseNamed = loadFixture();
const panel = JSON.parse(readFileSync(requireEnv("REACHLAB_FIXTURE"), "utf8")).arm_panel;
const paperFile = JSON.parse(panel.paper_file);
const edited = panel.edited;
/** Where the page keeps the arm (app/src/arm_edit.rs). */
const STORAGE_KEY = "reachlab.arm";
// The boxes show at most two decimals.
const BOX_TOLERANCE = 0.005 + 1e-3;
// The tip and its distance to the target show two decimals.
const CM_TOLERANCE = 0.005 + 1e-3;
// The device reports whole microseconds of joints sent in centidegrees (link.test.mjs).
const DEVICE_US_TOLERANCE = 1;

/** Each number box of the panel, and where the arm file keeps its value. */
const BOXES = [
  ["arm-base-height", (f) => f.base_height_cm],
  ["arm-l1", (f) => f.l1_cm],
  ["arm-l2", (f) => f.l2_cm],
  ["arm-l3", (f) => f.l3_cm],
  ...["base", "shoulder", "elbow", "wrist_pitch"].flatMap((joint) => {
    const id = joint.replace("_", "-");
    return [
      [`arm-${id}-min`, (f) => f[joint].min_deg],
      [`arm-${id}-max`, (f) => f[joint].max_deg],
    ];
  }),
];

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

const open = (options) => openPage(browser, options);

/** The workspace maps' reachable cells: vertical, horizontal. */
async function reachable(page) {
  return (await page.getAttribute("#workspace", "data-reachable")).split(" ").map(Number);
}

const saved = (page) => page.evaluate((key) => localStorage.getItem(key), STORAGE_KEY);

/** Every box shows the arm file's value. */
async function assertBoxes(page, file, what) {
  for (const [id, value] of BOXES) {
    assertNumber(
      Number(await page.inputValue(`#${id}`)).toFixed(2),
      2,
      value(file),
      BOX_TOLERANCE,
      `${what}: #${id}`,
    );
  }
}

/**
 * Imports a file through the panel's file input and waits for its verdict: a message other than
 * the one shown before (each import in these specs gets a different one).
 */
async function importFile(page, name, text) {
  const before = await page.textContent("#arm-message");
  await page.setInputFiles("#arm-import", { name, mimeType: "application/json", buffer: Buffer.from(text) });
  await page.waitForFunction(
    (before) => {
      const message = document.querySelector("#arm-message");
      return message?.dataset.tone !== "none" && message.textContent !== before;
    },
    before,
    { timeout: 10_000 },
  );
  await settle(page);
  return {
    tone: await page.getAttribute("#arm-message", "data-tone"),
    text: (await page.textContent("#arm-message")).trim(),
  };
}

/**
 * Puts the edited arm in use (and so in storage), so that "unchanged" after a refused import is
 * not the paper's arm by default; returns a check that the arm in use, the boxes and the saved
 * copy are still that arm.
 */
async function editedArmInUse(page) {
  await page.fill("#arm-l1", edited.l1_cm);
  await settle(page);
  assert.equal(await saved(page), edited.file);
  assertShows(await read(page), edited.case);
  const shown = await read(page);
  return async (what) => {
    assert.deepEqual(await read(page), shown, `${what}: the readouts keep the arm in use`);
    await assertBoxes(page, JSON.parse(edited.file), what);
    assert.equal(await saved(page), edited.file, `${what}: the saved arm is unchanged`);
  };
}

/** The paper's arm file with `json` as the upper arm's value. */
function withL1(json) {
  const file = panel.paper_file.replace(/"l1_cm": [^,\n]+/, `"l1_cm": ${json}`);
  assert.notEqual(file, panel.paper_file);
  return file;
}

/** Waits (bounded) until the device's reported lengths (`#device-arm`) are the arm file's. */
async function assertDeviceLengths(page, file, what) {
  const want = [file.base_height_cm, file.l1_cm, file.l2_cm, file.l3_cm];
  const lengths = () =>
    page.evaluate(() => {
      const shown = document.querySelector("#device-arm")?.textContent ?? "";
      return ["d0", "L1", "L2", "L3"].map((k) => Number(new RegExp(`${k} (\\S+)`).exec(shown)?.[1]));
    });
  const t0 = Date.now();
  let got = await lengths();
  while (!got.every((g, k) => Math.abs(g - want[k]) <= BOX_TOLERANCE)) {
    if (Date.now() - t0 > 15_000) {
      assert.fail(
        `${what}: the device reports d0, L1, L2, L3 = ${JSON.stringify(got)} cm, the arm is ${JSON.stringify(want)}`,
      );
    }
    await page.waitForTimeout(50);
    got = await lengths();
  }
}

describe("arm panel", () => {
  it("has a labelled box and slider for every length and limit, showing the paper's arm", async () => {
    const { page, problems } = await open();
    for (const label of ["Base height d0 (cm)", "Upper arm L1 (cm)", "Forearm L2 (cm)", "Hand L3 (cm)"]) {
      assert.equal(await page.getByLabel(label, { exact: true }).count(), 1, `one box labelled ${label}`);
      assert.equal(await page.getByLabel(`${label} slider`, { exact: true }).count(), 1, `${label} slider`);
    }
    for (const joint of ["Base", "Shoulder", "Elbow", "Wrist pitch"]) {
      for (const end of ["min", "max"]) {
        const label = `${joint} ${end} (°)`;
        assert.equal(await page.getByLabel(label, { exact: true }).count(), 1, `one box labelled ${label}`);
      }
    }
    await assertBoxes(page, paperFile, "opening");
    assert.equal(await saved(page), null, "opening the page saves nothing");
    assert.ok(await page.isHidden("#arm-message"), "no message on a fresh browser");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("dragging the upper arm's slider changes the workspace and ik-core's joints", async () => {
    const { page, problems } = await open();
    assertShows(await read(page), caseNamed("default"));
    const before = await reachable(page);
    const dots = await page.getAttribute("#envelope-toggle", "data-dots");
    await page.fill("#arm-l1-range", edited.l1_cm);
    await settle(page);
    assert.equal(await page.inputValue("#arm-l1"), edited.l1_cm, "the box follows the slider");
    const after = await reachable(page);
    // A longer upper arm reaches further: more of both sections.
    assert.ok(after[0] > before[0], `side section: ${after[0]} cells reachable, ${before[0]} before`);
    assert.ok(after[1] > before[1], `top section: ${after[1]} cells reachable, ${before[1]} before`);
    // The 3D view's envelope is the new arm's too.
    assert.notEqual(await page.getAttribute("#envelope-toggle", "data-dots"), dots, "the envelope was recomputed");
    // The readouts re-solve the same target on the new arm, as ik-core does.
    assertShows(await read(page), edited.case);
    const tip = (await page.textContent("#tip")).split(",").map(Number);
    tip.forEach((v, k) => assertNumber(v.toFixed(2), 2, edited.case.expected.tip_cm[k], CM_TOLERANCE, `tip ${k}`));
    assertNumber(await page.textContent("#tip-distance"), 2, 0, CM_TOLERANCE, "tip to target");
    // Saved at once, as the file the CLI reads.
    assert.equal(await saved(page), edited.file);
    await page.locator("#arm-panel").screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "arm-panel.png") });
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("keeps every keystroke while a number is typed", async () => {
    const { page, problems } = await open();
    // Half of each range, typed key by key: "-" and "12." are not numbers yet, and must stay.
    const typed = [
      ["arm-base-min", String(paperFile.base.min_deg / 2)],
      ["arm-l1", `${paperFile.l1_cm + 0.5}`],
    ];
    for (const [id, text] of typed) {
      await page.click(`#${id}`, { clickCount: 3 });
      await page.keyboard.press("Backspace");
      await page.keyboard.type(text);
      await settle(page);
      assert.equal(await page.inputValue(`#${id}`), text, `#${id} shows what was typed`);
      assert.equal(Number(await page.inputValue(`#${id}-range`)), Number(text), `#${id}'s slider follows`);
      assert.equal(await page.getAttribute(`#${id}`, "aria-invalid"), "false");
    }
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("refuses a value ik-core refuses, says why next to it, and changes nothing", async () => {
    const { page, problems } = await open();
    const shown = await read(page);
    const maps = await reachable(page);
    for (const [i, refused] of panel.refused.entries()) {
      await page.fill(`#${refused.box}`, refused.text);
      await settle(page);
      assert.equal((await page.textContent(`#${refused.error}`)).trim(), refused.message, `#${refused.box} = "${refused.text}"`);
      assert.equal(await page.getAttribute(`#${refused.box}`, "aria-invalid"), "true");
      assert.deepEqual(await read(page), shown, "the readouts keep the last valid arm");
      assert.deepEqual(await reachable(page), maps, "the maps keep the last valid arm");
      assert.equal(await saved(page), null, "nothing is saved");
      if (i === panel.refused.length - 1) {
        await page.locator("#arm-panel").screenshot({
          path: join(requireEnv("REACHLAB_SCREENSHOTS"), "arm-panel-refused.png"),
        });
      }
      // Put the paper's value back: the reason goes.
      const [, value] = BOXES.find(([id]) => id === refused.box);
      await page.fill(`#${refused.box}`, String(value(paperFile)));
      await settle(page);
      assert.equal((await page.textContent(`#${refused.error}`)).trim(), "");
      assert.equal(await page.getAttribute(`#${refused.box}`, "aria-invalid"), "false");
    }
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("resets to the paper's arm", async () => {
    const { page, problems } = await open();
    const maps = await reachable(page);
    await page.fill("#arm-l1", edited.l1_cm);
    await page.fill("#arm-elbow-max-range", String(paperFile.elbow.max_deg / 2));
    await settle(page);
    assert.notDeepEqual(await reachable(page), maps);
    await page.click("#arm-reset");
    await settle(page);
    await assertBoxes(page, paperFile, "after reset");
    assertShows(await read(page), caseNamed("default"));
    assert.deepEqual(await reachable(page), maps, "the maps are the paper arm's again");
    assert.equal(await saved(page), panel.paper_file, "the paper's arm is saved");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("keeps the edited arm across a reload", async () => {
    const { page, problems } = await open();
    await page.fill("#arm-l1", edited.l1_cm);
    await settle(page);
    const maps = await reachable(page);
    assert.equal(await saved(page), edited.file);
    await page.reload({ waitUntil: "load" });
    await page.waitForSelector("#status");
    await settle(page);
    await assertBoxes(page, JSON.parse(edited.file), "after reload");
    assertShows(await read(page), edited.case);
    assert.deepEqual(await reachable(page), maps);
    assert.ok(await page.isHidden("#arm-message"));
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("ignores a corrupt saved arm with a notice and opens on the paper's arm", async () => {
    // Runs in the page before its own scripts; the key is STORAGE_KEY's.
    const { page, problems } = await open({
      init: () => localStorage.setItem("reachlab.arm", '{"l1_cm": "long"'),
    });
    assert.equal(await page.getAttribute("#arm-message", "data-tone"), "problem");
    assert.ok(await page.isVisible("#arm-message"));
    const notice = await page.textContent("#arm-message");
    assert.match(notice, /could not be used/);
    assert.match(notice, /paper's arm/);
    await assertBoxes(page, paperFile, "after a corrupt copy");
    assertShows(await read(page), caseNamed("default"));
    // The next change replaces the corrupt copy, and the notice goes.
    await page.fill("#arm-l1", edited.l1_cm);
    await settle(page);
    assert.equal(await saved(page), edited.file);
    assert.ok(await page.isHidden("#arm-message"));
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("exports arm.json as the CLI prints it, and imports it back", async () => {
    const { page, problems } = await open();
    await page.fill("#arm-l1-range", edited.l1_cm);
    await settle(page);
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#arm-export")]);
    assert.equal(download.suggestedFilename(), "arm.json");
    const text = readFileSync(await download.path(), "utf8");
    // Byte for byte what `reachlab arm` prints for this arm, so `reachlab --arm arm.json` reads it.
    assert.equal(text, edited.file);
    assert.equal(await page.getAttribute("#arm-message", "data-tone"), "done");

    await page.click("#arm-reset");
    await settle(page);
    assertShows(await read(page), caseNamed("default"));
    const verdict = await importFile(page, "arm.json", text);
    assert.equal(verdict.tone, "done", verdict.text);
    await assertBoxes(page, JSON.parse(edited.file), "after import");
    assertShows(await read(page), edited.case);
    assert.equal(await saved(page), edited.file);
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("refuses a malformed or unusable file with the reason and keeps the arm", async () => {
    const { page, problems } = await open();
    const shown = await read(page);
    const broken = await importFile(page, "broken.json", panel.paper_file.slice(0, 40));
    assert.equal(broken.tone, "problem");
    assert.match(broken.text, /^Could not import broken\.json: not an arm file: .+ at line \d+ column \d+/);
    assert.match(broken.text, /The arm is unchanged\.$/);
    await assertBoxes(page, paperFile, "after a broken file");
    assert.deepEqual(await read(page), shown);

    const refused = await importFile(page, "refused.json", panel.refused_file.text);
    assert.equal(refused.tone, "problem");
    assert.ok(refused.text.includes(panel.refused_file.message), `"${refused.text}" gives ik-core's reason`);
    assert.deepEqual(await read(page), shown);
    assert.equal(await saved(page), null, "nothing was saved");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("refuses a file over 1 MB before reading it, keeps the arm, and imports a Notepad file next", async () => {
    const { page, problems } = await open();
    const unchanged = await editedArmInUse(page);
    // A 10 MB file whose one value is a 10 MB string: refused for its size, the string unread.
    const huge = withL1(`"${"x".repeat(10_000_000)}"`);
    assert.ok(huge.length > 10_000_000, "the 10 MB string is in the file");
    // A good arm file padded to one byte over 1 MB: refused for its size alone, so the size is
    // checked before the text is parsed.
    const padded = panel.paper_file + " ".repeat(1_000_001 - Buffer.byteLength(panel.paper_file));
    for (const [name, text] of [
      ["huge.json", huge],
      ["padded.json", padded],
    ]) {
      const verdict = await importFile(page, name, text);
      assert.equal(verdict.tone, "problem", verdict.text.slice(0, 200));
      assert.match(
        verdict.text,
        new RegExp(
          `^Could not import ${name.replace(".", "\\.")}: it is ${Buffer.byteLength(text)} bytes, larger than the 1 MB`,
        ),
      );
      assert.match(verdict.text, /The arm is unchanged\.$/);
      assert.ok(verdict.text.length < 300, `a sentence, not the file: ${verdict.text.length} characters`);
      await unchanged(name);
    }
    // Notepad's UTF-8 puts a byte order mark first: the file imports.
    const bom = Buffer.concat([Buffer.from([0xef, 0xbb, 0xbf]), Buffer.from(panel.paper_file)]);
    await page.setInputFiles("#arm-import", { name: "notepad.json", mimeType: "application/json", buffer: bom });
    await page.waitForFunction(() => /notepad/.test(document.querySelector("#arm-message")?.textContent), null, {
      timeout: 10_000,
    });
    await settle(page);
    assert.equal((await page.textContent("#arm-message")).trim(), "Imported notepad.json.");
    assert.equal(await page.getAttribute("#arm-message", "data-tone"), "done");
    await assertBoxes(page, paperFile, "after the Notepad file");
    assertShows(await read(page), caseNamed("default"));
    assert.equal(await saved(page), panel.paper_file, "the imported arm is saved");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("quotes at most one short line of anything from a refused file", async () => {
    const { page, problems } = await open();
    const unchanged = await editedArmInUse(page);
    const longest = (text, char) =>
      Math.max(0, ...(text.match(new RegExp(`${char}+`, "g")) ?? []).map((run) => run.length));
    // A 900 KB string where a number belongs (under the size limit, so it is parsed).
    const value = withL1(`"${"x".repeat(900_000)}"`);
    // An unknown key of two lines, the second 500 KB long.
    const key = panel.paper_file.replace('"l1_cm"', JSON.stringify(`${"k".repeat(30)}\n${"z".repeat(500_000)}`));
    // A file name of 200 characters.
    const longName = `${"n".repeat(195)}.json`;
    for (const [name, text, why] of [
      ["value.json", value, /invalid type: string "x+…", expected f32/],
      ["key.json", key, /unknown field `k{30}…`/],
      [longName, "{", /EOF while parsing/],
    ]) {
      const verdict = await importFile(page, name, text);
      assert.equal(verdict.tone, "problem");
      assert.match(verdict.text, why, verdict.text.slice(0, 300));
      assert.match(verdict.text, /^Could not import .+: not an arm file: .+ at line \d+ column \d+/);
      assert.match(verdict.text, /The arm is unchanged\.$/);
      assert.ok(!verdict.text.includes("\n"), `one line: ${JSON.stringify(verdict.text.slice(0, 300))}`);
      assert.ok(verdict.text.length < 600, `${name.slice(0, 20)}: ${verdict.text.length} characters`);
      for (const char of ["x", "z", "n"]) {
        assert.ok(longest(verdict.text, char) <= 80, `at most 80 characters of the file's "${char}…" shown`);
      }
      assert.equal(longest(verdict.text, "z"), 0, "nothing of the key's second line");
      await unchanged(name.slice(0, 20));
    }
    const verdict = await importFile(page, "arm.json", panel.paper_file);
    assert.equal(verdict.text, "Imported arm.json.");
    assert.equal(await saved(page), panel.paper_file);
    assertShows(await read(page), caseNamed("default"));
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("reads an arm file of an older format version, and refuses a newer one for its version", async () => {
    const { page, problems } = await open();
    const unchanged = await editedArmInUse(page);
    // The version the page writes, as `reachlab arm` does: the paper's file carries it first.
    const current = JSON.parse(panel.paper_file).version;
    assert.ok(Number.isInteger(current) && current >= 1, `version ${current}`);
    assert.match(panel.paper_file, new RegExp(`^\\{\\n  "version": ${current},\\n`));
    // A file of the version after the newest this build reads (a rigid arm, as the paper's, is
    // written in an older one), with a field this page does not know: refused for its version,
    // whether the version comes before that field or, edited by hand, after it.
    const newest = panel.newest_version;
    assert.ok(Number.isInteger(newest) && newest >= current, `newest ${newest}`);
    const newer = newest + 1;
    const withField = panel.paper_file.replace(`"version": ${current}`, '"grip_force_n": 3.0');
    for (const [name, text] of [
      ["newer-first.json", withField.replace("{", `{\n  "version": ${newer},`)],
      ["newer-last.json", withField.replace(/\n\}\n$/, `,\n  "version": ${newer}\n}\n`)],
    ]) {
      assert.notEqual(text, withField, name);
      const verdict = await importFile(page, name, text);
      assert.equal(verdict.tone, "problem");
      assert.equal(
        verdict.text,
        `Could not import ${name}: this arm file is version ${newer}; this reachlab reads up to version ${newest}: update reachlab to read it. The arm is unchanged.`,
      );
      await unchanged(name);
    }
    // Version 0 imports, and is kept in the current version with the same fields.
    assert.ok(!V0_FILE.includes('"version"'));
    const verdict = await importFile(page, "arm-v0.json", V0_FILE);
    assert.equal(verdict.text, "Imported arm-v0.json.");
    assert.equal(verdict.tone, "done");
    await assertBoxes(page, JSON.parse(V0_FILE), "after the version-0 file");
    assert.equal(await saved(page), V0_FILE.replace("{", `{\n  "version": ${current},`));
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("opens on a copy saved in the browser before arm files had versions", async () => {
    const { page, problems } = await open({
      init: `localStorage.setItem(${JSON.stringify(STORAGE_KEY)}, ${JSON.stringify(V0_FILE)});`,
    });
    assert.ok(await page.isHidden("#arm-message"), "no notice: the saved arm was used");
    await assertBoxes(page, JSON.parse(V0_FILE), "opened on the version-0 copy");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("shows the tip's distance to the target, also for the pose kept when out of reach", async () => {
    const { page } = await open();
    assertNumber(await page.textContent("#tip-distance"), 2, 0, CM_TOLERANCE, "reached");
    const tip = caseNamed("default").expected.tip_cm;
    const far = caseNamed("out-of-reach");
    await page.fill("#target-x", far.input.x);
    await settle(page);
    const target = [far.input.x, far.input.y, far.input.z].map(Number);
    const want = Math.hypot(...tip.map((v, k) => v - target[k]));
    assertNumber(await page.textContent("#tip-distance"), 2, want, CM_TOLERANCE, "kept pose to the far target");
    await page.close();
  });

  it("the virtual arm follows the edited arm", async () => {
    const { page, problems } = await open();
    await page.fill("#arm-l1", edited.l1_cm);
    await settle(page);
    await page.click("#link-connect");
    const want = edited.case.expected.pulses_us;
    await page.waitForFunction(
      ({ want, tol }) =>
        want.every((w, i) => {
          const got = Number(document.querySelector(`#device-servo-${i + 1}`)?.textContent);
          return Number.isFinite(got) && Math.abs(got - w) <= tol;
        }),
      { want, tol: DEVICE_US_TOLERANCE },
      { timeout: 15_000 },
    );
    assert.equal((await page.textContent("#link-message")).trim(), "", "the device took the arm");
    // The pulses alone do not show that the device has the edited arm (joints solved on it map to
    // the same pulses whatever lengths the device holds): its own configuration does, as it reports
    // it for a get-config after the set-config frames.
    assert.notEqual(Number(edited.l1_cm), paperFile.l1_cm, "the edit changes L1");
    await assertDeviceLengths(page, JSON.parse(edited.file), "after connecting");
    // A change while connected goes to the device too.
    await page.fill("#arm-l1", String(paperFile.l1_cm));
    await settle(page);
    await assertDeviceLengths(page, paperFile, "after L1 went back");
    await page.click("#link-disconnect");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("fits a tablet and a phone", async () => {
    const dir = requireEnv("REACHLAB_SCREENSHOTS");
    for (const [name, width, height] of [
      ["tablet", 768, 1024],
      ["phone", 390, 844],
    ]) {
      const { page } = await open({ width, height });
      await page.locator("#arm-panel").screenshot({ path: join(dir, `arm-panel-${name}.png`) });
      const overflow = await page.evaluate(() => {
        const p = document.querySelector("#arm-panel").getBoundingClientRect();
        return Math.max(p.right - window.innerWidth, document.documentElement.scrollWidth - window.innerWidth);
      });
      assert.ok(overflow <= 0, `${name}: the panel is ${overflow}px wider than the screen`);
      await page.close();
    }
  });
});
