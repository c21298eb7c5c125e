//! The calibration's forward model in f64: the arm's chain with corrected lengths, the joints
//! offset and sagging under gravity. f32 forward kinematics (the crate's `Arm::tip`) rounds at
//! about 3·10⁻⁶ cm at 30 cm, which is the size of the finite-difference steps a least-squares
//! Jacobian takes; in f64 those steps are exact to 10⁻¹⁰. The tests hold this chain to `Arm::tip`
//! within 10⁻⁴ cm.

use crate::arm::Arm;
use crate::error_model::{GRAVITY, Masses};

/// How many parameters the calibration knows.
pub const PARAMETERS: usize = 11;

/// Index of the first joint offset (base, shoulder, elbow, wrist pitch; rad).
pub const OFFSET: usize = 0;
/// Index of the first sag compliance (shoulder, elbow, wrist pitch; rad per N·m).
pub const SAG: usize = 4;
/// Index of the first length correction (base height, L1, L2, L3; cm).
pub const LENGTH: usize = 7;

/// The nominal geometry and sag the corrections apply to, and the masses gravity pulls on.
#[derive(Clone, Copy, Debug)]
pub struct Nominal {
    /// Base height, L1, L2, L3 (cm).
    pub lengths: [f64; 4],
    /// The arm's own sag compliances (rad per N·m), which the fitted ones add to.
    pub compliance: [f64; 3],
    /// The masses: the arm's when it has sag, else the options'.
    pub masses: Masses,
}

impl Nominal {
    /// The arm's geometry and sag; its masses when it has sag (they are what its compensation
    /// used), else `masses`.
    pub fn new(arm: &Arm, masses: Masses) -> Self {
        let rigid = arm.sag.is_none();
        Self {
            lengths: [arm.base_height, arm.l1, arm.l2, arm.l3].map(f64::from),
            compliance: arm
                .sag
                .compliance_deg_per_nm
                .map(|c| f64::from(c).to_radians()),
            masses: if rigid { masses } else { arm.sag.masses },
        }
    }
}

/// The shoulder, elbow, wrist and tip (cm) of a pose, with the yaw's outward unit vector.
fn chain(lengths: &[f64; 4], q: &[f64; 4]) -> ([[f64; 3]; 4], [f64; 2]) {
    let (s1, c1) = q[0].sin_cos();
    let mut points = [[0.0, 0.0, lengths[0]]; 4];
    let mut elevation = 0.0;
    for k in 0..3 {
        elevation += q[k + 1];
        let (s, c) = elevation.sin_cos();
        let p = points[k];
        points[k + 1] = [
            p[0] + lengths[k + 1] * c * c1,
            p[1] + lengths[k + 1] * c * s1,
            p[2] + lengths[k + 1] * s,
        ];
    }
    (points, [c1, s1])
}

/// The tool tip (cm) of a pose (rad) on an arm of these lengths.
pub fn tip(lengths: &[f64; 4], q: &[f64; 4]) -> [f64; 3] {
    chain(lengths, q).0[3]
}

/// Gravity torque about the shoulder, elbow and wrist pitch (N·m, positive lifts), the same sum as
/// `ErrorModel::gravity_torques_nm`.
pub fn torques(lengths: &[f64; 4], masses: &Masses, q: &[f64; 4]) -> [f64; 3] {
    let (p, h) = chain(lengths, q);
    let outward = |a: [f64; 3]| a[0] * h[0] + a[1] * h[1];
    let mid = |a: [f64; 3], b: [f64; 3]| core::array::from_fn(|k| 0.5 * (a[k] + b[k]));
    let m = masses;
    let items = [
        (0, f64::from(m.link_kg[0]), mid(p[0], p[1])),
        (1, f64::from(m.elbow_servo_kg), p[1]),
        (1, f64::from(m.link_kg[1]), mid(p[1], p[2])),
        (2, f64::from(m.wrist_servo_kg), p[2]),
        (2, f64::from(m.link_kg[2]), mid(p[2], p[3])),
        (2, f64::from(m.payload_kg), p[3]),
    ];
    core::array::from_fn(|j| {
        let axis = outward(p[j]);
        let moment: f64 = items
            .iter()
            .filter(|(first, _, _)| *first >= j)
            .map(|(_, kg, at)| kg * (outward(*at) - axis))
            .sum();
        -f64::from(GRAVITY) * moment * 0.01
    })
}

/// Where the tip goes for the joints `q` the servos were told (rad) with the parameters `p`
/// ([`PARAMETERS`] values: offsets rad, compliance corrections rad per N·m added to the arm's
/// own, length corrections cm): the joints offset, the sag of that pose added, on the corrected
/// arm.
pub fn predict(nominal: &Nominal, p: &[f64], q: &[f64; 4]) -> [f64; 3] {
    let lengths: [f64; 4] = core::array::from_fn(|k| nominal.lengths[k] + p[LENGTH + k]);
    let offset: [f64; 4] = core::array::from_fn(|j| q[j] + p[OFFSET + j]);
    let t = torques(&lengths, &nominal.masses, &offset);
    let actual: [f64; 4] = core::array::from_fn(|j| {
        if j == 0 {
            offset[0]
        } else {
            offset[j] + (nominal.compliance[j - 1] + p[SAG + j - 1]) * t[j - 1]
        }
    });
    tip(&lengths, &actual)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error_model::ErrorModel;
    use crate::joints::Joints;

    #[test]
    fn the_f64_chain_matches_the_crate_fk_and_torques() {
        let arm = Arm::paper();
        let nominal = Nominal::new(&arm, Masses::HOBBY);
        for d in [
            [0.0, 90.0, 0.0, 0.0],
            [30.0, 30.0, -20.0, -40.0],
            [-70.0, 150.0, 60.0, 30.0],
        ] {
            let j = Joints::from_degrees(d);
            let q = [j.base, j.shoulder, j.elbow, j.wrist_pitch].map(f64::from);
            let (ours, theirs) = (tip(&nominal.lengths, &q), arm.tip(&j));
            for k in 0..3 {
                assert!((ours[k] - f64::from(theirs[k])).abs() < 1e-4, "{d:?}");
            }
            let t = torques(&nominal.lengths, &Masses::HOBBY, &q);
            let e = ErrorModel::HOBBY.gravity_torques_nm(&arm, &j);
            for k in 0..3 {
                assert!(
                    (t[k] - f64::from(e[k])).abs() < 1e-5,
                    "{d:?}: {t:?} vs {e:?}"
                );
            }
        }
    }
}
