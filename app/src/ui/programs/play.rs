//! Playback: Play, Pause, Step, Loop, the speed scale, and handing the arm back to the target;
//! the page's clock at 50 Hz moves the player on, and a stop (the stop bar, Escape) halts it.

use std::time::Duration;

use ik_core::motion::TICK_HZ;
use ik_core::proto::config::wire_to_pose;
use leptos::prelude::*;

use super::super::connection::DeviceLink;
use super::super::context::PlaceTarget;
use super::{PlayView, Programs};
use crate::link::now_ms;
use crate::programs::player::{PlayState, Player};
use crate::state::fixed;

/// The speed scales offered (share of the program's limits).
const SCALES: [f32; 5] = [1.0, 0.75, 0.5, 0.25, 0.1];

/// The controls.
#[component]
pub(super) fn PlayBar(programs: Programs) -> impl IntoView {
    let link = use_context::<DeviceLink>().map(|DeviceLink(v)| v);
    let halted = move || link.is_some_and(|l| l.with(|v| v.halted));
    // Plans (when nothing is planned) and runs `then` on the player.
    let with_player =
        move |then: fn(&mut Player) -> Result<(), crate::programs::player::Refusal>| {
            if halted() {
                programs.say(
                    true,
                    "The arm is stopped: press Resume on the stop bar first.",
                );
                return;
            }
            if programs.player.with_value(Option::is_none) {
                let program = match programs.draft.with_untracked(|d| d.program()) {
                    Ok(p) => p,
                    Err(why) => {
                        programs.say(true, format!("Nothing to play: {why}"));
                        return;
                    }
                };
                let arm = programs.arm.get_untracked();
                let from = programs.current();
                match Player::plan(&arm, program, from, programs.scale.get_untracked()) {
                    Ok(mut p) => {
                        p.set_looping(programs.looping.get_untracked());
                        programs.refusal.set(None);
                        programs.player.set_value(Some(p));
                    }
                    Err(refusal) => {
                        programs.say(
                            true,
                            "The program was checked and will not run; nothing moved.",
                        );
                        programs.refusal.set(Some(refusal));
                        return;
                    }
                }
            }
            let mut result = Ok(());
            programs.player.update_value(|p| {
                if let Some(p) = p {
                    result = then(p);
                }
            });
            match result {
                Ok(()) => programs.notice.set(None),
                Err(refusal) => {
                    programs.say(true, "The program will not start over; nothing moved.");
                    programs.refusal.set(Some(refusal));
                }
            }
            programs.show();
        };
    let pause = move |_| {
        programs.player.update_value(|p| {
            if let Some(p) = p {
                p.pause();
            }
        });
        programs.show();
    };
    let place: PlaceTarget = expect_context();
    // The arm back to the target form, the target put where the arm is (so it does not swing
    // back to the old target).
    let release = move |_| {
        if let Some(h) = programs.held.get_untracked() {
            let arm = programs.arm.get_untracked();
            let tip = arm.tip(&h.pose.joints);
            let pitch = arm.tool_pitch(&h.pose.joints).to_degrees();
            place.place(Some(tip), Some(Some(pitch)));
        }
        programs.forget_plan();
        programs.held.set(None);
        programs.say(
            false,
            "The target form drives the arm again, from where it was.",
        );
    };
    let on_scale = move |ev: leptos::ev::Event| {
        let Ok(scale) = event_target_value(&ev).parse::<f32>() else {
            return;
        };
        let mut result = Ok(());
        programs.player.update_value(|p| {
            if let Some(p) = p {
                result = p.set_scale(scale);
            }
        });
        match result {
            Ok(()) => programs.scale.set(scale),
            Err(why) => programs.say(true, why),
        }
        programs.show();
    };
    let on_loop = move |ev: leptos::ev::Event| {
        let on = event_target_checked(&ev);
        programs.looping.set(on);
        programs.player.update_value(|p| {
            if let Some(p) = p {
                p.set_looping(on);
            }
        });
    };

    // The clock: every tick moves a playing program on by the time since the last.
    let last = StoredValue::new(now_ms());
    let tick = move || {
        let now = now_ms();
        let dt = ((now - last.get_value()) / 1000.0) as f32;
        last.set_value(now);
        let playing = programs
            .player
            .with_value(|p| p.as_ref().is_some_and(|p| p.state() == PlayState::Playing));
        if !playing {
            return;
        }
        let mut result = Ok(());
        programs.player.update_value(|p| {
            if let Some(p) = p {
                result = p.tick(dt);
            }
        });
        if let Err(refusal) = result {
            programs.say(
                true,
                "The loop will not start over; the arm holds at the end.",
            );
            programs.refusal.set(Some(refusal));
        }
        programs.show();
    };
    let interval = set_interval_with_handle(tick, Duration::from_secs_f32(1.0 / TICK_HZ)).ok();
    on_cleanup(move || {
        if let Some(i) = interval {
            i.clear();
        }
    });
    // Stop halts playback: Escape anywhere, or the link halted (its stop bar).
    let escape = window_event_listener(leptos::ev::keydown, move |ev| {
        if ev.key() == "Escape" {
            programs.halt();
        }
    });
    on_cleanup(move || escape.remove());
    Effect::new(move |_| {
        if halted() {
            programs.halt();
        }
    });

    // What the connected arm reports (°), to compare with the plan.
    let device_joints = move || {
        link.and_then(|l| l.with(|v| v.device_joints()))
            .map(|j| wire_to_pose(j).to_degrees())
    };
    let state = move || programs.play.with(|p| p.state);
    let state_name = move || match state() {
        None => "idle",
        Some(PlayState::Playing) => "playing",
        Some(PlayState::Paused) => "paused",
        Some(PlayState::Finished) => "finished",
    };
    let describe = move || {
        let p: PlayView = programs.play.get();
        let names = programs.draft.with(|d| {
            d.waypoints()
                .get(p.waypoint)
                .map(|w| w.name.clone())
                .unwrap_or_default()
        });
        match p.state {
            None => "Not planned: Play checks the whole program first.".to_owned(),
            Some(s) => format!(
                "{} · {} of {} s · waypoint {} ({names}){}",
                match s {
                    PlayState::Playing => "playing",
                    PlayState::Paused => "paused",
                    PlayState::Finished => "finished",
                },
                fixed(p.t_s, 1),
                fixed(p.duration_s, 1),
                p.waypoint + 1,
                if p.laps > 0 {
                    format!(" · lap {}", p.laps + 1)
                } else {
                    String::new()
                }
            ),
        }
    };
    view! {
        <div class="program-play" role="group" aria-label="Playback">
            <button
                type="button"
                id="program-play"
                disabled=move || state() == Some(PlayState::Playing)
                on:click=move |_| with_player(Player::play)
            >
                "Play"
            </button>
            <button
                type="button"
                id="program-pause"
                disabled=move || state() != Some(PlayState::Playing)
                on:click=pause
            >
                "Pause"
            </button>
            <button type="button" id="program-step" on:click=move |_| with_player(Player::step)>
                "Step"
            </button>
            <label class="program-field">
                <input type="checkbox" id="program-loop" on:change=on_loop />
                " Loop"
            </label>
            <label class="program-field">
                <span>"Speed"</span>
                <select id="program-speed" on:change=on_scale>
                    {SCALES
                        .iter()
                        .map(|s| {
                            view! {
                                <option value=s.to_string() selected=*s == 1.0>
                                    {format!("{:.0}%", s * 100.0)}
                                </option>
                            }
                        })
                        .collect_view()}
                </select>
            </label>
            <button
                type="button"
                id="program-release"
                disabled=move || programs.held.with(Option::is_none)
                on:click=release
            >
                "Back to the target"
            </button>
        </div>
        <p
            id="program-state"
            class="program-state"
            data-state=state_name
            data-t=move || programs.play.with(|p| format!("{:.3}", p.t_s))
            data-waypoint=move || programs.play.with(|p| p.waypoint.to_string())
            data-laps=move || programs.play.with(|p| p.laps.to_string())
            role="status"
        >
            {describe}
        </p>
        <p id="program-refusal" class="program-refusal" role="alert" hidden=move || programs.refusal.with(Option::is_none)>
            {move || {
                programs
                    .refusal
                    .with(|r| r.as_ref().map(|r| format!("Will not run: {}", r.text)))
            }}
        </p>
        <p
            id="program-device"
            class="program-device"
            hidden=move || device_joints().is_none()
            data-joints=move || {
                device_joints()
                    .map(|d| d.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(","))
            }
        >
            {move || {
                device_joints()
                    .map(|d| {
                        let list: Vec<String> = d.iter().map(|v| fixed(*v, 1)).collect();
                        format!("The connected arm reports joints {}°.", list.join(", "))
                    })
            }}
        </p>
        <p class="link-note">
            "Play checks every waypoint and move first; it then goes to the program's start slowly (at most 30°/s). The 3D view, the virtual arm and a USB arm all follow the same trajectory. Stop (Esc) pauses it."
        </p>
    }
}
