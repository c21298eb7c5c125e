//! The floor reference of issue 17, shared by the benchmark (`benches/ik.rs`) and the instruction
//! count (`examples/ik_count.rs`).

use ik_core::Arm;

/// The floor reference: a naive one-branch fixed-pitch closed form, as anyone would first write it
/// with the platform's maths — four `atan2`, one branch (front, elbow down), a limit check. It has
/// no pitch policy, no nearest-branch choice, no reason for a failure and no care for the ±180°
/// seam; it exists to be beaten (issue 17), not shipped.
pub struct Naive {
    l1: f32,
    l2: f32,
    l3: f32,
    base_height: f32,
    lo: [f32; 4],
    hi: [f32; 4],
}

impl Naive {
    pub fn new(arm: &Arm) -> Self {
        Self {
            l1: arm.l1,
            l2: arm.l2,
            l3: arm.l3,
            base_height: arm.base_height,
            lo: std::array::from_fn(|i| arm.limits[i].min),
            hi: std::array::from_fn(|i| arm.limits[i].max),
        }
    }

    /// The joints reaching `t` at tool pitch `pitch` (rad) on one branch, if within the limits.
    #[inline(never)]
    pub fn solve(&self, t: [f32; 3], pitch: f32) -> Option<[f32; 4]> {
        let yaw = t[1].atan2(t[0]);
        let r = (t[0] * t[0] + t[1] * t[1]).sqrt();
        let h = t[2] - self.base_height;
        let (s, c) = pitch.sin_cos();
        let (wr, wh) = (r - self.l3 * c, h - self.l3 * s);
        let c3 =
            (wr * wr + wh * wh - self.l1 * self.l1 - self.l2 * self.l2) / (2.0 * self.l1 * self.l2);
        if !(-1.0..=1.0).contains(&c3) {
            return None;
        }
        let s3 = (1.0 - c3 * c3).sqrt();
        let elbow = s3.atan2(c3);
        let shoulder = wh.atan2(wr) - (self.l2 * s3).atan2(self.l1 + self.l2 * c3);
        let j = [yaw, shoulder, elbow, pitch - shoulder - elbow];
        (0..4)
            .all(|i| (self.lo[i]..=self.hi[i]).contains(&j[i]))
            .then_some(j)
    }
}
