//! MuJoCo MJCF, with the arm's gravity, joint damping, dry friction, rotor armature and
//! torque limits, RK4 at 1 ms.

use super::{limitation_comments, principal_moments, Exporter, Format};
use elbow::{Arm, Link};
use std::fmt::Write;

pub struct Mjcf;

/// A joint's `damping`, `frictionloss` and `armature` (N·m·s/rad, N·m, kg·m²).
struct JointTerms {
    damping: f64,
    frictionloss: f64,
    armature: f64,
}

fn body_head(
    out: &mut String,
    indent: &str,
    name: &str,
    x: f64,
    l: &Link,
    joint: &str,
    j: JointTerms,
) {
    let (ixx, iyy, izz) = principal_moments(l.inertia_about_com());
    let (b, fl, arm) = (j.damping, j.frictionloss, j.armature);
    let _ = write!(
        out,
        r#"{indent}<body name="{name}" pos="{x} 0 0">
{indent}  <joint name="{joint}" type="hinge" axis="0 -1 0" damping="{b}" frictionloss="{fl}" armature="{arm}"/>
{indent}  <inertial pos="{lc} 0 0" mass="{m}" diaginertia="{ixx} {iyy} {izz}"/>
{indent}  <geom type="capsule" fromto="0 0 0 {len} 0 0" size="0.02" contype="0" conaffinity="0"/>
"#,
        lc = l.com,
        m = l.mass,
        len = l.length
    );
}

impl Exporter for Mjcf {
    fn export(&self, arm: &Arm) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<mujoco model="elbow">
  <!-- planar 2R elbow arm exported by elbow: the arm's plane is x-z, joints turn about -y -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option gravity="0 0 {g}" timestep="0.001" integrator="RK4"/>
  <worldbody>
"#,
            g = 0.0 - arm.gravity()
        );
        s += &limitation_comments(arm, Format::Mjcf);
        let (b, c) = (arm.friction(), arm.coulomb());
        let ([ir1, ir2], [n1, n2]) = (arm.rotor_inertia(), arm.gear_ratio());
        // Rotor 2 rides on link 1 (its Ir2 adds to M11); the rest is each rotor's n² Ir.
        let armature = [n1 * n1 * ir1 + ir2, n2 * n2 * ir2];
        let terms = |i: usize| JointTerms {
            damping: b[i],
            frictionloss: c[i],
            armature: armature[i],
        };
        body_head(
            &mut s,
            "    ",
            "link1",
            0.0,
            arm.link1(),
            "joint1",
            terms(0),
        );
        body_head(
            &mut s,
            "      ",
            "link2",
            arm.link1().length,
            arm.link2(),
            "joint2",
            terms(1),
        );
        let _ = write!(
            s,
            "        <site name=\"tip\" pos=\"{} 0 0\"/>\n      </body>\n    </body>\n  </worldbody>\n  <actuator>\n",
            arm.link2().length
        );
        for (i, j) in ["joint1", "joint2"].iter().enumerate() {
            // A passive joint (acrobot, pendubot) has no motor.
            if !arm.actuated()[i] {
                continue;
            }
            match arm.torque_limit() {
                Some(l) => {
                    let _ = writeln!(
                        s,
                        r#"    <motor name="motor{n}" joint="{j}" gear="1" ctrlrange="{lo} {hi}"/>"#,
                        n = i + 1,
                        lo = -l[i],
                        hi = l[i]
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        r#"    <motor name="motor{n}" joint="{j}" gear="1"/>"#,
                        n = i + 1
                    );
                }
            }
        }
        s.push_str("  </actuator>\n</mujoco>\n");
        s
    }
}
