//! Why a URDF document cannot be read as a touchfit arm.

use crate::math::DOF;

/// Why a URDF document is not a serial 7-DOF arm touchfit can use. Every variant names the
/// element (joint or link) at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The XML is malformed or does not follow the URDF schema.
    #[error("malformed URDF: {message}")]
    Xml {
        /// The parser's message.
        message: String,
    },
    /// Two links or two joints share a name.
    #[error("two {element}s are named `{name}`")]
    DuplicateName {
        /// `link` or `joint`.
        element: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint `{joint}` names the link `{link}`, which is not defined")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// Not exactly one link without a parent joint.
    #[error("needs exactly one root link (a link that is no joint's child), found {}", if links.is_empty() { "none (the joints form a loop)".to_string() } else { format!("{}: {}", links.len(), links.join(", ")) })]
    Roots {
        /// The links without a parent joint.
        links: Vec<String>,
    },
    /// The kinematic tree branches: touchfit reads a single serial chain.
    #[error("link `{link}` has {} child joints ({}); touchfit reads a single serial chain", joints.len(), joints.join(", "))]
    Branch {
        /// The link with more than one child.
        link: String,
        /// Its child joints.
        joints: Vec<String>,
    },
    /// A link is the child of more than one joint.
    #[error("link `{link}` is the child of more than one joint ({})", joints.join(", "))]
    SeveralParents {
        /// The link.
        link: String,
        /// Its parent joints.
        joints: Vec<String>,
    },
    /// A link is not connected to the chain from the root.
    #[error("link `{link}` is not connected to the chain from the root link `{root}`")]
    Disconnected {
        /// The unreachable link.
        link: String,
        /// The root link.
        root: String,
    },
    /// A prismatic joint: the model has revolute joints only.
    #[error("joint `{joint}` is prismatic; touchfit models arms with revolute joints only")]
    Prismatic {
        /// The joint.
        joint: String,
    },
    /// A floating, planar or spherical joint, or a mimic joint.
    #[error("joint `{joint}` is {kind}, which touchfit does not model")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// What it is (`floating`, `planar`, `spherical`, `a mimic joint`).
        kind: String,
    },
    /// Not 7 moving joints in the chain.
    #[error("the chain has {found} moving joints ({}), touchfit needs {DOF}", joints.join(", "))]
    DofCount {
        /// How many revolute or continuous joints there are.
        found: usize,
        /// Their names, root first.
        joints: Vec<String>,
    },
    /// A moving joint's `<axis>` is the zero vector or not finite.
    #[error("joint `{joint}`: axis {axis:?} is not a direction")]
    BadAxis {
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A joint's `<limit>` is missing or unusable.
    #[error("joint `{joint}`: {message}")]
    Limits {
        /// The joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A moving link (with the links fixed to it) has no mass.
    #[error("link `{link}` moves with joint `{joint}` but has no <inertial> (no mass), nor has any link fixed to it")]
    MissingInertial {
        /// The link.
        link: String,
        /// The joint that moves it.
        joint: String,
    },
    /// Inertial data that no rigid body has.
    #[error("link `{link}`: {message}")]
    BadInertial {
        /// The link.
        link: String,
        /// What is wrong.
        message: String,
    },
    /// The chain cannot be written as a standard DH table at this joint.
    #[error("joint `{joint}` cannot be expressed in standard DH form: {message}")]
    NotDh {
        /// The joint.
        joint: String,
        /// Why, with the figures.
        message: String,
    },
}
