//! The page's Leptos components.
//!
//! [`App`] owns the signals: the arm (edited in the arm panel), one per form control, a memo for
//! the checked form ([`Form`]: each box's last good value and why a box is refused), one for the
//! [`Request`] in use and one for what ik-core makes of it on the arm ([`Solved`]). Children
//! get only what they need: the form gets write halves, the readouts get the [`Readout`] as a
//! read-only [`Signal`], and everything drawn or solved follows the arm as a read-only signal.

mod arm;
mod joints;
mod readout;
mod target;
mod viewport;
mod workspace;
// The hardware link panel (app/src/link/).
pub mod connection;

use leptos::prelude::*;

use crate::defaults;
use crate::state::{Form, PitchMode, Readout, Request, Solved, Typed};

pub use arm::{ArmPanel, saved_arm};
pub use joints::JointSliders;
pub use readout::{JointTable, ServoTable, StatusLine, Summary};
pub use target::{TargetForm, TargetSetters, TargetValues};
pub use viewport::{Drive, PickSetters, Viewport};
pub use workspace::WorkspacePanel;

/// What the readouts show before any pose exists.
pub const DASH: &str = "—";

/// The whole page.
#[component]
pub fn App() -> impl IntoView {
    // The arm the page opens with: the one saved in this browser, or the paper's.
    let (opening_arm, arm_notice) = saved_arm();
    let arm_rw = RwSignal::new(opening_arm);
    let arm = arm_rw.read_only();
    let (x, set_x) = signal(defaults::X_CM.to_string());
    let (y, set_y) = signal(defaults::Y_CM.to_string());
    let (z, set_z) = signal(defaults::Z_CM.to_string());
    let (mode, set_mode) = signal(PitchMode::Auto);
    let (pitch, set_pitch) = signal(defaults::PITCH_DEG.to_string());

    // A refused box keeps its last good value: the memo sees its previous form.
    let form = Memo::new(move |previous: Option<&Form>| {
        let mode = mode.get();
        x.with(|x| {
            y.with(|y| {
                z.with(|z| {
                    pitch.with(|pitch| {
                        Form::next(
                            previous,
                            &Typed {
                                x,
                                y,
                                z,
                                mode,
                                pitch,
                            },
                        )
                    })
                })
            })
        })
    });
    // Only a change of the request in use solves again (a refused keystroke moves nothing).
    let request = Memo::new(move |_| form.with(|f| f.request));
    // The memo sees its previous value, which is how an unreachable target keeps the last pose
    // (on the same arm: a changed arm solves afresh).
    let solved = Memo::new(move |previous: Option<&Solved>| {
        arm.with(|a| request.with(|r| Solved::next(previous, a, r)))
    });
    let readout: Signal<Readout> = Signal::derive(move || solved.with(|s| s.readout));
    let request: Signal<Request> = Signal::from(request);
    let (drive, set_drive) = signal(Drive::Target);
    let (joint_deg, set_joint_deg) = signal(opening_arm.home.to_degrees());
    let values = TargetValues {
        x: x.into(),
        y: y.into(),
        z: z.into(),
        pitch: pitch.into(),
    };
    let drive_button = move |which: Drive, label: &'static str, id: &'static str| {
        view! {
            <button
                type="button"
                id=id
                class="drive-button"
                aria-pressed=move || if drive.get() == which { "true" } else { "false" }
                on:click=move |_| {
                    if which == Drive::Joints {
                        // Start the sliders where the arm is, so switching modes does not jump.
                        if let Some(p) = readout.get_untracked().pose {
                            set_joint_deg.set(p.joints().to_degrees());
                        }
                    }
                    set_drive.set(which);
                }
            >
                {label}
            </button>
        }
    };
    // The hardware link: the device-reported pose, also provided as context (connection.rs).
    let device_link = connection::provide_device_link();

    let setters = TargetSetters {
        x: set_x,
        y: set_y,
        z: set_z,
        mode: set_mode,
        pitch: set_pitch,
    };

    view! {
        <header class="masthead">
            <h1>"reachlab"</h1>
            <p class="tagline">
                "Inverse kinematics for a tabletop six-servo arm: move the target, watch the arm reach for it, and see where it can reach."
            </p>
        </header>
        <main class="layout">
            <section class="card stage" aria-labelledby="stage-title">
                <h2 id="stage-title" class="visually-hidden">"The arm in 3D"</h2>
                <Viewport
                    arm=arm
                    request=request
                    readout=readout
                    drive=drive
                    joint_deg=joint_deg
                    pick=PickSetters {
                        x: set_x,
                        y: set_y,
                        z: set_z,
                    }
                />
            </section>
            <section class="card" aria-labelledby="target-title">
                <h2 id="target-title">"Target"</h2>
                <div class="drive" role="group" aria-label="What moves the arm">
                    {drive_button(Drive::Target, "Target (inverse kinematics)", "drive-target")}
                    {drive_button(Drive::Joints, "Joints (forward kinematics)", "drive-joints")}
                </div>
                <div hidden=move || drive.get() != Drive::Joints>
                    <JointSliders arm=arm degrees=joint_deg set_degrees=set_joint_deg />
                </div>
                <TargetForm
                    setters=setters
                    values=values
                    form=form
                    off=Signal::derive(move || drive.get() == Drive::Joints)
                    mode=mode
                    readout=readout
                />
                <StatusLine readout=readout />
            </section>
            <section
                class="card solution"
                class:stale=move || readout.with(|r| !r.is_reachable())
                aria-labelledby="solution-title"
            >
                <h2 id="solution-title">"Solution"</h2>
                <p
                    class="stale-note"
                    hidden=move || readout.with(|r| r.is_reachable() || r.pose.is_none())
                >
                    "Showing the last reachable pose."
                </p>
                <p class="mode-note" hidden=move || drive.get() != Drive::Joints>
                    "Joint mode: the arm follows the joint sliders. The numbers below are still the target's."
                </p>
                <Summary readout=readout request=request />
                <JointTable readout=readout arm=arm />
                <ServoTable readout=readout />
            </section>
            <ArmPanel arm=arm_rw notice=arm_notice />
            <WorkspacePanel arm=arm request=request />
            // The hardware link (connection.rs).
            <section class="card" id="connection" aria-labelledby="connection-title">
                <h2 id="connection-title">"Arm connection"</h2>
                <connection::ConnectionPanel view=device_link readout=readout arm=arm />
            </section>
        </main>
        <footer class="footer">
            <p>
                "Paper arm: d0 = 11 cm, L1 = 12 cm, L2 = 12 cm, L3 = 12.5 cm; 0–180° hobby servos at 500–2500 µs. Every number comes from ik-core, the library the firmware runs."
            </p>
        </footer>
    }
}
