//! URDF (ROS, Pinocchio, Drake). URDF has no gravity element: loaders assume 9.81 m/s²
//! along −z; the arm's own value is written in a comment, and differs only if `g ≠ 9.81`.

use super::{limitation_comments, principal_moments, Exporter, Format};
use elbow::{Arm, Link};
use std::fmt::Write;

pub struct Urdf;

fn link(out: &mut String, name: &str, l: &Link) {
    let (ixx, iyy, izz) = principal_moments(l.inertia_about_com());
    let _ = write!(
        out,
        r#"  <link name="{name}">
    <inertial>
      <origin xyz="{lc} 0 0" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>
    </inertial>
    <visual>
      <origin xyz="{half} 0 0" rpy="0 0 0"/>
      <geometry><box size="{len} 0.04 0.04"/></geometry>
    </visual>
  </link>
"#,
        lc = l.com,
        m = l.mass,
        half = l.length / 2.0,
        len = l.length,
    );
}

fn joint(
    out: &mut String,
    name: &str,
    parent: &str,
    child: &str,
    x: f64,
    (b, c): (f64, f64),
    effort: Option<f64>,
) {
    let _ = write!(
        out,
        r#"  <joint name="{name}" type="continuous">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{x} 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <dynamics damping="{b}" friction="{c}"/>
"#
    );
    if let Some(e) = effort {
        let _ = writeln!(out, r#"    <limit effort="{e}" velocity="1e6"/>"#);
    }
    out.push_str("  </joint>\n");
}

impl Exporter for Urdf {
    fn export(&self, arm: &Arm) -> String {
        let mut s = String::new();
        let (b, c) = (arm.friction(), arm.coulomb());
        let lim = arm.torque_limit();
        let _ = write!(
            s,
            "<?xml version=\"1.0\"?>\n<!-- planar 2R elbow arm exported by elbow; gravity {} m/s^2 along -z (the arm's -y); \
             joints turn about -y so +q lifts +x towards +z -->\n<robot name=\"elbow\">\n  <link name=\"base\"/>\n",
            arm.gravity()
        );
        s += &limitation_comments(arm, Format::Urdf);
        joint(
            &mut s,
            "joint1",
            "base",
            "link1",
            0.0,
            (b[0], c[0]),
            lim.map(|l| l[0]),
        );
        link(&mut s, "link1", arm.link1());
        joint(
            &mut s,
            "joint2",
            "link1",
            "link2",
            arm.link1().length,
            (b[1], c[1]),
            lim.map(|l| l[1]),
        );
        link(&mut s, "link2", arm.link2());
        let _ = write!(
            s,
            "  <joint name=\"tip_joint\" type=\"fixed\">\n    <parent link=\"link2\"/>\n    <child link=\"tip\"/>\n    \
             <origin xyz=\"{} 0 0\" rpy=\"0 0 0\"/>\n  </joint>\n  <link name=\"tip\"/>\n</robot>\n",
            arm.link2().length
        );
        s
    }
}
