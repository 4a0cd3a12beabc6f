//! Tests of the urdf module.

use super::*;

const ARM: &str = include_str!("../../../tests/data/arm7_test.urdf");

fn err(text: &str) -> UrdfError {
    match parse(text, "arm.urdf") {
        Err(ModelError::Urdf { origin, error }) => {
            assert_eq!(origin, "arm.urdf");
            error
        }
        other => panic!("expected a URDF error, got {other:?}"),
    }
}

/// `text` with `from` replaced by `to`, which must occur exactly once.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(ARM.matches(from).count(), 1, "{from}");
    ARM.replace(from, to)
}

#[test]
fn the_test_arm_reads() {
    let m = parse(ARM, "arm.urdf").unwrap();
    assert_eq!(m.name, "arm7_test");
}

#[test]
fn malformed_xml_is_an_xml_error() {
    let e = err(&ARM.replace("</robot>", ""));
    assert!(matches!(e, UrdfError::Xml { .. }), "{e:?}");
    let e = err(&edit("<mass value=\"1.0\"/>", "<mass value=\"one\"/>"));
    assert!(matches!(e, UrdfError::Xml { .. }), "{e:?}");
    assert!(parse("", "x").is_err());
}

#[test]
fn a_prismatic_joint_is_named() {
    let e = err(&edit(
        "name=\"j3\" type=\"revolute\"",
        "name=\"j3\" type=\"prismatic\"",
    ));
    assert_eq!(e, UrdfError::Prismatic { joint: "j3".into() });
    assert!(e.to_string().contains("`j3`"), "{e}");
    let e = err(&edit(
        "name=\"j5\" type=\"revolute\"",
        "name=\"j5\" type=\"floating\"",
    ));
    assert!(matches!(e, UrdfError::UnsupportedJoint { ref joint, .. } if joint == "j5"));
}

#[test]
fn a_branching_tree_names_the_link() {
    let camera = "<link name=\"camera\"/>\n<joint name=\"camera_mount\" type=\"fixed\">\
        <parent link=\"l3\"/><child link=\"camera\"/></joint>\n</robot>";
    let e = err(&ARM.replace("</robot>", camera));
    assert_eq!(
        e,
        UrdfError::Branch {
            link: "l3".into(),
            joints: vec!["j4".into(), "camera_mount".into()]
        }
    );
    assert!(e.to_string().contains("`l3`"), "{e}");
}

#[test]
fn six_joints_are_counted_and_named() {
    let e = err(&edit(
        "name=\"j7\" type=\"continuous\"",
        "name=\"j7\" type=\"fixed\"",
    ));
    match &e {
        UrdfError::DofCount { found, joints } => {
            assert_eq!(*found, 6);
            assert_eq!(joints.last().map(String::as_str), Some("j6"));
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("6 moving joints"), "{e}");
}

#[test]
fn a_missing_inertial_names_the_link() {
    let start = ARM.find("<link name=\"l4\">").unwrap();
    let end = start + ARM[start..].find("</link>").unwrap();
    let text = format!("{}<link name=\"l4\">{}", &ARM[..start], &ARM[end..]);
    let e = err(&text);
    assert_eq!(
        e,
        UrdfError::MissingInertial {
            link: "l4".into(),
            joint: "j4".into()
        }
    );
    // The tool link may lack one: it is fixed to link 7, which has mass.
    let start = ARM.find("<link name=\"tool\">").unwrap();
    let end = start + ARM[start..].find("</link>").unwrap() + "</link>".len();
    let text = format!("{}<link name=\"tool\"/>{}", &ARM[..start], &ARM[end..]);
    assert!(parse(&text, "x").is_ok());
}

#[test]
fn chains_not_in_dh_form_name_the_joint() {
    // A tool frame whose x axis is tilted off joint 7's normal plane.
    let e = err(&edit(
        "<origin xyz=\"0 0 0.05\" rpy=\"0 0 0.5\"/>",
        "<origin xyz=\"0 0 0.05\" rpy=\"0 0.3 0.5\"/>",
    ));
    assert!(
        matches!(e, UrdfError::NotDh { ref joint, .. } if joint == "j7"),
        "{e:?}"
    );
    assert!(e.to_string().contains("`tool`"), "{e}");
    // A tool frame whose x axis passes beside joint 7's axis.
    let e = err(&edit(
        "<origin xyz=\"0 0 0.05\" rpy=\"0 0 0.5\"/>",
        "<origin xyz=\"0 0.01 0.05\" rpy=\"0 0 0\"/>",
    ));
    assert!(e.to_string().contains("misses"), "{e}");
    // Joint 1 off the root's z axis.
    let e = err(&edit(
        "<origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>",
        "<origin xyz=\"0.1 0 0.1\" rpy=\"0 0 0\"/>",
    ));
    assert!(
        matches!(e, UrdfError::NotDh { ref joint, .. } if joint == "j1"),
        "{e:?}"
    );
    // Moving joint 1 along its own axis is fine: only the line matters.
    assert!(parse(
        &edit(
            "<origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>",
            "<origin xyz=\"0 0 0.3\" rpy=\"0 0 0\"/>"
        ),
        "x"
    )
    .is_ok());
}

#[test]
fn limits_and_names_are_checked() {
    let e = err(&edit(
        "<limit lower=\"-3.1\" upper=\"3.1\" effort=\"3\" velocity=\"5\"/>",
        "<limit effort=\"3\" velocity=\"5\"/>",
    ));
    assert!(
        matches!(e, UrdfError::Limits { ref joint, .. } if joint == "j7"),
        "{e:?}"
    );
    let e = err(&edit("effort=\"20\"", "effort=\"0\""));
    assert!(
        matches!(e, UrdfError::Limits { ref joint, .. } if joint == "j4"),
        "{e:?}"
    );
    let e = err(&edit("<child link=\"l5\"/>", "<child link=\"l55\"/>"));
    assert_eq!(
        e,
        UrdfError::UnknownLink {
            joint: "j5".into(),
            link: "l55".into()
        }
    );
    let e = err(&edit("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 0\"/>"));
    assert!(
        matches!(e, UrdfError::BadAxis { ref joint, .. } if joint == "j5"),
        "{e:?}"
    );
    let e = err(&ARM.replace("</robot>", "<link name=\"stray\"/></robot>"));
    assert!(
        matches!(e, UrdfError::Roots { ref links } if links.len() == 2),
        "{e:?}"
    );
}

#[test]
fn numbers_beyond_any_arm_are_refused_with_their_element() {
    for (from, to, names) in [
        (
            "<origin xyz=\"0 0 0.2\"/>",
            "<origin xyz=\"0 0 1e308\"/>",
            "joint `j2`",
        ),
        ("<mass value=\"5.0\"/>", "<mass value=\"1e308\"/>", "kg"),
        (
            "<inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/>",
            "<inertia ixx=\"1e300\" ixy=\"0\" ixz=\"0\" iyy=\"1e300\" iyz=\"0\" izz=\"1e300\"/>",
            "kg m^2",
        ),
        (
            "<origin xyz=\"0.01 -0.02 0.1\" rpy=\"0.1 0.2 0.3\"/>",
            "<origin xyz=\"0.01 -0.02 1e200\" rpy=\"0.1 0.2 0.3\"/>",
            "<inertial><origin xyz>",
        ),
        (
            "<limit lower=\"-1.8\" upper=\"1.8\" effort=\"60\" velocity=\"2\"/>",
            "<limit lower=\"-1e300\" upper=\"1.8\" effort=\"60\" velocity=\"2\"/>",
            "two turns",
        ),
        (
            "<limit lower=\"-1.8\" upper=\"1.8\" effort=\"60\" velocity=\"2\"/>",
            "<limit lower=\"-1.8\" upper=\"1.8\" effort=\"1e308\" velocity=\"2\"/>",
            "effort",
        ),
        (
            "<dynamics damping=\"0.5\" friction=\"0\"/>",
            "<dynamics damping=\"1e308\" friction=\"0\"/>",
            "damping",
        ),
    ] {
        let e = err(&edit(from, to)).to_string();
        assert!(e.contains(names), "{to}: {e}");
    }
}
