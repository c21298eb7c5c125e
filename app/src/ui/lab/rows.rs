//! The lab's rows (the paper's Tables I and II side by side): each row's target, the joints
//! commanded, the position measured — typed in — and its error and reach class; and running a
//! row on the connected arm: the page's target goes there, the arm moves, and once it holds
//! still the person measures.

use core::time::Duration;

use ik_core::lab::stats::assess;
use ik_core::metrics::ReachClass;
use ik_core::proto::config::{pose_to_wire, wire_to_pose};
use ik_core::proto::{Chip, State, WireJoints};
use leptos::prelude::*;

use super::{Lab, box_text};
use crate::i18n::{number, t, t_with};
use crate::link::LinkView;
use crate::state::{Request, fixed, solve};
use crate::ui::DASH;
use crate::ui::connection::DeviceLink;
use crate::ui::context::{AimTarget, PageArm, PageReadout, PageRequest};

/// How long the arm holds still after its last step before it is called settled (ms): a loaded
/// hobby servo rings for a few tenths of a second after its pulse stops changing.
pub const SETTLE_MS: u64 = 800;
/// How close (centidegrees, per joint) the device's reported joints must be to those sent.
const ARRIVED_CDEG: i16 = 1;

/// Where running a row stands.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Run {
    /// No row running.
    Idle,
    /// The arm is on its way to row `index`'s target (`wanted` sent).
    Moving { index: usize, wanted: WireJoints },
    /// The arm reports the target reached and holding; waiting [`SETTLE_MS`].
    Settling { index: usize, since: u32 },
    /// The arm has settled at row `index`'s target: measure.
    Arrived { index: usize },
    /// No arm is connected: the page's view went to row `index`'s target.
    NoArm { index: usize },
}

impl Run {
    const fn index(self) -> Option<usize> {
        match self {
            Self::Idle => None,
            Self::Moving { index, .. }
            | Self::Settling { index, .. }
            | Self::Arrived { index }
            | Self::NoArm { index } => Some(index),
        }
    }
}

/// A reach class in the page's language (the summaries' rows and the rows' column).
pub(super) fn class_label(class: ReachClass) -> String {
    match class {
        ReachClass::Vertical => t("lab.class_vertical"),
        ReachClass::Moderate => t("lab.class_moderate"),
        ReachClass::Extended => t("lab.class_extended"),
    }
}

/// Whether the device reports `wanted` reached and holding.
fn holds(view: &LinkView, wanted: WireJoints) -> bool {
    let Some(status) = view.status.filter(|_| view.device_joints().is_some()) else {
        return false;
    };
    status.state == State::Idle
        && status
            .joints
            .iter()
            .zip(wanted)
            .all(|(a, b)| (a.saturating_sub(b)).abs() <= ARRIVED_CDEG)
}

/// The rows' table and the run controls.
#[component]
pub(super) fn RowTable(lab: Lab) -> impl IntoView {
    let PageArm(arm) = expect_context();
    let PageReadout(readout) = expect_context();
    let DeviceLink(device) = expect_context();
    let aim: AimTarget = expect_context();
    let run = RwSignal::new(Run::Idle);
    // Counts settle timers, so that one started for an earlier arrival does nothing.
    let settle_ticket = StoredValue::new(0_u32);

    let PageRequest(request) = expect_context();
    // A row's joints when none were sent: what the page would send, on this arm and pitch choice.
    let solved_joints = move |[x, y, z]: [f32; 3]| {
        let r = Request {
            x,
            y,
            z,
            ..request.get()
        };
        arm.with(|a| solve(a, &r).ok().map(|p| p.joints().to_degrees()))
    };
    let connected = move || device.with(|v| v.device_joints().is_some());
    let virtual_arm = move || {
        device.with(|v| {
            v.device_joints().is_some() && v.hello.is_some_and(|h| h.chip == Chip::Virtual)
        })
    };

    let go = move |index: usize| {
        let Some(m) = lab
            .notebook
            .with_untracked(|n| n.rows().get(index).copied())
        else {
            return;
        };
        let [x, y, z] = m.target_cm;
        aim.x.set(format!("{x}"));
        aim.y.set(format!("{y}"));
        aim.z.set(format!("{z}"));
        // The target boxes feed the page's request, which solves at once on reading.
        let r = readout.get_untracked();
        let no = m.no;
        match (r.problem, r.pose) {
            (None, Some(pose)) => {
                lab.notebook
                    .update(|n| n.record_joints(index, pose.joints().to_degrees()));
                if connected() {
                    run.set(Run::Moving {
                        index,
                        wanted: pose_to_wire(pose.pose),
                    });
                    lab.say(false, t_with("lab.row_on_its_way", &[("no", &no)]));
                } else {
                    run.set(Run::NoArm { index });
                    lab.say(false, t_with("lab.row_view_went", &[("no", &no)]));
                }
            }
            (problem, _) => {
                run.set(Run::Idle);
                let why = problem.map_or_else(|| t("lab.no_pose"), |p| p.to_string());
                lab.say(
                    true,
                    t_with("lab.row_unreachable", &[("no", &no), ("why", &why)]),
                );
            }
        }
    };

    // Follows the arm's reports while a row runs.
    Effect::new(move |_| {
        let state = run.get();
        let Run::Moving { index, wanted } = state else {
            if let Run::Settling { .. } | Run::Arrived { .. } = state
                && !device.with(|v| v.device_joints().is_some())
            {
                run.set(Run::Idle);
                lab.say(true, t("lab.disconnected"));
            }
            return;
        };
        if !device.with(|v| holds(v, wanted)) {
            if !connected() {
                run.set(Run::Idle);
                lab.say(true, t("lab.disconnected"));
            }
            return;
        }
        let ticket = settle_ticket.get_value().wrapping_add(1);
        settle_ticket.set_value(ticket);
        run.set(Run::Settling {
            index,
            since: ticket,
        });
        let no = lab
            .notebook
            .with_untracked(|n| n.rows().get(index).map(|m| m.no));
        set_timeout(
            move || {
                if run.get_untracked()
                    == (Run::Settling {
                        index,
                        since: ticket,
                    })
                {
                    run.set(Run::Arrived { index });
                    if let Some(no) = no {
                        lab.say(false, t_with("lab.row_settled", &[("no", &no)]));
                    }
                }
            },
            Duration::from_millis(SETTLE_MS),
        );
    });

    // The virtual arm's tip, by forward kinematics of the joints it reports: what a perfect
    // ruler would read on it.
    let take_virtual_tip = move |index: usize| {
        let Some(joints) = device.with_untracked(LinkView::device_joints) else {
            return;
        };
        let tip = arm.with_untracked(|a| a.tip(&wire_to_pose(joints).joints));
        let text = tip.map(|v| fixed(v, 2));
        let mut result = Ok(());
        lab.notebook
            .update(|n| result = n.set_actual(index, [&text[0], &text[1], &text[2]]));
        match result {
            Ok(()) => lab.say(false, t("lab.filled_virtual_tip")),
            Err(e) => lab.say(true, e.to_string()),
        }
    };

    let next = move |_| {
        let from = run.get_untracked().index().map_or(0, |i| i + 1);
        let found = lab.notebook.with_untracked(|n| {
            let rows = n.rows();
            (from..rows.len())
                .chain(0..from.min(rows.len()))
                .find(|&i| rows[i].actual_cm.is_none())
        });
        match found {
            Some(i) => go(i),
            None => lab.say(false, t("lab.all_measured")),
        }
    };

    // One table row per experiment row; a row is rebuilt when its number, place or measurement
    // changes, so that boxes being typed in elsewhere keep their text and focus.
    let keyed = move || {
        lab.notebook.with(|n| {
            n.rows()
                .iter()
                .enumerate()
                .map(|(i, m)| (i, m.no, m.actual_cm.map(|a| a.map(f32::to_bits))))
                .collect::<Vec<_>>()
        })
    };
    let row_view = move |(index, no, _): (usize, u64, Option<[u32; 3]>)| {
        let row = move || lab.notebook.with(|n| n.rows().get(index).copied());
        let initial = lab
            .notebook
            .with_untracked(|n| n.rows().get(index).and_then(|m| m.actual_cm));
        let boxes =
            [0, 1, 2].map(|k| RwSignal::new(initial.map_or_else(String::new, |a| box_text(a[k]))));
        // Whether the boxes hold typing not yet kept: only that is committed (a row rebuilt, or
        // focus passing through, commits nothing).
        let dirty = StoredValue::new(false);
        let commit = move || {
            if !dirty.get_value() {
                return;
            }
            let t = boxes.map(|b| b.get_untracked());
            let filled = t.iter().filter(|s| !s.trim().is_empty()).count();
            // Only a whole position (or none) is an edit; what is kept already is no change.
            if filled != 0 && filled != 3 {
                return;
            }
            dirty.set_value(false);
            let mut result = Ok(());
            lab.notebook
                .update(|n| result = n.set_actual(index, [&t[0], &t[1], &t[2]]));
            match result {
                Ok(()) => {
                    if filled == 3 {
                        lab.say(false, t_with("lab.row_kept", &[("no", &no)]));
                    }
                }
                Err(e) => lab.say(
                    true,
                    t_with("lab.row_unchanged", &[("no", &no), ("why", &e)]),
                ),
            }
        };
        let actual_box = move |k: usize, axis: &'static str| {
            view! {
                <td>
                    <input
                        class="lab-actual"
                        id=format!("lab-actual-{no}-{axis}")
                        aria-label=move || {
                            t_with("lab.row_measured_axis", &[("no", &no), ("axis", &axis)])
                        }
                        type="text"
                        inputmode="decimal"
                        autocomplete="off"
                        size="5"
                        prop:value=move || boxes[k].get()
                        on:input=move |ev| {
                            boxes[k].set(event_target_value(&ev));
                            dirty.set_value(true);
                        }
                        on:keydown=move |ev| {
                            if ev.key() == "Enter" {
                                commit();
                            }
                        }
                    />
                </td>
            }
        };
        let classes = move || lab.notebook.with(|n| n.settings.classes);
        let assessed = move || row().and_then(|m| assess(&m, &classes()));
        let running = move || run.get().index() == Some(index);
        view! {
            <tr
                id=format!("lab-row-{no}")
                class:running=running
                on:focusout=move |ev| {
                    // A row's three boxes are one position: it is kept when focus leaves the
                    // row (or on Enter), not box by box.
                    use wasm_bindgen::JsCast;
                    let inside = match (ev.current_target(), ev.related_target()) {
                        (Some(row), Some(next)) => row
                            .dyn_ref::<web_sys::Node>()
                            .zip(next.dyn_ref::<web_sys::Node>())
                            .is_some_and(|(row, next)| row.contains(Some(next))),
                        _ => false,
                    };
                    if !inside {
                        commit();
                    }
                }
            >
                <td>{no}</td>
                <td class="num">
                    {move || row().map(|m| {
                        let [x, y, z] = m.target_cm.map(|v| number(v, 2));
                        t_with("lab.point", &[("x", &x), ("y", &y), ("z", &z)])
                    })}
                </td>
                <td
                    class="num lab-joints"
                    class:solved=move || row().is_some_and(|m| m.joints_deg.is_none())
                    title=move || {
                        row()
                            .is_some_and(|m| m.joints_deg.is_none())
                            .then(|| t("lab.joints_not_sent"))
                    }
                >
                    {move || row().and_then(|m| m.joints_deg.or_else(|| solved_joints(m.target_cm))).map_or_else(
                        || DASH.to_owned(),
                        |j| j.map(|v| number(v, 1)).join(" "),
                    )}
                </td>
                {actual_box(0, "x")}
                {actual_box(1, "y")}
                {actual_box(2, "z")}
                <td class="num lab-error">
                    {move || assessed().map_or_else(|| DASH.to_owned(), |a| number(a.error_cm as f32, 2))}
                </td>
                <td class="lab-class">
                    {move || assessed().map_or_else(|| DASH.to_owned(), |a| class_label(a.class))}
                </td>
                <td class="lab-row-actions">
                    <button
                        type="button"
                        class="link-button lab-go"
                        aria-label=move || t_with("lab.row_go_label", &[("no", &no)])
                        on:click=move |_| go(index)
                    >
                        {move || t("lab.go")}
                    </button>
                    <button
                        type="button"
                        class="link-button lab-take"
                        aria-label=move || t_with("lab.row_take_label", &[("no", &no)])
                        hidden=move || !(virtual_arm() && run.get() == Run::Arrived { index })
                        on:click=move |_| take_virtual_tip(index)
                    >
                        {move || t("lab.take_virtual_tip")}
                    </button>
                    <button
                        type="button"
                        class="link-button lab-delete"
                        aria-label=move || t_with("lab.row_delete_label", &[("no", &no)])
                        on:click=move |_| {
                            let mut result = Ok(());
                            lab.notebook.update(|n| result = n.delete(index));
                            match result {
                                Ok(()) => {
                                    if run.get_untracked().index() == Some(index) {
                                        run.set(Run::Idle);
                                    }
                                    lab.say(false, t_with("lab.row_deleted", &[("no", &no)]));
                                }
                                Err(e) => lab.say(true, e.to_string()),
                            }
                        }
                    >
                        {move || t("lab.delete")}
                    </button>
                </td>
            </tr>
        }
    };

    let status = move || match run.get() {
        Run::Idle => t("lab.run_idle"),
        Run::Moving { .. } => t("lab.run_moving"),
        Run::Settling { .. } => t("lab.run_settling"),
        Run::Arrived { .. } => t("lab.run_arrived"),
        Run::NoArm { .. } => t("lab.run_no_arm"),
    };

    view! {
        <div class="lab-run">
            <button type="button" id="lab-next" class="link-button" on:click=next>
                {move || t("lab.run_next")}
            </button>
            <span id="lab-run-state" class="lab-run-state" data-state=move || match run.get() {
                Run::Idle => "idle",
                Run::Moving { .. } => "moving",
                Run::Settling { .. } => "settling",
                Run::Arrived { .. } => "arrived",
                Run::NoArm { .. } => "no-arm",
            }>
                {status}
            </span>
        </div>
        <div class="lab-table-wrap">
            <table class="readout lab-rows" id="lab-rows">
                <caption>{move || t("lab.rows_caption")}</caption>
                <thead>
                    <tr>
                        <th scope="col">{move || t("lab.col_no")}</th>
                        <th scope="col">{move || t("lab.col_target")}</th>
                        <th scope="col">{move || t("lab.col_joints")}</th>
                        <th scope="col">{move || t("lab.col_measured_x")}</th>
                        <th scope="col">"y (cm)"</th>
                        <th scope="col">"z (cm)"</th>
                        <th scope="col">{move || t("lab.col_error")}</th>
                        <th scope="col">{move || t("lab.col_class")}</th>
                        <th scope="col"><span class="visually-hidden">{move || t("lab.col_actions")}</span></th>
                    </tr>
                </thead>
                <tbody>
                    <For each=keyed key=|k| *k children=row_view />
                </tbody>
            </table>
            <p class="link-note" hidden=move || lab.notebook.with(|n| !n.rows().is_empty())>
                {move || t("lab.no_rows")}
            </p>
        </div>
    }
}
