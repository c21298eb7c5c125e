//! The arm behind both front ends: its state, limits, on-device IK, motion, outputs and stored
//! configuration. [`Machine::execute`] handles every [`Command`] once, however it arrived.
//!
//! A configuration change applies at once and is not stored: only [`Command::StoreConfig`]
//! writes the configuration in force to the flash, and [`Command::LoadConfig`] puts the stored
//! one back. The machine keeps a copy of what the flash holds, so the status can say whether a
//! power cycle would lose anything ([`Flags::UNSTORED`]).
//!
//! The stored program ([`super::program`]) runs here too: while it runs, [`Machine::tick`] puts
//! the commanded pose on its samples instead of ticking the motion, every command that would move
//! the arm, change the configuration or touch the program is refused
//! ([`Reason::ProgramRunning`]), and stop, detach or the watchdog end it for good.

use ik_core::motion::{Limits, Motion, Plan};
use ik_core::proto::{
    ConfigError, ConfigItem, DeviceConfig, Flags, Reason, State, WatchdogAction, WatchdogConfig,
};
use ik_core::{Arm, IkError, Joint, Pose, ServoError, Solver, Target};

use super::command::{Command, ConfigChange};
use super::program::Programs;
use super::reply::{Done, Outcome, Refusal};
use super::report::Report;
use super::soft_start::SoftStart;
use crate::storage::{self, Storage};

/// The arm and its configuration record.
pub(super) struct Machine<S> {
    storage: S,
    config: DeviceConfig,
    /// What `config` describes, and its solver.
    arm: Arm,
    solver: Solver,
    motion: Motion,
    state: State,
    soft_start: SoftStart,
    /// Pulse width per servo (µs), base first; 0 where the output is off.
    pulses_us: [f32; 6],
    /// What the flash holds (read at power-up, written by each store); `None` when nothing
    /// usable is stored, so the arm powers up with the factory configuration.
    stored: Option<DeviceConfig>,
    /// The last store (of the configuration or a program) failed.
    storage_failed: bool,
    /// The stored program, an upload, a run.
    programs: Programs,
}

fn motion_limits(config: &DeviceConfig) -> Limits {
    Limits::from_speeds(config.max_speeds())
}

/// The factory configuration's motion at its park pose.
pub(super) fn factory_motion() -> Motion {
    let paper = DeviceConfig::paper();
    Motion::new(
        paper.park(),
        motion_limits(&paper),
        ik_core::motion::TICK_HZ,
    )
    .expect("the factory configuration is valid (checked by `factory_config_is_valid`)")
}

impl<S: Storage> Machine<S> {
    /// Loads the configuration from `storage` (factory defaults if it holds none usable); the
    /// arm rests in its park pose, every output off, the soft start waiting for the first tick.
    pub(super) fn power_up(mut storage: S) -> Self {
        let stored = storage::load_config(&mut storage).ok();
        let programs = Programs::power_up(&mut storage);
        let config = stored.unwrap_or_else(DeviceConfig::paper);
        let arm = config.to_arm();
        // A loaded configuration was validated, so its speeds and park pose make a valid motion;
        // the factory one is checked by a test.
        let motion = Motion::new(
            config.park(),
            motion_limits(&config),
            ik_core::motion::TICK_HZ,
        )
        .unwrap_or_else(|_| factory_motion());
        Self {
            storage,
            config,
            solver: Solver::new(&arm),
            arm,
            motion,
            state: State::Starting,
            soft_start: SoftStart::new(),
            pulses_us: [0.0; 6],
            stored,
            storage_failed: false,
            programs,
        }
    }

    // ---- what it reports --------------------------------------------------------------------

    pub(super) const fn state(&self) -> State {
        self.state
    }

    pub(super) const fn config(&self) -> &DeviceConfig {
        &self.config
    }

    pub(super) const fn arm(&self) -> &Arm {
        &self.arm
    }

    pub(super) const fn storage(&self) -> &S {
        &self.storage
    }

    pub(super) const fn programs(&self) -> &Programs {
        &self.programs
    }

    /// The commanded pose this tick.
    pub(super) fn pose(&self) -> Pose {
        self.motion.position()
    }

    /// The pose the joints are heading for.
    pub(super) fn target(&self) -> Pose {
        self.motion.target()
    }

    pub(super) fn attached(&self) -> [bool; 6] {
        self.soft_start.attached()
    }

    pub(super) const fn pulses_us(&self) -> [f32; 6] {
        self.pulses_us
    }

    /// The pulses to the nearest microsecond, as the status and `M114` show them.
    pub(super) fn rounded_pulses_us(&self) -> [u16; 6] {
        self.pulses_us.map(|us| (us + 0.5) as u16)
    }

    /// Nothing usable is stored: a power cycle brings the factory configuration.
    pub(super) const fn factory_defaults(&self) -> bool {
        self.stored.is_none()
    }

    /// Whether the configuration in force differs from what a power cycle would bring back.
    pub(super) fn unstored(&self) -> bool {
        self.config != self.stored.unwrap_or_else(DeviceConfig::paper)
    }

    /// [`Flags::CONFIG_DEFAULTS`], [`Flags::STORAGE_ERROR`] and [`Flags::UNSTORED`], as they
    /// stand.
    pub(super) fn flags(&self) -> u8 {
        let bit = |on: bool, flag: u8| if on { flag } else { 0 };
        bit(self.factory_defaults(), Flags::CONFIG_DEFAULTS)
            | bit(self.storage_failed, Flags::STORAGE_ERROR)
            | bit(self.unstored(), Flags::UNSTORED)
            | bit(self.programs.is_running(), Flags::PROGRAM)
    }

    // ---- time -------------------------------------------------------------------------------

    /// The first tick: the power-up soft start begins, unless a detach came first (then the
    /// outputs stay off until an attach or home).
    pub(super) fn begin_soft_start(&mut self, now_ms: u32) {
        if self.state == State::Starting {
            self.soft_start.begin(now_ms);
        }
    }

    /// One tick: the soft start, the motion, the state it leaves, the pulses.
    pub(super) fn tick(&mut self, now_ms: u32) {
        if self.soft_start.step(now_ms) && self.state == State::Starting {
            let _ = self
                .motion
                .set_target(self.config.home(), SoftStart::plan());
        }
        if self.programs.is_running() {
            // The run's sample is the commanded pose, at rest in the motion so that a stop holds
            // exactly there.
            match self.programs.tick(&self.solver) {
                Some((pose, done)) => {
                    let _ = self.motion.reset(pose);
                    if done {
                        self.state = State::Idle;
                    }
                }
                None => self.state = State::Idle,
            }
            self.update_pulses();
            return;
        }
        self.motion.tick();
        let settled = self.motion.is_settled();
        match self.state {
            State::Moving if settled => self.state = State::Idle,
            State::Starting if settled && !self.soft_start.is_running() => {
                self.state = State::Idle;
            }
            _ => {}
        }
        self.update_pulses();
    }

    fn update_pulses(&mut self) {
        // The motion runs in landed joints; the servos are told them less the gravity sag (the
        // identity on a rigid arm): one place for every move, streamed, solved or programmed.
        let angles = self.arm.servo_pose(self.motion.position()).to_array();
        let attached = self.soft_start.attached();
        for joint in Joint::ALL {
            let index = joint.index();
            self.pulses_us[index] = if attached[index] {
                let channel = &self.arm.calibration.channels[index];
                // Limits were checked to map inside the pulse range; clamp anyway so rounding
                // at a limit can never reach the servo as an out-of-range pulse.
                match channel.pulse_us(joint, angles[index]) {
                    Ok(us) => us,
                    Err(ServoError::PulseOutOfRange { pulse_us, .. }) if pulse_us.is_finite() => {
                        pulse_us.clamp(channel.min_us, channel.max_us)
                    }
                    // No usable pulse: the servo keeps the last one.
                    Err(_) => self.pulses_us[index],
                }
            } else {
                0.0
            };
        }
    }

    // ---- the watchdog's actions ---------------------------------------------------------------

    /// A valid frame after the watchdog held the arm: it resumes.
    pub(super) fn resume_from_hold(&mut self) {
        if self.state == State::Holding {
            self.state = if self.motion.is_settled() {
                State::Idle
            } else {
                State::Moving
            };
        }
    }

    /// The watchdog fired: hold or detach, as configured. Returns whether that changed anything.
    pub(super) fn watchdog_fired(&mut self) -> bool {
        match self.config.watchdog.action {
            WatchdogAction::Hold if matches!(self.state, State::Idle | State::Moving) => {
                self.programs.stop();
                self.motion.hold();
                self.state = State::Holding;
                true
            }
            WatchdogAction::Detach if self.state != State::Detached => {
                self.detach();
                true
            }
            _ => false,
        }
    }

    // ---- commands -----------------------------------------------------------------------------

    /// Handles one command, from either front end; a refusal changes nothing.
    pub(super) fn execute(&mut self, command: Command, now_ms: u32) -> Outcome {
        if self.programs.is_running() && command.waits_for_program() {
            return Err(Refusal::Reason(Reason::ProgramRunning));
        }
        match command {
            Command::MoveJoints { joints, plan } => {
                let mut target = self.motion.target();
                for (joint, given) in Joint::ALL.into_iter().zip(joints) {
                    if let Some(angle) = given {
                        target = target.with(joint, angle);
                    }
                }
                self.move_joints(target, plan)?;
            }
            Command::MoveTo {
                x,
                y,
                z,
                pitch,
                plan,
            } => {
                let here = self.arm.tip(&self.motion.target().joints);
                let target = Target::new(
                    x.unwrap_or(here[0]),
                    y.unwrap_or(here[1]),
                    z.unwrap_or(here[2]),
                )
                .with_pitch(pitch);
                self.move_to(target, plan)?;
            }
            Command::Home => self.home(now_ms)?,
            Command::Stop => self.stop(),
            Command::Attach => self.attach(now_ms),
            Command::Detach => self.detach(),
            Command::Configure(change) => self.configure(change)?,
            Command::StoreConfig => self.store()?,
            Command::LoadConfig => {
                let stored = self.stored.unwrap_or_else(DeviceConfig::paper);
                self.apply_config(stored)?;
            }
            Command::Heartbeat => {}
            Command::Report(report) => return Ok(Done::Report(report)),
            Command::BeginProgram {
                count,
                name,
                limits,
            } => self.programs.begin(count, name, limits)?,
            Command::ProgramWaypoint { index, waypoint } => {
                self.programs.add(index, waypoint)?;
            }
            Command::StoreProgram { crc } => {
                self.store_program(crc)?;
                return Ok(Done::Report(Report::Program));
            }
            Command::RunProgram => self.run_program()?,
        }
        Ok(Done::Accepted)
    }

    /// Whether moves are accepted now.
    fn can_move(&self) -> Result<(), Refusal> {
        match self.state {
            State::Starting => Err(Refusal::Reason(Reason::Busy)),
            State::Stopped => Err(Refusal::Reason(Reason::Stopped)),
            State::Detached => Err(Refusal::Reason(Reason::Detached)),
            State::Idle | State::Moving | State::Holding => Ok(()),
        }
    }

    fn start_moving(&mut self, target: Pose, plan: Plan) -> Result<(), Refusal> {
        // Finite, in-limit targets and validated plans: `set_target` cannot refuse these, but if
        // it did, nothing moves and the host hears about it.
        self.motion
            .set_target(target, plan)
            .map_err(|_| Refusal::Reason(Reason::InvalidConfig))?;
        if !self.motion.is_settled() {
            self.state = State::Moving;
        } else if self.state == State::Holding {
            self.state = State::Idle;
        }
        Ok(())
    }

    /// ik-core's limit check ([`Arm::check_limits`]); a refusal names the configured range.
    fn check_limits(&self, target: Pose) -> Result<Pose, Refusal> {
        self.arm.check_limits(&target).map_err(|e| match e {
            IkError::JointLimit { joint, .. } => {
                let configured = self.config.joints[joint.index()];
                Refusal::JointLimit {
                    joint: joint.index() as u8,
                    min_cdeg: configured.min_cdeg,
                    max_cdeg: configured.max_cdeg,
                }
            }
            other => Refusal::Ik(other),
        })
    }

    fn move_joints(&mut self, target: Pose, plan: Plan) -> Result<(), Refusal> {
        self.can_move()?;
        let target = self.check_limits(target)?;
        self.start_moving(target, plan)
    }

    /// Solves on the device and moves; wrist roll and gripper keep their targets.
    fn move_to(&mut self, target: Target, plan: Plan) -> Result<(), Refusal> {
        self.can_move()?;
        let current = self.motion.target();
        let solution = self
            .solver
            .solve_near(target, &current.joints)
            .map_err(Refusal::Ik)?;
        let next = self.check_limits(current.with_joints(solution.joints))?;
        self.start_moving(next, plan)
    }

    fn home(&mut self, now_ms: u32) -> Result<(), Refusal> {
        match self.state {
            State::Detached => {
                self.begin_attach(now_ms, true);
                Ok(())
            }
            State::Starting => Ok(()),
            _ => {
                self.state = State::Idle;
                self.start_moving(self.config.home(), Plan::together())
            }
        }
    }

    fn stop(&mut self) {
        self.programs.stop();
        self.motion.hold();
        self.soft_start.skip_home();
        if self.state != State::Detached {
            self.state = State::Stopped;
        }
    }

    fn attach(&mut self, now_ms: u32) {
        match self.state {
            State::Detached => self.begin_attach(now_ms, false),
            State::Stopped | State::Holding => {
                self.state = if self.soft_start.is_running() {
                    State::Starting
                } else {
                    State::Idle
                };
            }
            _ => {}
        }
    }

    /// Soft start from the last commanded pose.
    fn begin_attach(&mut self, now_ms: u32, then_home: bool) {
        self.motion.hold();
        self.soft_start.restart(now_ms, then_home);
        self.state = State::Starting;
    }

    fn detach(&mut self) {
        self.programs.stop();
        self.motion.hold();
        self.soft_start.power_off();
        self.state = State::Detached;
        self.pulses_us = [0.0; 6];
    }

    /// The configuration `change` asks for, validated and in force (not stored).
    fn configure(&mut self, change: ConfigChange) -> Result<(), Refusal> {
        let current = self.config;
        let next = match change {
            ConfigChange::Item(item) => current.with_item(&item),
            ConfigChange::Joint { joint, settings } => {
                match current.joints.get(usize::from(joint)) {
                    Some(config) => current.with_item(&ConfigItem::Joint {
                        joint,
                        config: settings.apply(*config),
                    }),
                    None => Err(ConfigError::UnknownJoint { joint }),
                }
            }
            ConfigChange::Watchdog { timeout_ms, detach } => {
                let watchdog = current.watchdog;
                current.with_item(&ConfigItem::Watchdog(WatchdogConfig {
                    timeout_ms: timeout_ms.unwrap_or(watchdog.timeout_ms),
                    action: match detach {
                        Some(true) => WatchdogAction::Detach,
                        Some(false) => WatchdogAction::Hold,
                        None => watchdog.action,
                    },
                }))
            }
            ConfigChange::FactoryReset => Ok(DeviceConfig::paper()),
        }
        .map_err(Refusal::Config)?;
        self.apply_config(next)
    }

    /// Writes the configuration in force to the flash and reads it back; on any failure the
    /// flash's record is whatever the medium kept (the CRC rejects a torn one at power-up) and
    /// the copy of it here is unchanged.
    fn store(&mut self) -> Result<(), Refusal> {
        let written = storage::store_config(&mut self.storage, &self.config)
            .ok()
            .and_then(|()| storage::load_config(&mut self.storage).ok());
        if written != Some(self.config) {
            self.storage_failed = true;
            return Err(Refusal::Reason(Reason::StorageFailed));
        }
        self.storage_failed = false;
        self.stored = written;
        Ok(())
    }

    /// Checks the upload, plans it on this arm from home and stores it (see [`Programs::store`]).
    fn store_program(&mut self, crc: Option<u32>) -> Result<(), Refusal> {
        let result = self.programs.store(
            &mut self.storage,
            crc,
            &self.solver,
            self.config.max_speeds(),
            self.config.home(),
        );
        match result {
            Err(Refusal::Reason(Reason::ProgramNotStored)) => self.storage_failed = true,
            Ok(()) => self.storage_failed = false,
            Err(_) => {}
        }
        result
    }

    /// Starts the stored program from where the arm rests.
    fn run_program(&mut self) -> Result<(), Refusal> {
        match self.state {
            State::Starting => return Err(Refusal::Reason(Reason::Busy)),
            State::Stopped => return Err(Refusal::Reason(Reason::Stopped)),
            State::Detached => return Err(Refusal::Reason(Reason::Detached)),
            State::Moving => return Err(Refusal::Reason(Reason::Moving)),
            State::Idle | State::Holding => {}
        }
        let here = self.motion.position();
        self.programs
            .start(&self.solver, self.config.max_speeds(), here)?;
        self.motion.hold();
        self.state = State::Moving;
        Ok(())
    }

    /// Whether a stored program is running.
    pub(super) const fn program_running(&self) -> bool {
        self.programs.is_running()
    }

    /// Puts `next` in force, validated: new limits, solver and speeds; a target outside the new
    /// limits is brought inside them.
    fn apply_config(&mut self, next: DeviceConfig) -> Result<(), Refusal> {
        next.validate().map_err(Refusal::Config)?;
        self.config = next;
        self.arm = next.to_arm();
        self.solver = Solver::new(&self.arm);
        let _ = self.motion.set_limits(motion_limits(&next));
        // Bring a target outside the new limits back inside them.
        let target = self.motion.target().to_array();
        let mut clamped = target;
        for (angle, limit) in clamped.iter_mut().zip(self.arm.limits) {
            *angle = angle.clamp(limit.min, limit.max);
        }
        let (target, clamped) = (Pose::from_array(target), Pose::from_array(clamped));
        if clamped != target {
            if self.state == State::Detached {
                let _ = self.motion.reset(clamped);
            } else {
                let _ = self.motion.set_target(clamped, Plan::together());
                if matches!(self.state, State::Idle | State::Holding) {
                    self.state = State::Moving;
                }
            }
        }
        Ok(())
    }
}
