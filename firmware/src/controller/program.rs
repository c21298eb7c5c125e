//! The stored program on the arm: the upload under way, the copy of what the flash holds, and a
//! run ticking through its planned segments.
//!
//! Why it is built this way:
//!
//! - **An upload is staged.** Waypoints arrive one frame (or line) each into a buffer of their
//!   own; only a store that passes every check (all waypoints there, the CRC, the plan) replaces
//!   the stored program, so a cut, corrupt or impossible upload leaves the old one working.
//! - **Planned on this arm before it is stored.** [`plan_into`] runs on the device's own arm
//!   from its home pose, the way `reachlab program` plans: a program the arm cannot run never
//!   reaches the flash. A run plans again from the pose the arm is in, since the safe start's
//!   path depends on it.
//! - **A run is the CLI's samples.** Each tick `k` of a run puts the commanded pose at
//!   [`pose_at`] of `k / TICK_HZ` seconds, the time and the call `Trajectory::samples` uses, so
//!   the arm follows the same 50 Hz samples `reachlab program --csv` prints (tested).
//! - **No allocation.** The segments of the longest program ([`SEGMENTS`], about 13 KB on the
//!   C3) live here once; the upload and the stored copy are fixed-size too.

use ik_core::motion::TICK_HZ;
use ik_core::program::stored::{
    PROGRAM_CAPACITY, ProgramInfo, ProgramName, StoredError, StoredLimits, StoredProgram,
    StoredWaypoint,
};
use ik_core::program::{PlanLimits, Segment, plan_into, pose_at, segments_needed};
use ik_core::proto::Reason;
use ik_core::{Pose, Solver};

use super::reply::Refusal;
use crate::storage::{self, Storage};

/// Segments the longest stored program can plan into.
pub(super) const SEGMENTS: usize = segments_needed(PROGRAM_CAPACITY);

/// An upload under way.
#[derive(Clone, Copy)]
struct Upload {
    program: StoredProgram,
    /// How many waypoints the begin announced.
    count: u8,
}

/// A run under way.
#[derive(Clone, Copy)]
struct Run {
    /// Ticks since it started; the pose shown is the sample at this tick.
    tick: u32,
    /// The tick of its last sample.
    ticks: u32,
    /// How many of the segments it uses.
    segments: usize,
    /// The waypoint the arm moves to or stays at now.
    waypoint: u8,
}

/// The upload, the stored program and the run.
pub(super) struct Programs {
    /// What the flash holds (read at power-up, replaced by each store).
    stored: Option<StoredProgram>,
    /// Why nothing was loaded at power-up, for the report.
    load_error: Option<StoredError>,
    upload: Option<Upload>,
    run: Option<Run>,
    segments: [Segment; SEGMENTS],
}

/// The program's limits, no faster than each joint's configured speed (rad/s).
fn plan_limits(limits: &StoredLimits, speeds: [f32; 6]) -> PlanLimits {
    let mut plan = limits.to_plan_limits();
    for (limit, speed) in plan.joints.max_speed.iter_mut().zip(speeds) {
        *limit = limit.min(speed);
    }
    plan
}

/// Ticks of a run lasting `seconds`, rounded up (as `Trajectory::ticks`: the slack keeps f32
/// error in the segments' sum from adding one).
fn ticks_for(seconds: f32) -> u32 {
    let exact = seconds * TICK_HZ;
    let whole = exact as u32;
    if (whole as f32) < exact - 1e-3 {
        whole + 1
    } else {
        whole
    }
}

impl Programs {
    /// Reads the stored program (none when the record does not load; why is kept).
    pub(super) fn power_up(storage: &mut impl Storage) -> Self {
        let (stored, load_error) = match storage::load_program(storage) {
            Ok(program) => (Some(program), None),
            Err(error) => (None, Some(error)),
        };
        Self {
            stored,
            load_error,
            upload: None,
            run: None,
            segments: [Segment::default(); SEGMENTS],
        }
    }

    pub(super) const fn is_running(&self) -> bool {
        self.run.is_some()
    }

    /// The stored program, if any.
    pub(super) const fn stored(&self) -> Option<&StoredProgram> {
        self.stored.as_ref()
    }

    /// Why no program was loaded at power-up (`None` once one is stored).
    pub(super) const fn load_error(&self) -> Option<StoredError> {
        self.load_error
    }

    /// How many waypoints of how many the upload under way has.
    pub(super) fn upload_progress(&self) -> Option<(usize, u8)> {
        self.upload.map(|u| (u.program.len(), u.count))
    }

    /// What [`ik_core::proto::DeviceMessage::Program`] says.
    pub(super) fn info(&self) -> ProgramInfo {
        let mut info = self.stored.map(|p| p.info()).unwrap_or_default();
        if let Some(run) = self.run {
            info.running = true;
            info.waypoint = run.waypoint;
        }
        info
    }

    /// Begins an upload of `count` waypoints, dropping any under way.
    pub(super) fn begin(
        &mut self,
        count: u8,
        name: ProgramName,
        limits: StoredLimits,
    ) -> Result<(), Refusal> {
        if usize::from(count) > PROGRAM_CAPACITY {
            return Err(Refusal::Reason(Reason::ProgramTooLong));
        }
        if count == 0 {
            return Err(Refusal::Program(StoredError::NoWaypoints));
        }
        if !limits.is_valid() {
            return Err(Refusal::Program(StoredError::Limits));
        }
        self.upload = Some(Upload {
            program: StoredProgram::new(name, limits),
            count,
        });
        Ok(())
    }

    /// The upload's next waypoint.
    pub(super) fn add(&mut self, index: u8, waypoint: StoredWaypoint) -> Result<(), Refusal> {
        let upload = self
            .upload
            .as_mut()
            .ok_or(Refusal::Reason(Reason::UploadNotBegun))?;
        let received = upload.program.len() as u8;
        if index != received || received >= upload.count {
            return Err(Refusal::Reason(Reason::UploadOutOfOrder {
                expected: received,
            }));
        }
        upload.program.push(waypoint).map_err(Refusal::Program)
    }

    /// Checks the upload (every waypoint, `crc` if given, the plan on `solver`'s arm from `home`)
    /// and writes it to `storage`, read back; then it is the stored program. A refusal changes
    /// nothing here (the flash keeps whatever the medium kept; its CRC refuses a torn record).
    pub(super) fn store(
        &mut self,
        storage: &mut impl Storage,
        crc: Option<u32>,
        solver: &Solver,
        speeds: [f32; 6],
        home: Pose,
    ) -> Result<(), Refusal> {
        let upload = self.upload.ok_or(Refusal::Reason(Reason::UploadNotBegun))?;
        let program = upload.program;
        if program.len() < usize::from(upload.count) {
            return Err(Refusal::Reason(Reason::UploadIncomplete {
                received: program.len() as u8,
            }));
        }
        if crc.is_some_and(|crc| crc != program.crc()) {
            return Err(Refusal::Reason(Reason::ProgramCrc));
        }
        program.validate().map_err(Refusal::Program)?;
        self.plan(&program, solver, speeds, home)?;
        let written = storage::store_program(storage, &program)
            .ok()
            .and_then(|()| storage::load_program(storage).ok());
        if written != Some(program) {
            return Err(Refusal::Reason(Reason::ProgramNotStored));
        }
        self.stored = Some(program);
        self.load_error = None;
        self.upload = None;
        Ok(())
    }

    /// Plans the stored program from `from` and starts running it.
    pub(super) fn start(
        &mut self,
        solver: &Solver,
        speeds: [f32; 6],
        from: Pose,
    ) -> Result<(), Refusal> {
        let program = self.stored.ok_or(Refusal::Reason(Reason::NoProgram))?;
        let segments = self.plan(&program, solver, speeds, from)?;
        let end_s = self.segments[..segments].last().map_or(0.0, Segment::end_s);
        self.run = Some(Run {
            tick: 0,
            ticks: ticks_for(end_s),
            segments,
            waypoint: 0,
        });
        Ok(())
    }

    /// Ends a run at once; whether one was running.
    pub(super) fn stop(&mut self) -> bool {
        self.run.take().is_some()
    }

    /// The next tick of a run: the pose to command, and whether the run has ended with it;
    /// `None` when no run is under way (or it had nothing to do, and has ended).
    pub(super) fn tick(&mut self, solver: &Solver) -> Option<(Pose, bool)> {
        let run = self.run.as_mut()?;
        run.tick = run.tick.saturating_add(1).min(run.ticks);
        let t = run.tick as f32 / TICK_HZ;
        let segments = &self.segments[..run.segments.min(SEGMENTS)];
        let Some((index, pose)) = pose_at(solver, segments, t) else {
            // A program already where the arm is has no segments: it is over at once.
            self.run = None;
            return None;
        };
        run.waypoint = segments.get(index).map_or(0, |s| s.waypoint as u8);
        let done = run.tick >= run.ticks;
        if done {
            self.run = None;
        }
        Some((pose, done))
    }

    /// Plans `program` from `from` into the segments; how many it wrote.
    fn plan(
        &mut self,
        program: &StoredProgram,
        solver: &Solver,
        speeds: [f32; 6],
        from: Pose,
    ) -> Result<usize, Refusal> {
        let mut waypoints = [StoredWaypoint::default().to_waypoint(); PROGRAM_CAPACITY];
        let waypoints = program.to_waypoints(&mut waypoints);
        let limits = plan_limits(&program.limits, speeds);
        plan_into(solver, &limits, from, waypoints, &mut self.segments).map_err(Refusal::Plan)
    }
}
