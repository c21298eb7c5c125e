//! The URDF that `ik_core::urdf::write_urdf` writes: parsed by an independent URDF parser
//! (`urdf-rs`), its forward kinematics — computed here from the parsed joint origins and axes
//! alone — must put the tool tip and the tool frame exactly where `Arm::forward` does.

use std::collections::HashMap;

use ik_core::urdf::write_urdf;
use ik_core::{Arm, JointLimit, Joints, Target};
use urdf_rs::{JointType, Robot};

/// Tip agreement (cm) between the URDF chain (f64, parsed metres) and `Arm::tip` (f32).
///
/// `Arm::tip` works in f32: one ulp at the arm's 47.5 cm reach is 3.8e-6 cm and each of the
/// three link steps adds a rounded sine, cosine, product and sum; the worst gap measured over
/// these tests' poses is about 9e-6 cm. 1e-4 cm (one micrometre) leaves a tenfold margin and is
/// still four orders of magnitude below what a wrong axis sign, zero or length would do
/// (millimetres to centimetres).
const TIP_TOL_CM: f64 = 1e-4;

/// Agreement of the tool frame's unit axes (f32 rotations against f64 ones).
const AXIS_TOL: f64 = 1e-5;

type Mat4 = [[f64; 4]; 4];

fn identity() -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// A homogeneous transform from a 3×3 rotation and a translation.
fn transform(r: [[f64; 3]; 3], t: [f64; 3]) -> Mat4 {
    let mut m = identity();
    for i in 0..3 {
        m[i][..3].copy_from_slice(&r[i]);
        m[i][3] = t[i];
    }
    m
}

/// Rotation by `angle` about the unit vector along `axis` (Rodrigues: I + sin θ K + (1 − cos θ) K²).
fn axis_angle(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let [x, y, z] = axis.map(|a| a / n);
    let k = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]];
    let (s, c) = angle.sin_cos();
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let k2: f64 = (0..3).map(|m| k[i][m] * k[m][j]).sum();
            r[i][j] = f64::from(u8::from(i == j)) + s * k[i][j] + (1.0 - c) * k2;
        }
    }
    r
}

/// URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) · Ry(pitch) · Rx(roll).
fn rpy(v: [f64; 3]) -> [[f64; 3]; 3] {
    let rx = axis_angle([1.0, 0.0, 0.0], v[0]);
    let ry = axis_angle([0.0, 1.0, 0.0], v[1]);
    let rz = axis_angle([0.0, 0.0, 1.0], v[2]);
    let m3 = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut m = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        m
    };
    m3(rz, m3(ry, rx))
}

/// The parsed robot, with the chain of joints from `base_link` to each link.
struct Chain<'a> {
    robot: &'a Robot,
    by_child: HashMap<&'a str, &'a urdf_rs::Joint>,
}

impl<'a> Chain<'a> {
    fn new(robot: &'a Robot) -> Self {
        let by_child = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        Self { robot, by_child }
    }

    /// Joints from the root down to `link`.
    fn path_to(&self, link: &str) -> Vec<&'a urdf_rs::Joint> {
        let mut path = Vec::new();
        let mut at = link.to_owned();
        while let Some(j) = self.by_child.get(at.as_str()) {
            path.push(*j);
            at = j.parent.link.clone();
            assert!(
                path.len() <= self.robot.joints.len(),
                "the URDF has a cycle"
            );
        }
        assert_eq!(
            at, "base_link",
            "the chain to {link} does not start at base_link"
        );
        path.reverse();
        path
    }

    /// Pose of `link` in the base frame (metres) for joint values by name (rad).
    fn pose(&self, link: &str, q: &HashMap<&str, f64>) -> Mat4 {
        let mut t = identity();
        for j in self.path_to(link) {
            let origin = transform(rpy(j.origin.rpy.0), j.origin.xyz.0);
            t = mul(&t, &origin);
            match j.joint_type {
                JointType::Revolute => {
                    let angle = q[j.name.as_str()];
                    t = mul(&t, &transform(axis_angle(j.axis.xyz.0, angle), [0.0; 3]));
                }
                JointType::Fixed => {}
                ref other => panic!("unexpected joint type {other:?} for {}", j.name),
            }
        }
        t
    }
}

fn urdf_of(arm: &Arm) -> String {
    let mut s = String::new();
    write_urdf(arm, &mut s).expect("a valid arm writes");
    s
}

/// A deterministic stream of numbers in [0, 1) (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn within(&mut self, l: JointLimit) -> f32 {
        (f64::from(l.min) + self.next() * f64::from(l.max - l.min)) as f32
    }
}

/// Compares the URDF tool frame with ik-core's for one set of six angles; returns the tip gap (cm).
fn compare(arm: &Arm, chain: &Chain, a: [f32; 6]) -> f64 {
    let names = [
        "base",
        "shoulder",
        "elbow",
        "wrist_pitch",
        "wrist_roll",
        "gripper",
    ];
    let q: HashMap<&str, f64> = names
        .iter()
        .zip(a)
        .map(|(n, v)| (*n, f64::from(v)))
        .collect();
    let t = chain.pose("tool_tip", &q);
    let joints = Joints::new(a[0], a[1], a[2], a[3]);
    let want = arm.tip(&joints);
    let gap = (0..3)
        .map(|i| (t[i][3] * 100.0 - f64::from(want[i])).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        gap <= TIP_TOL_CM,
        "joints {a:?}: URDF tip {:?} m, ik-core {want:?} cm ({gap} cm apart)",
        [t[0][3], t[1][3], t[2][3]]
    );
    // The tool frame's axes: x along the hand, y the (rolled) pitch axis, z completing it.
    let tool = arm.forward(&joints).tool.rolled(a[4]);
    for (col, axis) in [tool.x_axis, tool.y_axis, tool.z_axis].iter().enumerate() {
        for row in 0..3 {
            let d = (t[row][col] - f64::from(axis[row])).abs();
            assert!(
                d <= AXIS_TOL,
                "joints {a:?}: tool axis {col} differs by {d} (URDF {}, ik-core {})",
                t[row][col],
                axis[row]
            );
        }
    }
    gap
}

/// Asymmetric limits and odd lengths, so a swapped joint or a hard-coded number shows.
fn other_arm() -> Arm {
    let mut arm = Arm::paper();
    arm.base_height = 7.5;
    arm.l1 = 10.0;
    arm.l2 = 14.5;
    arm.l3 = 9.0;
    arm.limits[0] = JointLimit::from_degrees(-120.0, 60.0);
    arm.limits[1] = JointLimit::from_degrees(10.0, 170.0);
    arm.limits[2] = JointLimit::from_degrees(-135.0, 45.0);
    arm.limits[3] = JointLimit::from_degrees(-100.0, 80.0);
    arm.limits[4] = JointLimit::from_degrees(-45.0, 135.0);
    arm.limits[5] = JointLimit::from_degrees(20.0, 110.0);
    arm.home.gripper = 60f32.to_radians();
    arm.home.joints = Joints::from_degrees([0.0, 90.0, 0.0, 0.0]);
    // Each servo centred on its joint's range, so the limits lie within its travel.
    for (channel, limit) in arm.calibration.channels.iter_mut().zip(arm.limits) {
        let middle_deg = (limit.min + limit.max).to_degrees() / 2.0;
        channel.pulse_at_zero_us = 1500.0 - channel.us_per_deg * middle_deg;
    }
    arm.validate().expect("the test arm is valid");
    arm
}

#[test]
fn fk_from_the_parsed_urdf_matches_ik_core() {
    for (label, arm) in [("paper", Arm::paper()), ("other", other_arm())] {
        let robot = urdf_rs::read_from_string(&urdf_of(&arm)).expect("the URDF parses");
        let chain = Chain::new(&robot);
        let mut rng = Rng(0x5EED_0001);
        let mut worst = 0.0f64;
        // Every corner of the four active joints' box, then random poses inside the limits.
        for corner in 0..16u32 {
            let a: [f32; 6] = std::array::from_fn(|i| {
                let l = arm.limits[i];
                if i < 4 && corner & (1 << i) != 0 {
                    l.max
                } else {
                    l.min
                }
            });
            worst = worst.max(compare(&arm, &chain, a));
        }
        for _ in 0..2000 {
            let a: [f32; 6] = std::array::from_fn(|i| rng.within(arm.limits[i]));
            worst = worst.max(compare(&arm, &chain, a));
        }
        eprintln!("{label} arm: worst tip gap {worst:.3e} cm over 2016 poses");
    }
}

#[test]
fn solve_angles_drive_the_urdf_to_the_target() {
    let arm = Arm::paper();
    let robot = urdf_rs::read_from_string(&urdf_of(&arm)).unwrap();
    let chain = Chain::new(&robot);
    for t in [
        [10.0f32, 0.0, 30.0],
        [5.0, -10.0, 30.0],
        [20.0, 0.0, 5.0],
        [0.0, 0.0, 47.5],
        [-8.0, 12.0, 20.0],
    ] {
        let s = arm.solve(Target::new(t[0], t[1], t[2])).unwrap();
        let j = s.joints.to_array();
        let q: HashMap<&str, f64> = [
            ("base", j[0]),
            ("shoulder", j[1]),
            ("elbow", j[2]),
            ("wrist_pitch", j[3]),
            ("wrist_roll", arm.home.wrist_roll),
            ("gripper", arm.home.gripper),
        ]
        .into_iter()
        .map(|(n, v)| (n, f64::from(v)))
        .collect();
        let p = chain.pose("tool_tip", &q);
        for i in 0..3 {
            let d = (p[i][3] * 100.0 - f64::from(t[i])).abs();
            assert!(d < 1e-3, "target {t:?}: URDF tip axis {i} off by {d} cm");
        }
    }
}

#[test]
fn joints_links_and_limits() {
    let arm = other_arm();
    let robot = urdf_rs::read_from_string(&urdf_of(&arm)).unwrap();
    assert_eq!(robot.name, ik_core::urdf::ROBOT_NAME);

    let mut links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    links.sort_unstable();
    assert_eq!(
        links,
        [
            "base_link",
            "base_yaw_link",
            "forearm",
            "gripper_jaw",
            "hand",
            "tool_tip",
            "upper_arm",
            "wrist_roll_link"
        ]
    );

    // (name, parent, child, axis) — the kinematic structure the module documents.
    let expected = [
        ("base", "base_link", "base_yaw_link", [0.0, 0.0, 1.0]),
        ("shoulder", "base_yaw_link", "upper_arm", [0.0, -1.0, 0.0]),
        ("elbow", "upper_arm", "forearm", [0.0, -1.0, 0.0]),
        ("wrist_pitch", "forearm", "hand", [0.0, -1.0, 0.0]),
        ("wrist_roll", "hand", "wrist_roll_link", [1.0, 0.0, 0.0]),
        ("gripper", "wrist_roll_link", "gripper_jaw", [0.0, 0.0, 1.0]),
    ];
    assert_eq!(robot.joints.len(), expected.len() + 1);
    for (i, (name, parent, child, axis)) in expected.into_iter().enumerate() {
        let j = robot
            .joints
            .iter()
            .find(|j| j.name == name)
            .unwrap_or_else(|| panic!("joint {name} missing"));
        assert_eq!(j.joint_type, JointType::Revolute, "{name}");
        assert_eq!(
            (j.parent.link.as_str(), j.child.link.as_str()),
            (parent, child)
        );
        assert_eq!(j.axis.xyz.0, axis, "{name} axis");
        // Limits are written in full f32 precision: they read back bit for bit.
        let l = arm.limits[i];
        assert_eq!(j.limit.lower as f32, l.min, "{name} lower");
        assert_eq!(j.limit.upper as f32, l.max, "{name} upper");
        assert_eq!(j.limit.effort as f32, ik_core::urdf::SERVO_EFFORT_NM);
        assert_eq!(j.limit.velocity as f32, ik_core::urdf::SERVO_VELOCITY_RAD_S);
        assert_eq!(j.origin.rpy.0, [0.0; 3], "{name} rpy");
    }
    let tool = robot.joints.iter().find(|j| j.name == "tool").unwrap();
    assert_eq!(tool.joint_type, JointType::Fixed);
    assert_eq!(
        (tool.parent.link.as_str(), tool.child.link.as_str()),
        ("wrist_roll_link", "tool_tip")
    );

    // Origins in metres: base height, L1, L2, L3.
    let origin = |n: &str| {
        robot
            .joints
            .iter()
            .find(|j| j.name == n)
            .unwrap()
            .origin
            .xyz
            .0
    };
    let close = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-9);
    assert!(close(origin("base"), [0.0, 0.0, 0.0]));
    assert!(close(origin("shoulder"), [0.0, 0.0, 0.075]));
    assert!(close(origin("elbow"), [0.10, 0.0, 0.0]));
    assert!(close(origin("wrist_pitch"), [0.145, 0.0, 0.0]));
    assert!(close(origin("wrist_roll"), [0.0, 0.0, 0.0]));
    assert!(close(origin("tool"), [0.09, 0.0, 0.0]));
}

#[test]
fn zero_pose_points_along_x() {
    let arm = Arm::paper();
    let robot = urdf_rs::read_from_string(&urdf_of(&arm)).unwrap();
    let chain = Chain::new(&robot);
    let q: HashMap<&str, f64> = [
        "base",
        "shoulder",
        "elbow",
        "wrist_pitch",
        "wrist_roll",
        "gripper",
    ]
    .into_iter()
    .map(|n| (n, 0.0))
    .collect();
    let p = chain.pose("tool_tip", &q);
    let tip = [p[0][3], p[1][3], p[2][3]];
    let want = [0.365, 0.0, 0.11];
    assert!((0..3).all(|i| (tip[i] - want[i]).abs() < 1e-9), "{tip:?}");
}

#[test]
fn a_broken_arm_gives_no_urdf() {
    type Breakage = fn(&mut Arm);
    let cases: [(&str, Breakage); 4] = [
        ("negative length", |a| a.l1 = -12.0),
        ("NaN length", |a| a.l3 = f32::NAN),
        ("reversed limit", |a| {
            a.limits[2] = JointLimit::from_degrees(90.0, -90.0);
        }),
        ("home outside limits", |a| {
            a.home.joints = Joints::from_degrees([0.0, -30.0, 0.0, 0.0]);
        }),
    ];
    for (what, break_it) in cases {
        let mut arm = Arm::paper();
        break_it(&mut arm);
        assert!(arm.validate().is_err(), "{what}: validates");
        let mut s = String::new();
        assert!(write_urdf(&arm, &mut s).is_err(), "{what}: URDF written");
        assert!(s.is_empty(), "{what}: partial output {s:?}");
    }
}

#[test]
fn zero_base_height_still_parses() {
    let mut arm = Arm::paper();
    arm.base_height = 0.0;
    let robot = urdf_rs::read_from_string(&urdf_of(&arm)).unwrap();
    let chain = Chain::new(&robot);
    let mut rng = Rng(7);
    for _ in 0..200 {
        let a: [f32; 6] = std::array::from_fn(|i| rng.within(arm.limits[i]));
        compare(&arm, &chain, a);
    }
}

/// A broken arm file cannot even be read into an `Arm` (the file route `reachlab --arm` takes).
#[cfg(feature = "serde")]
#[test]
fn a_broken_arm_file_does_not_deserialize() {
    let good = serde_json::to_string(&Arm::paper()).unwrap();
    assert!(serde_json::from_str::<Arm>(&good).is_ok());
    let bad = good.replace("\"l2_cm\":12.0", "\"l2_cm\":0.0");
    assert_ne!(bad, good, "the test edits the file");
    let err = serde_json::from_str::<Arm>(&bad).unwrap_err().to_string();
    assert!(err.contains("l2"), "{err}");
}
