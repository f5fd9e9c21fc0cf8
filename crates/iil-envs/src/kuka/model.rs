//! The arm model: the URDF read with urdf-rs, checked, and turned into the kinematic chain
//! that the inverse kinematics uses. rapier3d-urdf builds the simulated multibody from the
//! same parsed [`Robot`] (see `scene.rs`).

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d_urdf::urdf_rs::{self, JointType, Link, Robot};

use super::chain::{ChainJoint, DOF, KinematicChain};
use crate::EnvError;

/// The URDF shipped with iil, embedded so the env works from any directory.
pub const BUNDLED_URDF: &str = include_str!("../../../../data/kuka_iiwa/kuka_iiwa.urdf");
/// The name the bundled URDF is reported under.
pub const BUNDLED_URDF_NAME: &str = "data/kuka_iiwa/kuka_iiwa.urdf";
/// The link whose origin is the end effector (the tool tip).
pub const EE_LINK: &str = "iiwa_tool_tip";

/// A parsed and checked arm description.
#[derive(Clone, Debug)]
pub struct ArmModel {
    /// The URDF as parsed.
    pub robot: Robot,
    /// Base to end effector, for the inverse kinematics.
    pub chain: KinematicChain,
    /// Indices into `robot.joints` of the [`DOF`] revolute joints, base to flange.
    pub actuated: Vec<usize>,
}

/// Parses the URDF `text` (reported as `file` in errors) and checks that it describes a
/// serial arm from a root link to [`EE_LINK`] with exactly [`DOF`] limited revolute joints,
/// and that every moving link has a positive mass.
pub fn load(file: &str, text: &str) -> Result<ArmModel, EnvError> {
    let bad = |message: String| EnvError::Model {
        file: file.to_string(),
        message,
    };
    let robot = urdf_rs::read_from_string(text).map_err(|e| bad(format!("malformed URDF: {e}")))?;
    let link = |name: &str| robot.links.iter().find(|l| l.name == name);
    for joint in &robot.joints {
        for (role, name) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
            if link(name).is_none() {
                return Err(bad(format!(
                    "<joint name=\"{}\"> names {role} link \"{name}\", which has no <link>",
                    joint.name
                )));
            }
        }
    }
    if link(EE_LINK).is_none() {
        return Err(bad(format!(
            "missing <link name=\"{EE_LINK}\"> (the end effector)"
        )));
    }
    let mut path = Vec::new();
    let mut current = EE_LINK;
    while let Some(i) = robot.joints.iter().position(|j| j.child.link == current) {
        if path.contains(&i) || path.len() > robot.joints.len() {
            return Err(bad(format!(
                "kinematic loop through <link name=\"{current}\">"
            )));
        }
        path.push(i);
        current = &robot.joints[i].parent.link;
    }
    path.reverse();
    let mut joints = Vec::with_capacity(path.len());
    let mut actuated = Vec::with_capacity(DOF);
    for &i in &path {
        let joint = &robot.joints[i];
        let axis = match &joint.joint_type {
            JointType::Fixed => None,
            JointType::Revolute => {
                let [x, y, z] = joint.axis.xyz.0;
                let axis = Unit::try_new(Vector3::new(x, y, z), 1e-9).ok_or_else(|| {
                    bad(format!("<joint name=\"{}\"> has a zero <axis>", joint.name))
                })?;
                if joint.limit.lower.partial_cmp(&joint.limit.upper)
                    != Some(std::cmp::Ordering::Less)
                {
                    return Err(bad(format!(
                        "<joint name=\"{}\"> needs a <limit> with lower < upper (got {} .. {})",
                        joint.name, joint.limit.lower, joint.limit.upper
                    )));
                }
                let child = link(&joint.child.link).expect("checked above");
                if child.inertial.mass.value <= 0.0 {
                    return Err(bad(format!(
                        "<link name=\"{}\"> needs an <inertial> with a positive mass",
                        child.name
                    )));
                }
                actuated.push(i);
                Some(axis)
            }
            other => {
                return Err(bad(format!(
                    "<joint name=\"{}\"> is {other:?}; the arm supports revolute and fixed joints",
                    joint.name
                )));
            }
        };
        joints.push(ChainJoint {
            origin: isometry(&joint.origin),
            axis,
            lower: joint.limit.lower,
            upper: joint.limit.upper,
        });
    }
    if actuated.len() != DOF {
        return Err(bad(format!(
            "the chain from <link name=\"{current}\"> to <link name=\"{EE_LINK}\"> has {} revolute joints; the LBR iiwa has {DOF}",
            actuated.len()
        )));
    }
    Ok(ArmModel {
        chain: KinematicChain::new(joints),
        robot,
        actuated,
    })
}

/// A URDF `<origin>` as an isometry (rpy are fixed-axis roll, pitch, yaw).
pub fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// The flat colour of each `<collision>` of `link`: the colour of the `<visual>` at the same
/// index, else of the first visual, else grey. Named materials resolve through `robot`.
pub fn collision_colours(robot: &Robot, link: &Link) -> Vec<[f32; 3]> {
    let colour_of = |visual: &urdf_rs::Visual| {
        let material = visual.material.as_ref()?;
        let color = material.color.as_ref().or_else(|| {
            let named = robot.materials.iter().find(|m| m.name == material.name)?;
            named.color.as_ref()
        })?;
        let [r, g, b, _] = color.rgba.0;
        Some([r as f32, g as f32, b as f32])
    };
    let fallback = link.visual.first().and_then(colour_of).unwrap_or([0.5; 3]);
    (0..link.collision.len())
        .map(|i| link.visual.get(i).and_then(colour_of).unwrap_or(fallback))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(text: &str) -> String {
        load("arm.urdf", text).unwrap_err().to_string()
    }

    #[test]
    fn bundled_urdf_loads() {
        let model = load(BUNDLED_URDF_NAME, BUNDLED_URDF).unwrap();
        assert_eq!(model.actuated.len(), DOF);
        let names: Vec<_> = model
            .actuated
            .iter()
            .map(|&i| &model.robot.joints[i].name)
            .collect();
        assert_eq!(names[0], "iiwa_joint_1");
        assert_eq!(names[6], "iiwa_joint_7");
    }

    #[test]
    fn malformed_xml_names_the_file() {
        let e = error_of("<robot name=\"x\"><link name=\"a\"></robot>");
        assert!(e.starts_with("arm.urdf: malformed URDF"), "{e}");
    }

    #[test]
    fn missing_link_names_the_joint_and_link() {
        let text = BUNDLED_URDF.replace(
            "<link name=\"iiwa_link_3\">",
            "<link name=\"iiwa_link_3b\">",
        );
        let e = error_of(&text);
        assert!(
            e.contains("arm.urdf") && e.contains("iiwa_joint_3") && e.contains("\"iiwa_link_3\""),
            "{e}"
        );
    }

    #[test]
    fn missing_end_effector_is_an_error() {
        let text = BUNDLED_URDF.replace("iiwa_tool_tip", "tip");
        let e = error_of(&text);
        assert!(e.contains(EE_LINK), "{e}");
    }

    #[test]
    fn missing_limit_is_an_error_naming_the_joint() {
        let text = BUNDLED_URDF.replace(
            "<limit lower=\"-2.09440\" upper=\"2.09440\" effort=\"40\" velocity=\"2.35619\"/>",
            "",
        );
        let e = error_of(&text);
        assert!(e.contains("iiwa_joint_6") && e.contains("<limit>"), "{e}");
    }

    #[test]
    fn colours_follow_visual_materials() {
        let model = load(BUNDLED_URDF_NAME, BUNDLED_URDF).unwrap();
        let link2 = model
            .robot
            .links
            .iter()
            .find(|l| l.name == "iiwa_link_2")
            .unwrap();
        let colours = collision_colours(&model.robot, link2);
        assert_eq!(colours.len(), 2);
        assert_ne!(colours[0], colours[1]);
        assert_eq!(colours[1], [1.0, 0.42, 0.04]);
    }
}
