//! What to solve for: a tool-tip position and a pitch policy; and what comes back.

use core::fmt;

use crate::joints::Joints;
use crate::math::{FRAC_PI_2, deg};

/// Largest target coordinate a person's input may give (cm), either way: 100 m. The CLI's
/// arguments and CSV rows and the page's boxes refuse anything beyond as a slip of the keyboard or
/// a unit mix-up (its square would overflow), before it reaches the solver.
pub const MAX_COORDINATE_CM: f32 = 10_000.0;

/// Largest tool pitch or joint angle a person's input may give (°), either way: a full turn.
pub const MAX_PITCH_DEG: f32 = 360.0;

/// How the tool pitch — the one free choice left once the tip position is fixed — is chosen.
///
/// Tool pitch is the hand's (L3's) elevation above the horizontal, in the vertical plane through
/// the base axis and the tip, positive upward and measured pointing away from the base: −90° points
/// straight down at the table, 0° straight out, 90° straight up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PitchPolicy {
    /// Exactly this pitch (rad), or an error saying which pitches would reach.
    Fixed(f32),
    /// The feasible pitch nearest `preferred` (rad), found in closed form, then within the joint
    /// limits by a bounded search.
    Auto {
        /// The pitch to get as close to as the arm allows (rad).
        preferred: f32,
    },
}

impl PitchPolicy {
    /// The default preference: −90°, the tool pointing straight down.
    ///
    /// Pick-and-place from a table — the paper's application — wants a vertical approach: the grasp
    /// is then the same whatever the base yaw, and the jaws close level. Where straight down cannot
    /// reach (high or far targets), auto pitch tips the tool up only as far as it must.
    pub const DEFAULT_PREFERRED: f32 = -FRAC_PI_2;

    /// Auto pitch with the default preference (tool straight down).
    #[must_use]
    pub const fn auto() -> Self {
        Self::Auto {
            preferred: Self::DEFAULT_PREFERRED,
        }
    }

    /// A fixed pitch given in degrees.
    #[must_use]
    pub fn fixed_degrees(pitch_deg: f32) -> Self {
        Self::Fixed(deg(pitch_deg))
    }

    /// Auto pitch preferring a pitch given in degrees.
    #[must_use]
    pub fn auto_preferring_degrees(preferred_deg: f32) -> Self {
        Self::Auto {
            preferred: deg(preferred_deg),
        }
    }

    /// The angle (rad) in the policy: the fixed pitch, or the preferred one.
    #[must_use]
    pub const fn angle(self) -> f32 {
        match self {
            Self::Fixed(p) | Self::Auto { preferred: p } => p,
        }
    }
}

impl Default for PitchPolicy {
    fn default() -> Self {
        Self::auto()
    }
}

/// A tool-tip position (cm, base frame) and how to choose the pitch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// x (cm): forward from the base.
    pub x: f32,
    /// y (cm): to the left of the base.
    pub y: f32,
    /// z (cm): up from the table.
    pub z: f32,
    /// Pitch policy.
    pub pitch: PitchPolicy,
}

impl Target {
    /// A target at (x, y, z) cm with auto pitch (default preference).
    #[must_use]
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Self {
            x,
            y,
            z,
            pitch: PitchPolicy::auto(),
        }
    }

    /// The same target with another pitch policy.
    #[must_use]
    pub const fn with_pitch(self, pitch: PitchPolicy) -> Self {
        Self { pitch, ..self }
    }
}

/// Which side of the shoulder–wrist line the elbow sits on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Elbow {
    /// Elbow above the line from shoulder to wrist.
    Up,
    /// Elbow below it.
    Down,
}

/// Whether the base faces the target or faces away and the arm reaches back over the shoulder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reach {
    /// Base yaw = atan2(y, x): the arm leans toward the target.
    Front,
    /// Base yaw = atan2(y, x) + 180°: the arm leans back over its shoulder (negative planar reach).
    /// The same physical pose as [`Reach::Front`] with other joint values, useful when the base's
    /// range does not cover the target's direction.
    Over,
}

/// One of the four closed-form solution branches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Branch {
    /// Facing the target or reaching over.
    pub reach: Reach,
    /// Elbow up or down.
    pub elbow: Elbow,
}

impl Branch {
    /// All four, in the order `solutions` lists them.
    pub const ALL: [Branch; 4] = [
        Branch {
            reach: Reach::Front,
            elbow: Elbow::Up,
        },
        Branch {
            reach: Reach::Front,
            elbow: Elbow::Down,
        },
        Branch {
            reach: Reach::Over,
            elbow: Elbow::Up,
        },
        Branch {
            reach: Reach::Over,
            elbow: Elbow::Down,
        },
    ];

    /// Stable name: `front-elbow-up`, `front-elbow-down`, `over-elbow-up`, `over-elbow-down`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match (self.reach, self.elbow) {
            (Reach::Front, Elbow::Up) => "front-elbow-up",
            (Reach::Front, Elbow::Down) => "front-elbow-down",
            (Reach::Over, Elbow::Up) => "over-elbow-up",
            (Reach::Over, Elbow::Down) => "over-elbow-down",
        }
    }

    /// Position in [`Branch::ALL`].
    #[must_use]
    pub const fn index(self) -> usize {
        (matches!(self.reach, Reach::Over) as usize) * 2
            + matches!(self.elbow, Elbow::Down) as usize
    }

    /// Parses a [`Branch::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }
}

impl fmt::Display for Branch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A solved pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// The four joint angles (rad).
    pub joints: Joints,
    /// The tool pitch reached (rad), as defined by [`PitchPolicy`].
    pub pitch: f32,
    /// Which branch these joints are.
    pub branch: Branch,
}

/// One branch's solution and whether it respects the joint limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// The pose.
    pub solution: Solution,
    /// `None` when every joint is in range; otherwise the first joint that is not.
    pub limit_error: Option<crate::IkError>,
}

impl Candidate {
    /// Whether all four joints are within their limits.
    #[must_use]
    pub fn in_limits(&self) -> bool {
        self.limit_error.is_none()
    }
}

/// Every branch's solution for one target, in [`Branch::ALL`] order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solutions {
    /// One candidate per branch.
    pub candidates: [Candidate; 4],
}

impl Solutions {
    /// Iterates over the four candidates.
    pub fn iter(&self) -> impl Iterator<Item = &Candidate> {
        self.candidates.iter()
    }

    /// The candidates within the joint limits.
    pub fn in_limits(&self) -> impl Iterator<Item = &Candidate> {
        self.candidates.iter().filter(|c| c.in_limits())
    }

    /// The candidate of one branch.
    #[must_use]
    pub fn branch(&self, branch: Branch) -> &Candidate {
        &self.candidates[branch.index()]
    }
}
