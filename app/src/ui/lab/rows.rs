//! The lab's rows (the paper's Tables I and II side by side): each row's target, the joints
//! commanded, the position measured — typed in — and its error and reach class; and running a
//! row on the connected arm: the page's target goes there, the arm moves, and once it holds
//! still the person measures.

use core::time::Duration;

use ik_core::lab::stats::assess;
use ik_core::proto::config::{pose_to_wire, wire_to_pose};
use ik_core::proto::{Chip, State, WireJoints};
use leptos::prelude::*;

use super::Lab;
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
                    lab.say(false, format!("Row {no}: the arm is on its way…"));
                } else {
                    run.set(Run::NoArm { index });
                    lab.say(
                        false,
                        format!(
                            "Row {no}: the 3D view went to its target. Connect an arm (the virtual arm will do) to run it on one."
                        ),
                    );
                }
            }
            (problem, _) => {
                run.set(Run::Idle);
                let why = problem.map_or_else(|| "no pose".to_owned(), |p| p.to_string());
                lab.say(
                    true,
                    format!("Row {no}: the arm cannot reach its target ({why}); nothing moved."),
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
                lab.say(
                    true,
                    "The arm was disconnected while a row ran; run it again once connected.",
                );
            }
            return;
        };
        if !device.with(|v| holds(v, wanted)) {
            if !connected() {
                run.set(Run::Idle);
                lab.say(
                    true,
                    "The arm was disconnected while a row ran; run it again once connected.",
                );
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
                        lab.say(
                            false,
                            format!("Row {no}: the arm is there and has settled. Measure the tip and type where it is."),
                        );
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
            Ok(()) => lab.say(false, "Filled in the virtual arm's tip."),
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
            None => lab.say(false, "Every row is measured."),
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
        let boxes = [0, 1, 2]
            .map(|k| RwSignal::new(initial.map_or_else(String::new, |a| format!("{}", a[k]))));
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
                        lab.say(false, format!("Row {no}: measured position kept."));
                    }
                }
                Err(e) => lab.say(true, format!("Row {no}: {e}. The row is unchanged.")),
            }
        };
        let actual_box = move |k: usize, axis: &'static str| {
            view! {
                <td>
                    <input
                        class="lab-actual"
                        id=format!("lab-actual-{no}-{axis}")
                        aria-label=format!("row {no}: measured {axis} (cm)")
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
                        let [x, y, z] = m.target_cm.map(|v| fixed(v, 2));
                        format!("({x}, {y}, {z})")
                    })}
                </td>
                <td
                    class="num lab-joints"
                    class:solved=move || row().is_some_and(|m| m.joints_deg.is_none())
                    title=move || {
                        row()
                            .is_some_and(|m| m.joints_deg.is_none())
                            .then_some("not sent yet: the IK solution of the target on this arm, with the page's pitch choice")
                    }
                >
                    {move || row().and_then(|m| m.joints_deg.or_else(|| solved_joints(m.target_cm))).map_or_else(
                        || DASH.to_owned(),
                        |j| j.map(|v| fixed(v, 1)).join(" "),
                    )}
                </td>
                {actual_box(0, "x")}
                {actual_box(1, "y")}
                {actual_box(2, "z")}
                <td class="num lab-error">
                    {move || assessed().map_or_else(|| DASH.to_owned(), |a| fixed(a.error_cm as f32, 2))}
                </td>
                <td class="lab-class">
                    {move || assessed().map_or_else(|| DASH.to_owned(), |a| a.class.to_string())}
                </td>
                <td class="lab-row-actions">
                    <button
                        type="button"
                        class="link-button lab-go"
                        aria-label=format!("run row {no} on the arm")
                        on:click=move |_| go(index)
                    >
                        "Go"
                    </button>
                    <button
                        type="button"
                        class="link-button lab-take"
                        aria-label=format!("fill in row {no} from the virtual arm")
                        hidden=move || !(virtual_arm() && run.get() == Run::Arrived { index })
                        on:click=move |_| take_virtual_tip(index)
                    >
                        "Take the virtual arm's tip"
                    </button>
                    <button
                        type="button"
                        class="link-button lab-delete"
                        aria-label=format!("delete row {no}")
                        on:click=move |_| {
                            let mut result = Ok(());
                            lab.notebook.update(|n| result = n.delete(index));
                            match result {
                                Ok(()) => {
                                    if run.get_untracked().index() == Some(index) {
                                        run.set(Run::Idle);
                                    }
                                    lab.say(false, format!("Deleted row {no} (Undo brings it back)."));
                                }
                                Err(e) => lab.say(true, e.to_string()),
                            }
                        }
                    >
                        "Delete"
                    </button>
                </td>
            </tr>
        }
    };

    let status = move || match run.get() {
        Run::Idle => "No row running.".to_owned(),
        Run::Moving { .. } => "Moving…".to_owned(),
        Run::Settling { .. } => "Settling…".to_owned(),
        Run::Arrived { .. } => "Settled: measure the tip.".to_owned(),
        Run::NoArm { .. } => "No arm connected.".to_owned(),
    };

    view! {
        <div class="lab-run">
            <button type="button" id="lab-next" class="link-button" on:click=next>
                "Run the next unmeasured row"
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
                <caption>"Targets, measurements and errors (the paper's Tables I and II)"</caption>
                <thead>
                    <tr>
                        <th scope="col">"no"</th>
                        <th scope="col">"target x, y, z (cm)"</th>
                        <th scope="col">"joints sent j1–j4 (°)"</th>
                        <th scope="col">"measured x (cm)"</th>
                        <th scope="col">"y (cm)"</th>
                        <th scope="col">"z (cm)"</th>
                        <th scope="col">"error (cm)"</th>
                        <th scope="col">"reach class"</th>
                        <th scope="col"><span class="visually-hidden">"actions"</span></th>
                    </tr>
                </thead>
                <tbody>
                    <For each=keyed key=|k| *k children=row_view />
                </tbody>
            </table>
            <p class="link-note" hidden=move || lab.notebook.with(|n| !n.rows().is_empty())>
                "No rows yet: plan targets above, load the paper's data, or import a CSV file."
            </p>
        </div>
    }
}
