//! Joint names to body roles.
//!
//! Every reader keeps the file's own joint names (outputs such as `footplant denoise` write them back); this
//! module decides which joint plays which role. Explicit presets exist for the skeletons we know (Kinect v1, v2,
//! Azure, UCalgary's 18 joints, CMU, Bandai-Namco, Mixamo/Brekel); anything else goes through a generic alias
//! resolver (`FootL`, `Foot_L`, `LeftFoot`, `FOOT_LEFT`, `Foot Left`, `mixamorig:LeftFoot` all name the same
//! joint), and a user mapping file overrides both.
//!
//! The one real ambiguity is "foot": in Kinect skeletons FootLeft is a point near the toes (the ankle is a joint
//! of its own), in BVH skeletons LeftFoot is the ankle (the toes are LeftToeBase / Toes_L). We resolve it per side:
//! when the skeleton has an ankle joint, "foot" is the toe role, otherwise it is the ankle.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Pelvis,
    Chest,
    Neck,
    Head,
    LeftHip,
    RightHip,
    LeftKnee,
    RightKnee,
    LeftAnkle,
    RightAnkle,
    /// The joint nearest the toes: Kinect FootLeft, BVH LeftToeBase / Toes_L.
    LeftToe,
    RightToe,
    LeftHeel,
    RightHeel,
    LeftShoulder,
    RightShoulder,
    LeftElbow,
    RightElbow,
    LeftWrist,
    RightWrist,
}

impl Role {
    pub const ALL: [Role; 20] = [
        Role::Pelvis,
        Role::Chest,
        Role::Neck,
        Role::Head,
        Role::LeftHip,
        Role::RightHip,
        Role::LeftKnee,
        Role::RightKnee,
        Role::LeftAnkle,
        Role::RightAnkle,
        Role::LeftToe,
        Role::RightToe,
        Role::LeftHeel,
        Role::RightHeel,
        Role::LeftShoulder,
        Role::RightShoulder,
        Role::LeftElbow,
        Role::RightElbow,
        Role::LeftWrist,
        Role::RightWrist,
    ];
    /// Roles the detector cannot work without (the pelvis is derived from the hips when absent).
    pub const REQUIRED: [Role; 8] = [
        Role::LeftHip,
        Role::RightHip,
        Role::LeftKnee,
        Role::RightKnee,
        Role::LeftAnkle,
        Role::RightAnkle,
        Role::LeftToe,
        Role::RightToe,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Role::Pelvis => "pelvis",
            Role::Chest => "chest",
            Role::Neck => "neck",
            Role::Head => "head",
            Role::LeftHip => "left_hip",
            Role::RightHip => "right_hip",
            Role::LeftKnee => "left_knee",
            Role::RightKnee => "right_knee",
            Role::LeftAnkle => "left_ankle",
            Role::RightAnkle => "right_ankle",
            Role::LeftToe => "left_toe",
            Role::RightToe => "right_toe",
            Role::LeftHeel => "left_heel",
            Role::RightHeel => "right_heel",
            Role::LeftShoulder => "left_shoulder",
            Role::RightShoulder => "right_shoulder",
            Role::LeftElbow => "left_elbow",
            Role::RightElbow => "right_elbow",
            Role::LeftWrist => "left_wrist",
            Role::RightWrist => "right_wrist",
        }
    }

    pub fn from_name(s: &str) -> Option<Role> {
        Role::ALL.iter().copied().find(|r| r.name() == s)
    }
}

/// Which joint index plays each role.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RoleMap {
    map: BTreeMap<Role, usize>,
}

impl RoleMap {
    pub fn get(&self, r: Role) -> Option<usize> {
        self.map.get(&r).copied()
    }
    pub fn set(&mut self, r: Role, j: usize) {
        self.map.insert(r, j);
    }
    pub fn iter(&self) -> impl Iterator<Item = (Role, usize)> + '_ {
        self.map.iter().map(|(r, j)| (*r, *j))
    }
    pub fn role_of(&self, j: usize) -> Option<Role> {
        self.map.iter().find(|(_, jj)| **jj == j).map(|(r, _)| *r)
    }
}

/// The skeleton family a set of joint names belongs to (reported by `info`, and it picks the preset).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Skeleton {
    KinectV1,
    KinectV2,
    Azure,
    Cmu,
    Bandai,
    Mixamo,
    Generic,
}

impl Skeleton {
    pub fn name(self) -> &'static str {
        match self {
            Skeleton::KinectV1 => "kinect_v1",
            Skeleton::KinectV2 => "kinect_v2",
            Skeleton::Azure => "azure",
            Skeleton::Cmu => "cmu",
            Skeleton::Bandai => "bandai",
            Skeleton::Mixamo => "mixamo",
            Skeleton::Generic => "generic",
        }
    }
    pub fn from_name(s: &str) -> Option<Skeleton> {
        [
            Skeleton::KinectV1,
            Skeleton::KinectV2,
            Skeleton::Azure,
            Skeleton::Cmu,
            Skeleton::Bandai,
            Skeleton::Mixamo,
            Skeleton::Generic,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }
}

/// Kinect v1 SDK joint order (UTKinect text files use it without names).
pub const KINECT_V1_JOINTS: [&str; 20] = [
    "HipCenter",
    "Spine",
    "ShoulderCenter",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
];

/// Kinect v2 SDK joint order (the body-stream text layout uses it without names).
pub const KINECT_V2_JOINTS: [&str; 25] = [
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
];

/// Azure Kinect Body Tracking SDK joint order (k4abt_joint_id_t).
pub const AZURE_JOINTS: [&str; 32] = [
    "PELVIS",
    "SPINE_NAVEL",
    "SPINE_CHEST",
    "NECK",
    "CLAVICLE_LEFT",
    "SHOULDER_LEFT",
    "ELBOW_LEFT",
    "WRIST_LEFT",
    "HAND_LEFT",
    "HANDTIP_LEFT",
    "THUMB_LEFT",
    "CLAVICLE_RIGHT",
    "SHOULDER_RIGHT",
    "ELBOW_RIGHT",
    "WRIST_RIGHT",
    "HAND_RIGHT",
    "HANDTIP_RIGHT",
    "THUMB_RIGHT",
    "HIP_LEFT",
    "KNEE_LEFT",
    "ANKLE_LEFT",
    "FOOT_LEFT",
    "HIP_RIGHT",
    "KNEE_RIGHT",
    "ANKLE_RIGHT",
    "FOOT_RIGHT",
    "HEAD",
    "NOSE",
    "EYE_LEFT",
    "EAR_LEFT",
    "EYE_RIGHT",
    "EAR_RIGHT",
];

/// Explicit presets: (skeleton, [(role, joint name)]). Names compare after [`normalize`], so UCalgary's
/// `Foot Left` matches Kinect v2's `FootLeft`. Kinect v1 and v2 share leg names and differ by the pelvis
/// (HipCenter / SpineBase).
fn presets() -> Vec<(Skeleton, Vec<(Role, &'static str)>)> {
    use Role::*;
    let legs = |hl, hr, kl, kr, al, ar, tl, tr| {
        vec![
            (LeftHip, hl),
            (RightHip, hr),
            (LeftKnee, kl),
            (RightKnee, kr),
            (LeftAnkle, al),
            (RightAnkle, ar),
            (LeftToe, tl),
            (RightToe, tr),
        ]
    };
    let mut v = Vec::new();
    let mut k1 = legs(
        "HipLeft",
        "HipRight",
        "KneeLeft",
        "KneeRight",
        "AnkleLeft",
        "AnkleRight",
        "FootLeft",
        "FootRight",
    );
    k1.extend([
        (Pelvis, "HipCenter"),
        (Chest, "ShoulderCenter"),
        (Head, "Head"),
    ]);
    v.push((Skeleton::KinectV1, k1));
    let mut k2 = legs(
        "HipLeft",
        "HipRight",
        "KneeLeft",
        "KneeRight",
        "AnkleLeft",
        "AnkleRight",
        "FootLeft",
        "FootRight",
    );
    k2.extend([
        (Pelvis, "SpineBase"),
        (Chest, "SpineShoulder"),
        (Neck, "Neck"),
        (Head, "Head"),
    ]);
    v.push((Skeleton::KinectV2, k2));
    let mut az = legs(
        "HIP_LEFT",
        "HIP_RIGHT",
        "KNEE_LEFT",
        "KNEE_RIGHT",
        "ANKLE_LEFT",
        "ANKLE_RIGHT",
        "FOOT_LEFT",
        "FOOT_RIGHT",
    );
    az.extend([
        (Pelvis, "PELVIS"),
        (Chest, "SPINE_CHEST"),
        (Neck, "NECK"),
        (Head, "HEAD"),
    ]);
    v.push((Skeleton::Azure, az));
    let mut cmu = legs(
        "LeftUpLeg",
        "RightUpLeg",
        "LeftLeg",
        "RightLeg",
        "LeftFoot",
        "RightFoot",
        "LeftToeBase",
        "RightToeBase",
    );
    cmu.extend([
        (Pelvis, "Hips"),
        (Neck, "Neck"),
        (Head, "Head"),
        (Chest, "Spine1"),
    ]);
    v.push((Skeleton::Cmu, cmu));
    let mut bn = legs(
        "UpperLeg_L",
        "UpperLeg_R",
        "LowerLeg_L",
        "LowerLeg_R",
        "Foot_L",
        "Foot_R",
        "Toes_L",
        "Toes_R",
    );
    bn.extend([
        (Pelvis, "Hips"),
        (Chest, "Chest"),
        (Neck, "Neck"),
        (Head, "Head"),
    ]);
    v.push((Skeleton::Bandai, bn));
    let mut mx = legs(
        "LeftUpLeg",
        "RightUpLeg",
        "LeftLeg",
        "RightLeg",
        "LeftFoot",
        "RightFoot",
        "LeftToeBase",
        "RightToeBase",
    );
    mx.extend([(Pelvis, "Hips"), (Neck, "Neck"), (Head, "Head")]);
    v.push((Skeleton::Mixamo, mx));
    v
}

/// Lower case, namespace prefix (`mixamorig:`) dropped, separators removed: `Foot_Left`, `FOOT LEFT`,
/// `foot.left` and `FootLeft` all become `footleft`.
pub fn normalize(name: &str) -> String {
    let base = name.rsplit(':').next().unwrap_or(name);
    base.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    L,
    R,
}

/// Base words of limb joints, as they appear once the side is removed.
const LIMB_BASES: [&str; 31] = [
    "hip",
    "upleg",
    "upperleg",
    "thigh",
    "femur",
    "hipjoint",
    "knee",
    "leg",
    "lowerleg",
    "shin",
    "calf",
    "tibia",
    "ankle",
    "foot",
    "toe",
    "toes",
    "toebase",
    "ball",
    "bigtoe",
    "footindex",
    "heel",
    "shoulder",
    "should",
    "upperarm",
    "arm",
    "elbow",
    "forearm",
    "lowerarm",
    "wrist",
    "hand",
    "clavicle",
];

/// Split a normalized name into (limb base, side) when it has one.
fn split_side(n: &str) -> Option<(&str, Side)> {
    let tries: [(&str, Side, bool); 8] = [
        ("left", Side::L, false),
        ("right", Side::R, false),
        ("left", Side::L, true),
        ("right", Side::R, true),
        ("l", Side::L, false),
        ("r", Side::R, false),
        ("l", Side::L, true),
        ("r", Side::R, true),
    ];
    for (word, side, prefix) in tries {
        let base = if prefix {
            n.strip_prefix(word)
        } else {
            n.strip_suffix(word)
        };
        if let Some(b) = base {
            if LIMB_BASES.contains(&b) {
                return Some((b, side));
            }
        }
    }
    None
}

/// The generic resolver: roles from name patterns alone.
fn generic_roles(names: &[String]) -> RoleMap {
    let norm: Vec<String> = names.iter().map(|n| normalize(n)).collect();
    let mut rm = RoleMap::default();
    let find_center = |cands: &[&str]| -> Option<usize> {
        cands.iter().find_map(|c| norm.iter().position(|n| n == c))
    };
    if let Some(j) = find_center(&[
        "pelvis",
        "hipcenter",
        "spinebase",
        "hips",
        "hip",
        "midhip",
        "waist",
    ]) {
        rm.set(Role::Pelvis, j);
    }
    if let Some(j) = find_center(&[
        "spineshoulder",
        "shouldercenter",
        "spinechest",
        "chest",
        "upperchest",
        "spine2",
    ]) {
        rm.set(Role::Chest, j);
    }
    if let Some(j) = find_center(&["neck", "neck1"]) {
        rm.set(Role::Neck, j);
    }
    if let Some(j) = find_center(&["head"]) {
        rm.set(Role::Head, j);
    }
    for side in [Side::L, Side::R] {
        let find = |bases: &[&str]| -> Option<usize> {
            bases.iter().find_map(|b| {
                norm.iter()
                    .position(|n| split_side(n).is_some_and(|(nb, s)| nb == *b && s == side))
            })
        };
        let pick = |l: Role, r: Role| if side == Side::L { l } else { r };
        let has_ankle = find(&["ankle"]).is_some();
        let slots: [(Role, Vec<&str>); 7] = [
            (
                pick(Role::LeftHip, Role::RightHip),
                vec!["upleg", "upperleg", "thigh", "femur", "hip"],
            ),
            (
                pick(Role::LeftKnee, Role::RightKnee),
                vec!["knee", "lowerleg", "shin", "calf", "tibia", "leg"],
            ),
            (
                pick(Role::LeftAnkle, Role::RightAnkle),
                if has_ankle {
                    vec!["ankle"]
                } else {
                    vec!["foot"]
                },
            ),
            (
                pick(Role::LeftToe, Role::RightToe),
                if has_ankle {
                    vec![
                        "foot",
                        "toebase",
                        "toe",
                        "toes",
                        "ball",
                        "bigtoe",
                        "footindex",
                    ]
                } else {
                    vec!["toebase", "toe", "toes", "ball", "bigtoe", "footindex"]
                },
            ),
            (pick(Role::LeftHeel, Role::RightHeel), vec!["heel"]),
            (
                pick(Role::LeftShoulder, Role::RightShoulder),
                vec!["shoulder", "should", "arm", "upperarm"],
            ),
            (
                pick(Role::LeftElbow, Role::RightElbow),
                vec!["elbow", "forearm", "lowerarm"],
            ),
        ];
        for (role, bases) in slots {
            if let Some(j) = find(&bases) {
                rm.set(role, j);
            }
        }
        if let Some(j) = find(&["wrist", "hand"]) {
            rm.set(pick(Role::LeftWrist, Role::RightWrist), j);
        }
    }
    rm
}

/// Resolve roles: the first preset whose leg joints all exist, else the generic resolver. Returns the skeleton
/// family it recognised.
pub fn resolve_roles(names: &[String], preset: Option<Skeleton>) -> (Skeleton, RoleMap) {
    let norm: Vec<String> = names.iter().map(|n| normalize(n)).collect();
    let index = |n: &str| norm.iter().position(|x| *x == normalize(n));
    for (sk, table) in presets() {
        if preset.is_some_and(|p| p != sk) {
            continue;
        }
        // The 8 leg joints and the pelvis (the first entry after the legs) must all exist; the rest is optional.
        let legs_present = table.iter().take(9).all(|(_, n)| index(n).is_some());
        // CMU and Mixamo share leg names; CMU has LHipJoint / RHipJoint.
        let cmu_marker = index("LHipJoint").is_some();
        if !legs_present || (sk == Skeleton::Mixamo && cmu_marker && preset.is_none()) {
            continue;
        }
        if sk == Skeleton::Cmu && !cmu_marker && preset.is_none() {
            continue;
        }
        let mut rm = generic_roles(names);
        for (role, n) in &table {
            if let Some(j) = index(n) {
                rm.set(*role, j);
            }
        }
        return (sk, rm);
    }
    (Skeleton::Generic, generic_roles(names))
}

/// A user mapping file: JSON object from role name (`left_ankle`, ...) to joint name in the take, e.g.
/// `{"left_toe": "L_Toe", "right_toe": "R_Toe"}`. Entries override the automatic mapping.
pub fn apply_user_map(
    names: &[String],
    rm: &mut RoleMap,
    map: &BTreeMap<String, String>,
) -> Result<(), String> {
    for (role_name, joint) in map {
        let role = Role::from_name(role_name).ok_or_else(|| {
            format!(
                "unknown role '{role_name}' in joint map (roles: {})",
                Role::ALL
                    .iter()
                    .map(|r| r.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        let j = names
            .iter()
            .position(|n| n == joint || normalize(n) == normalize(joint))
            .ok_or_else(|| {
                format!("joint map names '{joint}' for {role_name}, but the take has no such joint")
            })?;
        rm.set(role, j);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn aliases_normalize_to_one_joint() {
        for n in [
            "FootL",
            "Foot_L",
            "LeftFoot",
            "FOOT_LEFT",
            "Foot Left",
            "mixamorig:LeftFoot",
            "foot.left",
        ] {
            let norm = normalize(n);
            let (base, side) = split_side(&norm).unwrap();
            assert_eq!((base, side), ("foot", Side::L), "{n}");
        }
        assert_eq!(split_side("ear"), None);
    }

    #[test]
    fn kinect_foot_is_toe_bvh_foot_is_ankle() {
        let (sk, rm) = resolve_roles(&KINECT_V1_JOINTS.map(String::from), None);
        assert_eq!(sk, Skeleton::KinectV1);
        assert_eq!(rm.get(Role::LeftToe), Some(15));
        assert_eq!(rm.get(Role::LeftAnkle), Some(14));
        assert_eq!(rm.get(Role::Pelvis), Some(0));
        let bvh = names(&[
            "Hips",
            "LHipJoint",
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "LeftToeBase",
            "RHipJoint",
            "RightUpLeg",
            "RightLeg",
            "RightFoot",
            "RightToeBase",
        ]);
        let (sk, rm) = resolve_roles(&bvh, None);
        assert_eq!(sk, Skeleton::Cmu);
        assert_eq!(rm.get(Role::LeftHip), Some(2));
        assert_eq!(rm.get(Role::LeftAnkle), Some(4));
        assert_eq!(rm.get(Role::RightToe), Some(10));
    }

    #[test]
    fn generic_names_resolve() {
        let n = names(&[
            "pelvis", "l_thigh", "l_shin", "l_foot", "l_toes", "r_thigh", "r_shin", "r_foot",
            "r_toes",
        ]);
        let (sk, rm) = resolve_roles(&n, None);
        assert_eq!(sk, Skeleton::Generic);
        assert_eq!(rm.get(Role::LeftHip), Some(1));
        assert_eq!(rm.get(Role::LeftKnee), Some(2));
        assert_eq!(rm.get(Role::LeftAnkle), Some(3));
        assert_eq!(rm.get(Role::LeftToe), Some(4));
        assert_eq!(rm.get(Role::RightToe), Some(8));
    }

    #[test]
    fn user_map_overrides_and_rejects_unknown() {
        let n = names(&["a", "b"]);
        let mut rm = RoleMap::default();
        let mut m = BTreeMap::new();
        m.insert("left_toe".to_string(), "b".to_string());
        apply_user_map(&n, &mut rm, &m).unwrap();
        assert_eq!(rm.get(Role::LeftToe), Some(1));
        m.insert("left_tail".to_string(), "a".to_string());
        assert!(apply_user_map(&n, &mut rm, &m)
            .unwrap_err()
            .contains("unknown role"));
    }
}
