//! Playback: Play, Pause, Step, Loop, the speed scale, and handing the arm back to the target;
//! the page's clock at 50 Hz moves the player on, and a stop (the stop bar, Escape) halts it.

use std::time::Duration;

use ik_core::motion::TICK_HZ;
use ik_core::proto::config::wire_to_pose;
use leptos::prelude::*;

use super::super::connection::DeviceLink;
use super::super::context::PlaceTarget;
use super::{PlayView, Programs};
use crate::i18n::{number, t, t_with};
use crate::link::now_ms;
use crate::programs::number_list;
use crate::programs::player::{PlayState, Player};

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
                programs.say(true, t("programs.arm_stopped"));
                return;
            }
            if programs.player.with_value(Option::is_none) {
                let program = match programs.draft.with_untracked(|d| d.program()) {
                    Ok(p) => p,
                    Err(why) => {
                        programs.say(true, t_with("programs.nothing_to_play", &[("why", &why)]));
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
                        programs.say(true, t("programs.will_not_run_checked"));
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
                    programs.say(true, t("programs.will_not_start_over"));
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
        programs.say(false, t("programs.released"));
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
            programs.say(true, t("programs.loop_will_not_restart"));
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
            None => t("programs.not_planned"),
            Some(s) => {
                let state = match s {
                    PlayState::Playing => t("programs.state_playing"),
                    PlayState::Paused => t("programs.state_paused"),
                    PlayState::Finished => t("programs.state_finished"),
                };
                let lap = if p.laps > 0 {
                    t_with("programs.lap", &[("n", &(p.laps + 1))])
                } else {
                    String::new()
                };
                t_with(
                    "programs.play_state",
                    &[
                        ("state", &state),
                        ("t", &number(p.t_s, 1)),
                        ("duration", &number(p.duration_s, 1)),
                        ("n", &(p.waypoint + 1)),
                        ("name", &names),
                        ("lap", &lap),
                    ],
                )
            }
        }
    };
    view! {
        <div class="program-play" role="group" aria-label=move || t("programs.playback_label")>
            <button
                type="button"
                id="program-play"
                disabled=move || state() == Some(PlayState::Playing)
                on:click=move |_| with_player(Player::play)
            >
                {move || t("programs.play")}
            </button>
            <button
                type="button"
                id="program-pause"
                disabled=move || state() != Some(PlayState::Playing)
                on:click=pause
            >
                {move || t("programs.pause")}
            </button>
            <button type="button" id="program-step" on:click=move |_| with_player(Player::step)>
                {move || t("programs.step")}
            </button>
            <label class="program-field">
                <input type="checkbox" id="program-loop" on:change=on_loop />
                " "
                {move || t("programs.loop")}
            </label>
            <label class="program-field">
                <span>{move || t("programs.speed")}</span>
                <select id="program-speed" on:change=on_scale>
                    {SCALES
                        .iter()
                        .map(|s| {
                            let percent = *s * 100.0;
                            view! {
                                <option value=s.to_string() selected=*s == 1.0>
                                    {move || {
                                        t_with("programs.speed_option", &[("n", &number(percent, 0))])
                                    }}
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
                {move || t("programs.release")}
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
                    .with(|r| {
                        r.as_ref()
                            .map(|r| t_with("programs.will_not_run", &[("why", &r.text)]))
                    })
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
                        let list = number_list(d.iter().copied(), 1);
                        t_with("programs.device_joints", &[("list", &list)])
                    })
            }}
        </p>
        <p class="link-note">
            {move || t("programs.play_note")}
        </p>
    }
}
