//! The workspace map's modes.

/// The map the page shows under the arm: which quantity colours the workspace section. Named
/// here once, for the page's map select and the lessons that ask which map is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MapMode {
    /// How far the tip moves per degree of servo error (cm/°), with the page's pitch policy.
    #[default]
    Sensitivity,
    /// How wide a range of tool pitches reaches the point within the limits (°), any pitch.
    Dexterity,
    /// The tip error the error model predicts for a hobby-servo arm (cm RMS, linearised), with
    /// the page's pitch policy.
    Predicted,
}

impl MapMode {
    /// All three, in the page's order.
    pub const ALL: [Self; 3] = [Self::Sensitivity, Self::Dexterity, Self::Predicted];

    /// The name a lesson file uses: `sensitivity`, `dexterity`, `predicted`.
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Self::Sensitivity => "sensitivity",
            Self::Dexterity => "dexterity",
            Self::Predicted => "predicted",
        }
    }

    /// The mode a name means.
    #[must_use]
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.key() == key)
    }
}
