// Hostile input on the page: a number no arm could use (1e30 cm, a pitch of 1e30°, a joint past
// its limits, an empty box) is refused at its box with a sentence next to it; nothing moves (the
// readouts, the maps and the arm keep the last good value), and the next good value is served.
// No readout ever shows "inf" or "NaN".
//
// Expected numbers come from the fixture ik-core wrote on the host (xtask/src/fixture.rs); the
// bounds are the page's (app/src/state.rs), the same as the CLI's.

import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { after, before, describe, it } from "node:test";

import { launch, loadFixture, requireEnv } from "./lib/browser.mjs";
import {
  DEG_TOLERANCE,
  JOINTS,
  SERVOS,
  assertNumber,
  assertShows,
  enter,
  open as openPage,
  read,
  rendererStarted,
  settle,
} from "./lib/page.mjs";
import { colourCount, decodePng } from "./lib/png.mjs";

const caseNamed = loadFixture();
const fixture = JSON.parse(readFileSync(requireEnv("REACHLAB_FIXTURE"), "utf8"));
const paperFile = JSON.parse(fixture.arm_panel.paper_file);
// The tip shows two decimals, as the joint readouts do: the same tolerance.
const TIP_TOLERANCE = DEG_TOLERANCE;
/** The joint-mode rows: element id part, the arm file's key, the name messages use. */
const JOINT_ROWS = [
  ["base", "base", "base"],
  ["shoulder", "shoulder", "shoulder"],
  ["elbow", "elbow", "elbow"],
  ["wrist-pitch", "wrist_pitch", "wrist pitch"],
];
/** Every element that shows a number of the solution or of joint mode. */
const READOUTS = [
  ...JOINTS.map(([, selector]) => selector),
  ...SERVOS,
  "#branch",
  "#tool-pitch",
  "#tip",
  "#tip-distance",
  "#fk-tip",
  "#status",
];

let browser;

before(async () => {
  browser = await launch();
});

after(async () => {
  await browser?.close();
});

const open = (options) => openPage(browser, options);

/** Everything a refused value must leave alone: the readouts, the tip, the maps, the boxes' sliders. */
async function snapshot(page) {
  return {
    shown: await read(page),
    tip: (await page.textContent("#tip")).trim(),
    distance: (await page.textContent("#tip-distance")).trim(),
    maps: await page.getAttribute("#workspace", "data-reachable"),
    sliders: await page.evaluate(() =>
      [...document.querySelectorAll("input[type=range]")].map((s) => `${s.id}=${s.value}`),
    ),
  };
}

/** No readout shows a number that is not one. */
async function assertNoAbsurd(page, what) {
  const texts = await page.evaluate(
    (ids) => ids.map((id) => [id, document.querySelector(id)?.textContent ?? ""]),
    READOUTS,
  );
  for (const [id, text] of texts) {
    assert.doesNotMatch(text, /\binf\b|infinity|nan/i, `${what}: ${id} shows "${text}"`);
  }
}

const reason = async (page, id) => (await page.textContent(`#${id}-error`)).trim();
const escaped = (text) => text.replace(/[.*+?^${}()|[\]\\]/g, "\\$&");
/** A value as the page's messages write it (app/src/arm_edit.rs `short`): at most two decimals. */
const short = (v) => String(Number(Number(v).toFixed(2)));

describe("hostile input", () => {
  it("refuses a coordinate beyond ±10000 cm or an empty box, keeps the target, and takes the next good one", async () => {
    const { page, problems } = await open();
    const opening = caseNamed("default");
    assertShows(await read(page), opening);
    const unchanged = await snapshot(page);
    for (const [axis, text] of [
      ["x", "1e30"],
      ["y", "1e20"],
      ["z", "-1e39"],
      ["x", "10000.5"],
      ["y", ""],
    ]) {
      const box = `target-${axis}`;
      const AXIS = axis.toUpperCase();
      const what = `${AXIS} = "${text}"`;
      await page.fill(`#${box}`, text);
      await settle(page);
      const said = await reason(page, box);
      if (text === "") {
        assert.match(said, new RegExp(`^Target ${AXIS} is empty or not a number yet; type a number of centimetres\\.`));
      } else {
        assert.match(said, new RegExp(`^Target ${AXIS} = ${escaped(text)} cm is beyond ±10000 cm`), what);
      }
      assert.ok(said.endsWith(`The target stays at ${AXIS} = ${opening.input[axis]} cm.`), `${what}: "${said}"`);
      assert.equal(await page.getAttribute(`#${box}`, "aria-invalid"), "true", what);
      assert.equal(await page.inputValue(`#${box}`), text, `${what}: the box keeps what was typed`);
      // Nothing moved: the readouts (status "Reachable." included), the tip and its distance to
      // the target in use, the maps, every slider.
      assert.deepEqual(await snapshot(page), unchanged, `${what}: nothing moved`);
      await assertNoAbsurd(page, what);

      // The next good value is served, and the reason goes.
      const next = axis === "x" ? caseNamed("x-moved") : opening;
      await page.fill(`#${box}`, next.input[axis]);
      await settle(page);
      assertShows(await read(page), next);
      assert.equal(await reason(page, box), "", `${what}: the reason goes`);
      assert.equal(await page.getAttribute(`#${box}`, "aria-invalid"), "false");
      if (next !== opening) {
        await page.fill(`#${box}`, opening.input[axis]);
        await settle(page);
      }
      assert.deepEqual(await snapshot(page), unchanged, `${what}: back where it was`);
    }
    // The bound itself is a target like any other: out of reach, with a finite distance.
    await page.fill("#target-x", "10000");
    await settle(page);
    assert.equal(await reason(page, "target-x"), "");
    const far = await read(page);
    assert.equal(far.code, "out_of_reach");
    assert.match(far.status, /^target is \d+\.\d\d cm from the shoulder/);
    assertNumber(await page.textContent("#tip-distance"), 2, 10000 - opening.expected.tip_cm[0], 0.02, "tip to target");
    await assertNoAbsurd(page, "X = 10000");
    await page.screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "hostile-target.png"), fullPage: true });
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("refuses a fixed pitch beyond ±360° and says which angle a pitch past half a turn is", async () => {
    const { page, problems } = await open();
    const fixedCase = caseNamed("fixed-pitch");
    await enter(page, fixedCase.input);
    assertShows(await read(page), fixedCase);
    assert.ok(await page.isHidden("#pitch-deg-note"), "no note for the angle typed");
    const unchanged = await snapshot(page);
    for (const text of ["1e30", "720", "-360.5", "-1e39", ""]) {
      const what = `pitch = "${text}"`;
      await page.fill("#pitch-deg", text);
      await settle(page);
      const said = await reason(page, "pitch-deg");
      if (text === "") {
        assert.match(said, /^Tool pitch is empty or not a number yet; type a number of degrees\./);
      } else {
        assert.match(said, new RegExp(`^Tool pitch = ${escaped(text)}° is beyond ±360°`), what);
      }
      assert.ok(said.endsWith(`The pitch stays at ${fixedCase.input.pitch}°.`), `${what}: "${said}"`);
      assert.equal(await page.getAttribute("#pitch-deg", "aria-invalid"), "true", what);
      assert.deepEqual(await snapshot(page), unchanged, `${what}: nothing moved`);
      await assertNoAbsurd(page, what);
    }
    // Under auto pitch the box is off and says nothing; back to fixed, its reason is back.
    await page.selectOption("#pitch-mode", "auto");
    await settle(page);
    assert.equal(await reason(page, "pitch-deg"), "");
    await page.selectOption("#pitch-mode", "fixed");
    await settle(page);
    assert.match(await reason(page, "pitch-deg"), /^Tool pitch is empty/);
    assert.deepEqual(await snapshot(page), unchanged, "the pitch in use is still the last good one");

    // The next good value: the same angle a whole turn up. It solves as the fixture's pitch, and
    // a note says which angle the arm uses.
    const typed = Number(fixedCase.input.pitch) + 360;
    const used = Number(fixedCase.input.pitch).toFixed(1);
    await page.fill("#pitch-deg", String(typed));
    await settle(page);
    assert.equal(await reason(page, "pitch-deg"), "");
    assertShows(await read(page), fixedCase);
    assert.equal(
      (await page.textContent("#pitch-deg-note")).trim(),
      `${typed}° is the same angle as ${used}°, a whole turn apart: the arm uses ${used}°.`,
    );
    assert.ok(await page.isVisible("#pitch-deg-note"));
    await page.fill("#pitch-deg", fixedCase.input.pitch);
    await settle(page);
    assert.ok(await page.isHidden("#pitch-deg-note"), "the note goes with the angle typed");

    // A pitch that cannot reach, typed a whole turn down: ik-core's reason names the angle used,
    // and the note says it is the one typed.
    const infeasible = caseNamed("pitch-infeasible");
    const down = Number(infeasible.input.pitch) - 360;
    await enter(page, { ...infeasible.input, pitch: String(down) });
    const shown = await read(page);
    assert.equal(shown.status, infeasible.expected.error.message);
    const note = (await page.textContent("#pitch-deg-note")).trim();
    assert.ok(note.startsWith(`${down}° is the same angle as ${Number(infeasible.input.pitch).toFixed(1)}°`), note);
    await assertNoAbsurd(page, `pitch ${down}`);
    await page.screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "hostile-pitch.png"), fullPage: true });
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("refuses a joint-mode entry that is not a number within the joint's limits, and keeps the arm", async () => {
    const { page, problems } = await open();
    await page.click("#drive-joints");
    // Start from each joint's mid-range, set with its slider.
    const middle = JOINT_ROWS.map(([, key]) => (paperFile[key].min_deg + paperFile[key].max_deg) / 2);
    for (const [i, [id]] of JOINT_ROWS.entries()) {
      await page.fill(`#joint-slider-${id}`, String(middle[i]));
    }
    await settle(page);
    const unchanged = await snapshot(page);
    const tip = (await page.textContent("#fk-tip")).trim();
    const entries = [
      [0, "1e39"],
      [0, ""],
      [0, "-1e30"],
      [1, "720"],
      [2, String(paperFile.elbow.min_deg - 0.5)],
      [3, String(paperFile.wrist_pitch.max_deg + 1)],
    ];
    for (const [i, text] of entries) {
      const [id, key, name] = JOINT_ROWS[i];
      const box = `joint-slider-${id}-box`;
      const title = name[0].toUpperCase() + name.slice(1);
      const what = `${name} = "${text}"`;
      await page.fill(`#${box}`, text);
      await settle(page);
      const said = await reason(page, box);
      if (text === "") {
        assert.match(said, new RegExp(`^${title} is empty or not a number yet; type a number of degrees\\.`));
      } else {
        const { min_deg: lo, max_deg: hi } = paperFile[key];
        assert.ok(
          said.startsWith(`${title} = ${text}° is beyond its limits, ${lo.toFixed(1)}° to ${hi.toFixed(1)}°.`),
          `${what}: "${said}"`,
        );
      }
      assert.ok(said.endsWith(`The ${name} stays at ${short(middle[i])}°.`), `${what}: "${said}"`);
      assert.equal(await page.getAttribute(`#${box}`, "aria-invalid"), "true", what);
      assert.equal(await page.inputValue(`#${box}`), text, `${what}: the box keeps what was typed`);
      // Not clamped: the slider, the tip and everything else stay.
      assert.equal(Number(await page.inputValue(`#joint-slider-${id}`)), middle[i], `${what}: the slider stays`);
      assert.equal((await page.textContent("#fk-tip")).trim(), tip, `${what}: the arm stays`);
      assert.deepEqual(await snapshot(page), unchanged, `${what}: nothing moved`);
      await assertNoAbsurd(page, what);
    }
    await page.screenshot({ path: join(requireEnv("REACHLAB_SCREENSHOTS"), "hostile-joints.png"), fullPage: true });

    // Moving a slider, even to where it is, puts its value back in the box and the reason goes.
    await page.fill("#joint-slider-shoulder", String(middle[1]));
    await settle(page);
    assert.equal(await reason(page, "joint-slider-shoulder-box"), "");
    assert.equal(Number(await page.inputValue("#joint-slider-shoulder-box")), middle[1]);
    assert.equal(await page.getAttribute("#joint-slider-shoulder-box", "aria-invalid"), "false");

    // The next good values are served, typed key by key (a "-" alone is not a number yet, and
    // the box is never rewritten under the typing): ik-core's forward kinematics of the fixture.
    const fk = fixture.joint_mode;
    for (const [i, [id]] of JOINT_ROWS.entries()) {
      const box = `#joint-slider-${id}-box`;
      await page.fill(box, "");
      await page.locator(box).pressSequentially(fk.degrees[i], { delay: 30 });
      await settle(page);
      assert.equal(await page.inputValue(box), fk.degrees[i], `${box} shows what was typed`);
      assert.equal(Number(await page.inputValue(`#joint-slider-${id}`)), Number(fk.degrees[i]), `${id}: the slider follows`);
      assert.equal(await reason(page, `joint-slider-${id}-box`), "");
    }
    const got = (await page.textContent("#fk-tip")).split(",").map(Number);
    got.forEach((v, k) => {
      assert.ok(Math.abs(v - fk.tip_cm[k]) <= TIP_TOLERANCE, `tip ${k}: page ${v}, ik-core ${fk.tip_cm[k]}`);
    });
    await assertNoAbsurd(page, "joint mode");
    assert.deepEqual(problems, []);
    await page.close();
  });

  it("keeps the 3D view drawable after absurd zooms from the wheel and the keyboard", async () => {
    const { page, problems } = await open();
    await rendererStarted(page);
    const box = await page.locator("#scene").boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.wheel(0, 1e9);
    await page.mouse.wheel(0, -1e9);
    await page.focus("#scene");
    for (let k = 0; k < 60; k += 1) await page.keyboard.press("+");
    for (let k = 0; k < 120; k += 1) await page.keyboard.press("-");
    await page.click("#view-reset");
    await settle(page);
    await page.waitForTimeout(200);
    const image = decodePng(await page.locator("#scene").screenshot());
    assert.ok(colourCount(image) > 40, "the view is still drawn");
    await assertNoAbsurd(page, "after zooming");
    assertShows(await read(page), caseNamed("default"));
    assert.deepEqual(problems, []);
    await page.close();
  });
});
