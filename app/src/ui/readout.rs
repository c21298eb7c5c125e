//! Readouts: joint angles, servo pulses, branch and pitch, the tip and its distance to the target,
//! and the status line.

use ik_core::Joint;
use ik_core::math::to_deg;
use leptos::prelude::*;

use super::DASH;
use super::context::{PageArm, PageReadout, PageRequest};
use crate::i18n::{number, t, t_with};
use crate::state::{Reached, Readout, distance_to_target, joint_title};

/// The four active joints' element ids, base first.
const JOINT_ROWS: [&str; 4] = [
    "joint-base",
    "joint-shoulder",
    "joint-elbow",
    "joint-wrist-pitch",
];

/// A tip (cm) as the readouts write it: "x, y, z" (";" between them where the decimal separator
/// is a comma).
fn xyz_text([x, y, z]: [f32; 3]) -> String {
    let (x, y, z) = (number(x, 2), number(y, 2), number(z, 2));
    t_with("readout.xyz", &[("x", &x), ("y", &y), ("z", &z)])
}

/// Text for one field of the pose, or [`DASH`] before any pose exists.
fn pose_text(readout: Signal<Readout>, f: impl Fn(&Reached) -> String) -> String {
    readout.with(|r| r.pose.as_ref().map_or_else(|| DASH.to_owned(), f))
}

/// Joint angles (°, two decimals), each with a gauge of where it sits in its range.
#[component]
pub fn JointTable() -> impl IntoView {
    let PageReadout(readout) = expect_context();
    // The arm, whose joint limits the gauges span.
    let PageArm(arm) = expect_context();
    let rows = JOINT_ROWS
        .iter()
        .enumerate()
        .map(|(i, &id)| {
            let range = move || {
                arm.with(|a| {
                    let limit = a.limits[i];
                    (to_deg(limit.min), to_deg(limit.max))
                })
            };
            let at = move || {
                let (lo, hi) = range();
                readout.with(|r| {
                    r.pose.map_or(50.0, |p| {
                        // A zero-width range (min = max) puts the mark in the middle.
                        let share = if hi > lo {
                            (to_deg(p.joints().to_array()[i]) - lo) / (hi - lo)
                        } else {
                            0.5
                        };
                        (100.0 * share).clamp(0.0, 100.0)
                    })
                })
            };
            let title = move || {
                let (lo, hi) = range();
                format!("{}° … {}°", number(lo, 0), number(hi, 0))
            };
            view! {
                <tr>
                    <th scope="row">{move || joint_title(Joint::ALL[i])}</th>
                    <td class="num">
                        <span id=id>{move || pose_text(readout, |p| number(to_deg(p.joints().to_array()[i]), 2))}</span>
                        <span class="unit">"°"</span>
                    </td>
                    <td class="gauge-cell" aria-hidden="true">
                        <span class="gauge" title=title>
                            <span class="gauge-mark" style=move || format!("left: {:.1}%", at())></span>
                        </span>
                    </td>
                </tr>
            }
        })
        .collect::<Vec<_>>();
    view! {
        <table class="readout joints">
            <caption>{move || t("readout.joint_angles")}</caption>
            <thead>
                <tr>
                    <th scope="col">{move || t("readout.joint")}</th>
                    <th scope="col" class="num">{move || t("readout.angle")}</th>
                    <th scope="col">{move || t("readout.range")}</th>
                </tr>
            </thead>
            <tbody>{rows}</tbody>
        </table>
    }
}

/// The six servo pulse widths (µs), channel 1 (base) to 6 (gripper).
#[component]
pub fn ServoTable() -> impl IntoView {
    let PageReadout(readout) = expect_context();
    let rows = Joint::ALL
        .iter()
        .enumerate()
        .map(|(i, &joint)| {
            let label = move || joint_title(joint);
            view! {
                <tr>
                    <th scope="row">
                        <span class="channel">{i + 1}</span>
                        {label}
                    </th>
                    <td class="num">
                        <span id=format!(
                            "servo-{}",
                            i + 1,
                        )>{move || pose_text(readout, |p| number(p.pulses_us[i], 1))}</span>
                        <span class="unit">"µs"</span>
                    </td>
                </tr>
            }
        })
        .collect::<Vec<_>>();
    view! {
        <table class="readout servos">
            <caption>{move || t("readout.servo_pulses")}</caption>
            <tbody>{rows}</tbody>
        </table>
    }
}

/// Branch, tool pitch reached, the forward-kinematics tip and how far it is from the target.
#[component]
pub fn Summary() -> impl IntoView {
    let PageReadout(readout) = expect_context();
    // The request in use, for the target the tip is measured against.
    let PageRequest(request) = expect_context();
    let distance = move || {
        readout.with(|r| {
            r.pose
                .as_ref()
                .and_then(|p| request.with(|q| distance_to_target(p, q)))
                .map_or_else(|| DASH.to_owned(), |d| number(d, 2))
        })
    };
    view! {
        <dl class="summary">
            <div>
                <dt>{move || t("readout.branch")}</dt>
                <dd id="branch">{move || pose_text(readout, |p| p.branch.name().to_owned())}</dd>
            </div>
            <div>
                <dt>{move || t("readout.tool_pitch")}</dt>
                <dd>
                    <span id="tool-pitch">{move || pose_text(readout, |p| number(to_deg(p.pitch), 2))}</span>
                    <span class="unit">"°"</span>
                </dd>
            </div>
            <div>
                <dt>{move || t("readout.tip")}</dt>
                <dd>
                    <span id="tip">
                        {move || pose_text(readout, |p| xyz_text(p.tip_cm))}
                    </span>
                    <span class="unit">"cm"</span>
                </dd>
            </div>
            <div>
                <dt>{move || t("readout.tip_to_target")}</dt>
                <dd>
                    <span id="tip-distance">{distance}</span>
                    <span class="unit">"cm"</span>
                </dd>
            </div>
        </dl>
    }
}

/// The live status: "Reachable." or ik-core's reason, announced politely to screen readers.
#[component]
pub fn StatusLine() -> impl IntoView {
    let PageReadout(readout) = expect_context();
    view! {
        <p
            id="status"
            class="status"
            class:error=move || readout.with(|r| !r.is_reachable())
            role="status"
            aria-live="polite"
            data-code=move || readout.with(|r| r.problem.map_or("ok", |p| p.code()))
        >
            {move || {
                readout
                    .with(|r| match r.problem {
                        Some(problem) => problem.to_string(),
                        None => t("readout.reachable"),
                    })
            }}
        </p>
    }
}
