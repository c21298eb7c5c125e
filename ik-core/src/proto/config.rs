//! The device's whole configuration in wire units, and its conversion to and from an [`Arm`].
//!
//! The firmware keeps its configuration in this integer form (it is what arrives on the wire and
//! what is stored in flash), and builds the `f32` [`Arm`] from it; the page can build the same
//! `Arm` from the items a device reports, so both sides solve and map pulses identically.

use core::fmt;

use serde::{Deserialize, Serialize};

use super::message::{
    ConfigItem, Geometry, JointConfig, SagConfig, WatchdogAction, WatchdogConfig, WireJoints,
};
use crate::arm::{Arm, ArmError, JointLimit, Masses, Sag};
use crate::joints::{Joint, Pose};
use crate::math::PI;
use crate::servo::{Calibration, ServoChannel};

/// The speed limit a joint gets unless configured otherwise (°/s): [`crate::motion::DEFAULT_SPEED_DPS`].
pub const DEFAULT_MAX_SPEED_DPS: u16 = crate::motion::DEFAULT_SPEED_DPS;

/// Lowest speed a configuration or a command may set (°/s).
pub const MIN_SPEED_DPS: u16 = 1;

/// Highest speed limit a configuration or a command may set (°/s), about what an unloaded servo
/// manages.
pub const MAX_SPEED_LIMIT_DPS: u16 = 600;

/// Longest duration a move may ask for, and longest watchdog timeout (ms): a minute. Anything
/// longer is a typo (`T60000` vs `T600000`) or a unit mix-up, not a motion.
pub const MAX_DURATION_MS: u16 = 60_000;

/// Default watchdog timeout (ms).
pub const DEFAULT_WATCHDOG_MS: u16 = 500;

/// Shortest non-zero watchdog timeout a configuration may set (ms): two 50 Hz ticks.
pub const MIN_WATCHDOG_MS: u16 = 40;

/// Longest pulse a servo channel may be configured for (µs): the 20 ms servo period.
pub const MAX_PULSE_US: u16 = 20_000;

/// Centidegrees to radians.
#[must_use]
pub fn cdeg_to_rad(cdeg: i16) -> f32 {
    f32::from(cdeg) * (PI / 18_000.0)
}

/// Radians to centidegrees, rounded to nearest and saturated to the `i16` range; NaN gives 0.
#[must_use]
pub fn rad_to_cdeg(rad: f32) -> i16 {
    round_saturating_i16(rad * (18_000.0 / PI))
}

/// 0.1 mm (the wire's length and position unit) to centimetres.
#[must_use]
pub fn tenth_mm_to_cm(value: i16) -> f32 {
    f32::from(value) / 100.0
}

/// Centimetres to 0.1 mm, rounded to nearest and saturated; NaN gives 0.
#[must_use]
pub fn cm_to_tenth_mm(cm: f32) -> i16 {
    round_saturating_i16(cm * 100.0)
}

/// Rounds to nearest (halves away from zero) and saturates; NaN gives 0 (`as` casts saturate).
fn round_saturating_i16(x: f32) -> i16 {
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    r as i16
}

fn round_saturating_u16(x: f32) -> u16 {
    (x + 0.5) as u16
}

/// Why a configuration cannot be used. `{}` renders it for a screen, `{:#}` in plain ASCII for
/// the firmware's console.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ConfigError {
    /// A joint index beyond 5.
    UnknownJoint {
        /// The index given.
        joint: u8,
    },
    /// A joint's lower limit lies above its upper limit.
    LimitOrder {
        /// The joint.
        joint: Joint,
    },
    /// A joint's home angle lies outside its limits.
    HomeOutsideLimits {
        /// The joint.
        joint: Joint,
    },
    /// A joint's park angle lies outside its limits.
    ParkOutsideLimits {
        /// The joint.
        joint: Joint,
    },
    /// A servo's numbers are not usable: zero µs per degree, or an empty or too-wide pulse range.
    Servo {
        /// The joint.
        joint: Joint,
    },
    /// A speed limit of 0 or above [`MAX_SPEED_LIMIT_DPS`].
    Speed {
        /// The joint.
        joint: Joint,
    },
    /// A watchdog timeout between 1 and [`MIN_WATCHDOG_MS`] − 1 ms, or above
    /// [`MAX_DURATION_MS`].
    Watchdog,
    /// The arm the configuration describes breaks one of [`Arm::validate`]'s rules (a length out
    /// of bounds, a range wider than a full turn, a limit its servo cannot reach, …): the same
    /// rules, and the same reason, as for an arm file.
    Arm(ArmError),
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::UnknownJoint { joint } => {
                write!(
                    f,
                    "joint {joint} does not exist; joints are 0 (base) to 5 (gripper)"
                )
            }
            Self::LimitOrder { joint } => {
                write!(f, "{joint} lower limit lies above its upper limit")
            }
            Self::HomeOutsideLimits { joint } => {
                write!(f, "{joint} home angle lies outside its limits")
            }
            Self::ParkOutsideLimits { joint } => {
                write!(f, "{joint} park angle lies outside its limits")
            }
            Self::Servo { joint } => write!(
                f,
                "{joint} servo needs us/deg above 0 and min pulse below max pulse, at most {MAX_PULSE_US} us"
            ),
            Self::Speed { joint } => write!(
                f,
                "{joint} speed limit must be {MIN_SPEED_DPS} to {MAX_SPEED_LIMIT_DPS} deg/s"
            ),
            Self::Watchdog => write!(
                f,
                "watchdog timeout must be 0 (off) or {MIN_WATCHDOG_MS} to {MAX_DURATION_MS} ms"
            ),
            Self::Arm(e) => {
                // The formatter passes on `{:#}`: the inner error renders ASCII when this one does.
                fmt::Display::fmt(&e, f)
            }
        }
    }
}

impl core::error::Error for ConfigError {}

/// Everything a device can be configured with, in wire units.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeviceConfig {
    /// Per joint, in [`Joint::ALL`] order.
    pub joints: [JointConfig; 6],
    /// The arm's lengths.
    pub geometry: Geometry,
    /// The watchdog.
    pub watchdog: WatchdogConfig,
    /// The gravity sag the pulses compensate (all zero: a rigid arm).
    pub sag: SagConfig,
}

impl Default for DeviceConfig {
    fn default() -> Self {
        Self::paper()
    }
}

impl JointConfig {
    /// The joint's range (rad).
    #[must_use]
    pub fn limit(&self) -> JointLimit {
        JointLimit::new(cdeg_to_rad(self.min_cdeg), cdeg_to_rad(self.max_cdeg))
    }

    /// The joint's servo mapping.
    #[must_use]
    pub fn servo(&self) -> ServoChannel {
        ServoChannel {
            pulse_at_zero_us: f32::from(self.pulse_at_zero_us),
            us_per_deg: f32::from(self.us_per_deg_milli) / 1000.0,
            reversed: self.reversed,
            min_us: f32::from(self.min_us),
            max_us: f32::from(self.max_us),
        }
    }

    /// Speed limit (rad/s).
    #[must_use]
    pub fn max_speed(&self) -> f32 {
        f32::from(self.max_speed_dps) * (PI / 180.0)
    }

    fn validate(&self, joint: Joint) -> Result<(), ConfigError> {
        if self.min_cdeg > self.max_cdeg {
            return Err(ConfigError::LimitOrder { joint });
        }
        let range = self.min_cdeg..=self.max_cdeg;
        if !range.contains(&self.home_cdeg) {
            return Err(ConfigError::HomeOutsideLimits { joint });
        }
        if !range.contains(&self.park_cdeg) {
            return Err(ConfigError::ParkOutsideLimits { joint });
        }
        if self.us_per_deg_milli == 0 || self.min_us >= self.max_us || self.max_us > MAX_PULSE_US {
            return Err(ConfigError::Servo { joint });
        }
        // Whether the limits map inside the pulse range is the arm's rule, checked by
        // `Arm::validate` for every way in.
        if !(MIN_SPEED_DPS..=MAX_SPEED_LIMIT_DPS).contains(&self.max_speed_dps) {
            return Err(ConfigError::Speed { joint });
        }
        Ok(())
    }
}

impl DeviceConfig {
    /// The paper's arm ([`Arm::paper`]) at [`DEFAULT_MAX_SPEED_DPS`], parked at home, with a
    /// 500 ms holding watchdog.
    #[must_use]
    pub fn paper() -> Self {
        Self::from_arm(
            &Arm::paper(),
            DEFAULT_MAX_SPEED_DPS,
            WatchdogConfig {
                timeout_ms: DEFAULT_WATCHDOG_MS,
                action: WatchdogAction::Hold,
            },
        )
    }

    /// An arm's settings in wire units (rounded), every joint at `max_speed_dps` and parked at
    /// home.
    #[must_use]
    pub fn from_arm(arm: &Arm, max_speed_dps: u16, watchdog: WatchdogConfig) -> Self {
        let home = arm.home.to_array();
        let joints = Joint::ALL.map(|joint| {
            let i = joint.index();
            let limit = arm.limits[i];
            let servo = arm.calibration.channels[i];
            let home_cdeg = rad_to_cdeg(home[i]);
            JointConfig {
                min_cdeg: rad_to_cdeg(limit.min),
                max_cdeg: rad_to_cdeg(limit.max),
                home_cdeg,
                park_cdeg: home_cdeg,
                pulse_at_zero_us: round_saturating_i16(servo.pulse_at_zero_us),
                us_per_deg_milli: round_saturating_u16(servo.us_per_deg * 1000.0),
                reversed: servo.reversed,
                min_us: round_saturating_u16(servo.min_us),
                max_us: round_saturating_u16(servo.max_us),
                max_speed_dps,
            }
        });
        let len = |cm: f32| round_saturating_u16(cm * 100.0);
        Self {
            joints,
            geometry: Geometry {
                base_height: len(arm.base_height),
                l1: len(arm.l1),
                l2: len(arm.l2),
                l3: len(arm.l3),
            },
            watchdog,
            sag: SagConfig::from_sag(&arm.sag),
        }
    }

    /// The [`Arm`] this configuration describes (home from `home_cdeg`; wrist roll and gripper
    /// held at their home angles during IK).
    #[must_use]
    pub fn to_arm(&self) -> Arm {
        let j = &self.joints;
        let home = self.home();
        let len = |v: u16| f32::from(v) / 100.0;
        Arm {
            base_height: len(self.geometry.base_height),
            l1: len(self.geometry.l1),
            l2: len(self.geometry.l2),
            l3: len(self.geometry.l3),
            limits: j.map(|c| c.limit()),
            calibration: Calibration {
                channels: j.map(|c| c.servo()),
            },
            home,
            sag: self.sag.to_sag(),
        }
    }

    /// Checks every rule in [`ConfigError`]: the wire's own (poses inside the limits, speeds,
    /// the watchdog), then [`Arm::validate`] on the arm it describes.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for joint in Joint::ALL {
            self.joints[joint.index()].validate(joint)?;
        }
        let t = self.watchdog.timeout_ms;
        if t != 0 && !(MIN_WATCHDOG_MS..=MAX_DURATION_MS).contains(&t) {
            return Err(ConfigError::Watchdog);
        }
        self.to_arm().validate().map_err(ConfigError::Arm)
    }

    /// This configuration with one item changed, validated.
    ///
    /// # Errors
    /// [`ConfigError`] when the result would not be usable.
    pub fn with_item(&self, item: &ConfigItem) -> Result<Self, ConfigError> {
        let mut next = *self;
        match *item {
            ConfigItem::Joint { joint, config } => {
                let slot = next
                    .joints
                    .get_mut(usize::from(joint))
                    .ok_or(ConfigError::UnknownJoint { joint })?;
                *slot = config;
            }
            ConfigItem::Geometry(g) => next.geometry = g,
            ConfigItem::Watchdog(w) => next.watchdog = w,
            ConfigItem::Sag(sag) => next.sag = sag,
        }
        next.validate()?;
        Ok(next)
    }

    /// Every item, joints first, as a device reports them for [`super::HostMessage::GetConfig`].
    #[must_use]
    pub fn items(&self) -> [ConfigItem; 9] {
        let j = |i: usize| ConfigItem::Joint {
            joint: i as u8,
            config: self.joints[i],
        };
        [
            j(0),
            j(1),
            j(2),
            j(3),
            j(4),
            j(5),
            ConfigItem::Geometry(self.geometry),
            ConfigItem::Watchdog(self.watchdog),
            ConfigItem::Sag(self.sag),
        ]
    }

    /// The home pose.
    #[must_use]
    pub fn home(&self) -> Pose {
        wire_to_pose(self.joints.map(|c| c.home_cdeg))
    }

    /// The park pose.
    #[must_use]
    pub fn park(&self) -> Pose {
        wire_to_pose(self.joints.map(|c| c.park_cdeg))
    }

    /// Speed limits (rad/s), base first.
    #[must_use]
    pub fn max_speeds(&self) -> [f32; 6] {
        self.joints.map(|c| c.max_speed())
    }
}

impl SagConfig {
    /// An arm's sag in wire units: compliances to 0.01° per N·m and masses to the gram, rounded
    /// and saturated.
    #[must_use]
    pub fn from_sag(sag: &Sag) -> Self {
        Self {
            compliance_cdeg_per_nm: sag
                .compliance_deg_per_nm
                .map(|c| round_saturating_i16(c * 100.0)),
            masses_g: sag
                .masses
                .to_array()
                .map(|kg| round_saturating_u16(kg * 1000.0)),
        }
    }

    /// The [`Sag`] these numbers describe; all compliances 0 is a rigid arm, whatever the
    /// masses.
    #[must_use]
    pub fn to_sag(&self) -> Sag {
        Sag {
            compliance_deg_per_nm: self.compliance_cdeg_per_nm.map(|c| f32::from(c) / 100.0),
            masses: Masses::from_array(self.masses_g.map(|g| f32::from(g) / 1000.0)),
        }
    }
}

/// A pose on the wire: six centidegrees, base first (each [`rad_to_cdeg`]).
#[must_use]
pub fn pose_to_wire(pose: Pose) -> WireJoints {
    pose.to_array().map(rad_to_cdeg)
}

/// Six wire centidegrees as a pose (each [`cdeg_to_rad`]).
#[must_use]
pub fn wire_to_pose(joints: WireJoints) -> Pose {
    Pose::from_array(joints.map(cdeg_to_rad))
}
