//! The Programs panel's rules, plain (no Leptos): the program being edited ([`Draft`]: ik-core's
//! program file, the one format the page, the CLI and the firmware read), the waypoints recorded
//! from the page, the shipped examples, the saved programs ([`Shelf`]), playback ([`player`]) and
//! jogging ([`jog`]).
//!
//! Units at this interface are a person's: centimetres and degrees, as the file writes them.
//! Every edit is checked before it lands: a refused one says why and changes nothing.

pub mod device;
pub mod jog;
pub mod player;

#[cfg(test)]
mod tests;

use ik_core::Pose;
use ik_core::program::MoveKind;
use ik_core::program::file::{
    LimitsFile, MAX_DWELL_S, PROGRAM_FILE_VERSION, PROGRAM_FORMAT, PitchFile, Program,
    ProgramError, ProgramFile, TipFile, WaypointFile,
};

use crate::i18n::{number, t, t_with, with_active};
use crate::state::{PitchMode, Request};

/// The example programs (`assets/programs/`): a name for the list and the file's text.
pub const EXAMPLES: [(&str, &str); 3] = [
    (
        "pick-and-place",
        include_str!("../../assets/programs/pick-and-place.json"),
    ),
    ("square", include_str!("../../assets/programs/square.json")),
    ("wave", include_str!("../../assets/programs/wave.json")),
];

/// The largest program file the page reads (bytes).
pub const MAX_FILE_BYTES: f64 = 256.0 * 1024.0;

/// The most waypoints a program edited here may have (the planner's buffer grows with it).
pub const MAX_WAYPOINTS: usize = 200;

/// A program being edited: the file as written, with every edit checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Draft {
    file: ProgramFile,
}

impl Default for Draft {
    /// An empty program named "new program" (in the page's language).
    fn default() -> Self {
        Self {
            file: ProgramFile {
                format: PROGRAM_FORMAT.to_owned(),
                version: PROGRAM_FILE_VERSION,
                name: t("programs.new_program_name"),
                limits: LimitsFile::default(),
                waypoints: Vec::new(),
            },
        }
    }
}

impl Draft {
    /// Reads a program file's text: ik-core's reader and its checks of every value. A program
    /// with no waypoints yet is a draft too (one saved before anything was recorded).
    ///
    /// # Errors
    /// ik-core's words: the line and column of a syntax mistake, or the waypoint and field.
    pub fn read(text: &str) -> Result<Self, String> {
        let file = ProgramFile::from_json(text).map_err(|e| e.to_string())?;
        match file.to_program() {
            Ok(_) | Err(ProgramError::NoWaypoints) => {}
            Err(e) => return Err(e.to_string()),
        }
        if file.waypoints.len() > MAX_WAYPOINTS {
            return Err(t_with(
                "programs.too_many_waypoints",
                &[("n", &file.waypoints.len()), ("max", &MAX_WAYPOINTS)],
            ));
        }
        Ok(Self { file })
    }

    /// The file as written.
    #[must_use]
    pub fn file(&self) -> &ProgramFile {
        &self.file
    }

    /// The program's text in the file format (what Download gives and storage keeps).
    #[must_use]
    pub fn to_json(&self) -> String {
        self.file.to_json()
    }

    /// The program's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// The waypoints as written.
    #[must_use]
    pub fn waypoints(&self) -> &[WaypointFile] {
        &self.file.waypoints
    }

    /// The program checked and in ik-core's units, ready to plan.
    ///
    /// # Errors
    /// ik-core's words for the first problem (no waypoints, a limit, a waypoint's field).
    pub fn program(&self) -> Result<Program, String> {
        self.file.to_program().map_err(|e| e.to_string())
    }

    /// Renames the program.
    ///
    /// # Errors
    /// Why not: an empty name.
    pub fn rename(&mut self, name: &str) -> Result<(), String> {
        let name = name.trim();
        if name.is_empty() {
            return Err(t("programs.program_needs_name"));
        }
        name.clone_into(&mut self.file.name);
        Ok(())
    }

    /// Appends `waypoint`, named "waypoint N" in the page's language (the first N no other
    /// waypoint has).
    ///
    /// # Errors
    /// Why not: the program is full.
    pub fn record(&mut self, mut waypoint: WaypointFile) -> Result<usize, String> {
        if self.file.waypoints.len() >= MAX_WAYPOINTS {
            return Err(t_with("programs.program_full", &[("max", &MAX_WAYPOINTS)]));
        }
        let named = |n: usize| t_with("programs.new_waypoint_name", &[("n", &n)]);
        let taken = |n: usize| {
            let name = named(n);
            self.file.waypoints.iter().any(|w| w.name == name)
        };
        let n = (self.file.waypoints.len() + 1..)
            .find(|n| !taken(*n))
            .unwrap_or(1);
        waypoint.name = named(n);
        self.file.waypoints.push(waypoint);
        Ok(self.file.waypoints.len() - 1)
    }

    /// Renames waypoint `index`.
    ///
    /// # Errors
    /// Why not: no such waypoint, or an empty name.
    pub fn rename_waypoint(&mut self, index: usize, name: &str) -> Result<(), String> {
        let name = name.trim();
        if name.is_empty() {
            return Err(t("programs.waypoint_needs_name"));
        }
        let w = self.waypoint_mut(index)?;
        name.clone_into(&mut w.name);
        Ok(())
    }

    /// Sets how long the arm stays at waypoint `index`, from a box's text (s; a decimal point
    /// or comma).
    ///
    /// # Errors
    /// Why not: not a number, negative, longer than [`MAX_DWELL_S`].
    pub fn set_dwell(&mut self, index: usize, text: &str) -> Result<(), String> {
        let dwell = crate::i18n::parse_number(text);
        if dwell.is_nan() {
            return Err(t_with(
                "programs.dwell_not_number",
                &[("text", &text.trim())],
            ));
        }
        if !dwell.is_finite() || dwell < 0.0 {
            return Err(t_with(
                "programs.dwell_unusable",
                &[("dwell", &plain_number(dwell))],
            ));
        }
        if dwell > MAX_DWELL_S {
            return Err(t_with(
                "programs.dwell_too_long",
                &[
                    ("dwell", &plain_number(dwell)),
                    ("max", &plain_number(MAX_DWELL_S)),
                ],
            ));
        }
        self.waypoint_mut(index)?.dwell_s = dwell;
        Ok(())
    }

    /// Sets how waypoint `index` is reached from the one before.
    ///
    /// # Errors
    /// Why not: no such waypoint.
    pub fn set_move(&mut self, index: usize, kind: MoveKind) -> Result<(), String> {
        self.waypoint_mut(index)?.kind = kind;
        Ok(())
    }

    /// Moves waypoint `index` one place earlier (`up`) or later.
    ///
    /// # Errors
    /// Why not: no such waypoint, or it is already first (last).
    pub fn shift(&mut self, index: usize, up: bool) -> Result<(), String> {
        let n = self.file.waypoints.len();
        if index >= n {
            return Err(no_waypoint(index));
        }
        let other = if up {
            index.checked_sub(1)
        } else {
            Some(index + 1).filter(|i| *i < n)
        };
        let other = other.ok_or_else(|| {
            let n = index + 1;
            if up {
                t_with("programs.waypoint_already_first", &[("n", &n)])
            } else {
                t_with("programs.waypoint_already_last", &[("n", &n)])
            }
        })?;
        self.file.waypoints.swap(index, other);
        Ok(())
    }

    /// Deletes waypoint `index`, returning it.
    ///
    /// # Errors
    /// Why not: no such waypoint.
    pub fn delete(&mut self, index: usize) -> Result<WaypointFile, String> {
        if index >= self.file.waypoints.len() {
            return Err(no_waypoint(index));
        }
        Ok(self.file.waypoints.remove(index))
    }

    fn waypoint_mut(&mut self, index: usize) -> Result<&mut WaypointFile, String> {
        self.file
            .waypoints
            .get_mut(index)
            .ok_or_else(|| no_waypoint(index))
    }
}

fn no_waypoint(index: usize) -> String {
    t_with("programs.no_such_waypoint", &[("n", &(index + 1))])
}

/// `v` as Rust writes it shortest (`1.5`, `4000`), with the page's decimal separator: for a
/// number box's text and the numbers of a message.
#[must_use]
pub fn plain_number(v: f32) -> String {
    page_decimal(v.to_string())
}

/// A number written with a decimal point (`-0.5`), with the page's decimal separator instead.
#[must_use]
pub fn page_decimal(text: String) -> String {
    let decimal = with_active(|a| a.numbers.decimal);
    if decimal == '.' {
        text
    } else {
        text.replace('.', decimal.encode_utf8(&mut [0; 4]))
    }
}

/// What separates the numbers of a list in the page's number style: `, ` (`1.5, 2`), or `; `
/// where the decimal separator is a comma (`1,5; 2`).
#[must_use]
pub fn list_separator() -> &'static str {
    if with_active(|a| a.numbers.decimal == ',') {
        "; "
    } else {
        ", "
    }
}

/// `values` with `decimals` places each, in the page's number style, as a list.
#[must_use]
pub fn number_list(values: impl IntoIterator<Item = f32>, decimals: usize) -> String {
    let list: Vec<String> = values.into_iter().map(|v| number(v, decimals)).collect();
    list.join(list_separator())
}

/// A waypoint at the page's target: the target boxes' X, Y, Z and pitch policy, with the wrist
/// roll and gripper of `held` (the pose the arm holds them at), a joint move, no dwell.
#[must_use]
pub fn at_target(request: &Request, held: &Pose) -> WaypointFile {
    let pitch_deg = match request.mode {
        PitchMode::Auto => PitchFile::Auto,
        PitchMode::Fixed => PitchFile::Degrees(rounded(request.pitch_deg)),
    };
    let [roll, gripper] = [held.wrist_roll, held.gripper].map(|r| rounded(r.to_degrees()));
    WaypointFile {
        name: String::new(),
        tip: Some(TipFile {
            x_cm: rounded(request.x),
            y_cm: rounded(request.y),
            z_cm: rounded(request.z),
            pitch_deg,
        }),
        joints_deg: None,
        kind: MoveKind::Joint,
        dwell_s: 0.0,
        gripper_deg: Some(gripper),
        wrist_roll_deg: Some(roll),
    }
}

/// A waypoint at `pose`: all six joints (°, to a hundredth), a joint move, no dwell.
#[must_use]
pub fn at_pose(pose: &Pose) -> WaypointFile {
    WaypointFile {
        name: String::new(),
        tip: None,
        joints_deg: Some(pose.to_degrees().map(rounded)),
        kind: MoveKind::Joint,
        dwell_s: 0.0,
        gripper_deg: None,
        wrist_roll_deg: None,
    }
}

/// `v` to a hundredth, so a recorded file reads as a person would write it.
fn rounded(v: f32) -> f32 {
    (v * 100.0).round() / 100.0
}

/// What a waypoint's goal says, for the list (in the page's language and number style):
/// "tip (18, −8, 6) cm, pitch −90°" or "joints 0, 90, −30, −60, 0, 90°".
#[must_use]
pub fn goal_text(w: &WaypointFile) -> String {
    match (&w.tip, &w.joints_deg) {
        (Some(tip), _) => {
            let pitch = match tip.pitch_deg {
                PitchFile::Auto => t("programs.goal_pitch_auto"),
                PitchFile::Degrees(d) => format!("{}°", number(d, 1)),
            };
            let xyz = number_list([tip.x_cm, tip.y_cm, tip.z_cm], 1);
            let mut s = t_with("programs.goal_tip", &[("xyz", &xyz), ("pitch", &pitch)]);
            if let Some(g) = w.gripper_deg {
                s.push_str(&t_with("programs.goal_gripper", &[("deg", &number(g, 1))]));
            }
            s
        }
        (None, Some(j)) => t_with(
            "programs.goal_joints",
            &[("list", &number_list(j.iter().copied(), 1))],
        ),
        (None, None) => t("programs.goal_none"),
    }
}

/// The programs saved in this browser: each one's file text under its name, kept as one JSON
/// array of program files.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shelf {
    programs: Vec<Draft>,
}

impl Shelf {
    /// Reads the stored text back.
    ///
    /// # Errors
    /// Why it does not read (the caller keeps the text aside rather than overwrite it).
    pub fn restore(text: &str) -> Result<Self, String> {
        let files: Vec<serde_json::Value> = serde_json::from_str(text)
            .map_err(|e| t_with("programs.saved_do_not_read", &[("why", &e)]))?;
        let mut programs = Vec::with_capacity(files.len());
        for f in files {
            programs.push(Draft::read(&f.to_string())?);
        }
        Ok(Self { programs })
    }

    /// The text to store.
    #[must_use]
    pub fn to_text(&self) -> String {
        let files: Vec<serde_json::Value> = self
            .programs
            .iter()
            .filter_map(|d| serde_json::to_value(d.file()).ok())
            .collect();
        serde_json::Value::Array(files).to_string()
    }

    /// The saved programs' names, in the order saved.
    #[must_use]
    pub fn names(&self) -> Vec<String> {
        self.programs.iter().map(|d| d.name().to_owned()).collect()
    }

    /// The program saved under `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Draft> {
        self.programs.iter().find(|d| d.name() == name)
    }

    /// Saves `draft` under its name, replacing one of the same name.
    pub fn put(&mut self, draft: &Draft) {
        match self.programs.iter_mut().find(|d| d.name() == draft.name()) {
            Some(d) => *d = draft.clone(),
            None => self.programs.push(draft.clone()),
        }
    }

    /// Forgets the program saved under `name`; whether there was one.
    pub fn remove(&mut self, name: &str) -> bool {
        let before = self.programs.len();
        self.programs.retain(|d| d.name() != name);
        self.programs.len() != before
    }
}

/// A file name for downloading `name`: letters, digits and dashes, `.json`.
#[must_use]
pub fn file_name(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    while s.contains("--") {
        s = s.replace("--", "-");
    }
    let s = s.trim_matches('-');
    if s.is_empty() {
        "program.json".to_owned()
    } else {
        format!("{s}.json")
    }
}
