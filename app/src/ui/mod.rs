//! The page's Leptos components.
//!
//! [`App`] owns the signals: the arm (edited in the arm panel), the target form's boxes
//! ([`TargetBoxes`]), a memo for the checked form ([`Form`]: each box's last good value and why a
//! box is refused), one for the [`Request`](crate::state::Request) in use and one for what ik-core
//! makes of it on the arm ([`Solved`]), the drive mode and the joint sliders. It provides their
//! read halves as narrow context ([`context`]), so a component takes what it reads from there;
//! a signal's one writer gets it as a prop (the arm panel the arm, the target form its boxes).

mod arm;
pub mod context;
// Downloads, chosen files and the browser's storage, for every panel that keeps a file.
mod files;
// The accuracy lab (app/src/lab/): its body a lazy chunk.
mod joints;
// The language picker and the language the page opens in (app/src/i18n.rs).
mod lab;
pub mod language;
mod lessons;
mod programs;
mod readout;
// Share links: Copy link, a link's visit, Keep this (app/src/share.rs).
mod share;
mod target;
mod viewport;
mod workspace;
// The hardware link panel (app/src/link/).
pub mod connection;
// Installing the firmware over Web Serial, under the link panel (app/src/link/install.rs).
mod install;

use leptos::prelude::*;

use self::context::{
    Drive, PageArm, PageCamera, PageDrive, PageLesson, PageMap, PageReadout, PageRequest,
    PlannedPath, ReplaceArm, SharedVisit, SliderAngles,
};
use crate::i18n::t;
use crate::state::{Form, Solved};

pub use arm::{ArmPanel, saved_arm};
pub use joints::JointSliders;
pub use readout::{JointTable, ServoTable, StatusLine, Summary};
pub use target::{TargetBoxes, TargetForm};
pub use viewport::Viewport;
pub use workspace::WorkspacePanel;

/// What the readouts show before any pose exists.
pub const DASH: &str = "—";

/// The whole page.
#[component]
pub fn App() -> impl IntoView {
    // The arm the page opens with: the one saved in this browser, or the paper's.
    let (opening_arm, arm_notice) = saved_arm();
    let arm = RwSignal::new(opening_arm);
    let boxes = TargetBoxes::new();
    let form: Memo<Form> = boxes.checked();
    // Only a change of the request in use solves again (a refused keystroke moves nothing).
    let request = Memo::new(move |_| form.with(|f| f.request));
    // The memo sees its previous value, which is how an unreachable target keeps the last pose
    // (on the same arm: a changed arm solves afresh).
    let solved = Memo::new(move |previous: Option<&Solved>| {
        arm.with(|a| request.with(|r| Solved::next(previous, a, r)))
    });
    let readout = Signal::derive(move || solved.with(|s| s.readout));
    let drive = RwSignal::new(Drive::Target);
    let sliders = RwSignal::new(opening_arm.home.joints.to_degrees());
    provide_context(PageArm(arm.read_only()));
    provide_context(ReplaceArm(arm.write_only()));
    provide_context(PageRequest(request.into()));
    provide_context(PageReadout(readout));
    provide_context(PageDrive(drive.into()));
    provide_context(SliderAngles(sliders.into()));
    provide_context(boxes.aim());
    provide_context(boxes.place());
    provide_context(PlannedPath(RwSignal::new(None)));
    provide_context(PageMap(RwSignal::new(
        ik_core::workspace::MapMode::Sensitivity,
    )));
    // A share link's visit, the lesson shown and the view's camera (ui/share.rs reads and sets
    // them; the share bar is built first, so a link's situation is in place before the panels
    // read theirs).
    provide_context(SharedVisit::new());
    provide_context(PageLesson {
        open: RwSignal::new(false),
        shown: RwSignal::new(None),
    });
    provide_context(PageCamera::new());
    // The hardware link: the device-reported pose, also provided as context (connection.rs).
    let device_link = connection::provide_device_link();

    let drive_button = move |which: Drive, label: fn() -> String, id: &'static str| {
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
                            sliders.set(p.joints().to_degrees());
                        }
                    }
                    drive.set(which);
                }
            >
                {move || label()}
            </button>
        }
    };

    view! {
        <header class="masthead">
            <h1>"reachlab"</h1>
            <p class="tagline">
                {move || t("app.tagline")}
            </p>
            <language::LanguagePicker />
            <share::ShareBar />
        </header>
        <main class="layout">
            <section class="card stage" aria-labelledby="stage-title">
                <h2 id="stage-title" class="visually-hidden">{move || t("app.stage_title")}</h2>
                <Viewport />
            </section>
            <section class="card" aria-labelledby="target-title">
                <h2 id="target-title">{move || t("target.title")}</h2>
                <div class="drive" role="group" aria-label=move || t("app.drive_group")>
                    {drive_button(Drive::Target, || t("app.drive_target"), "drive-target")}
                    {drive_button(Drive::Joints, || t("app.drive_joints"), "drive-joints")}
                </div>
                <div hidden=move || drive.get() != Drive::Joints>
                    <JointSliders angles=sliders />
                </div>
                <TargetForm boxes=boxes form=form />
                <StatusLine />
            </section>
            <section
                class="card solution"
                class:stale=move || readout.with(|r| !r.is_reachable())
                aria-labelledby="solution-title"
            >
                <h2 id="solution-title">{move || t("app.solution_title")}</h2>
                <p
                    class="stale-note"
                    hidden=move || readout.with(|r| r.is_reachable() || r.pose.is_none())
                >
                    {move || t("app.stale_note")}
                </p>
                <p class="mode-note" hidden=move || drive.get() != Drive::Joints>
                    {move || t("app.mode_note")}
                </p>
                <Summary />
                <JointTable />
                <ServoTable />
            </section>
            // Guided lessons (app/src/lessons.rs); their body loads on the first opening.
            <lessons::LessonsPanel />
            <programs::ProgramsPanel />
            <ArmPanel arm=arm notice=arm_notice />
            <WorkspacePanel />
            // The hardware link (connection.rs).
            <section class="card" id="connection" aria-labelledby="connection-title">
                <h2 id="connection-title">{move || t("app.connection_title")}</h2>
                <connection::ConnectionPanel view=device_link />
                <install::InstallPanel />
            </section>
            // The accuracy lab (app/src/lab/); its body loads on the first opening.
            <lab::LabPanel />
        </main>
        <footer class="footer">
            <p>
                {move || t("app.footer")}
            </p>
        </footer>
    }
}
