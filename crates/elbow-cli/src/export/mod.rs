//! Model exporters, one file per format, behind one trait.
//!
//! Both formats put the arm's plane in the world x–z plane with the joint axes along −y, so
//! that a positive `q` turns +x towards +z and the loaders' default gravity (−z) is the
//! arm's −y. Link frames sit at the joints with x along the link; centres of mass at
//! `(lc, 0, 0)`. Inertia about the joint axis is the arm's `I` (about the centre of mass); the
//! two other principal moments, which a planar motion never excites, are set to keep the
//! tensor physical.
//!
//! Friction and rotors, and what each format cannot express (the file says so in a comment,
//! [`limitations`]):
//! - URDF `<dynamics damping="b" friction="c"/>`: viscous `b` and Coulomb `c` (N·m). URDF has
//!   no smoothing speed (elbow's `c (2/π) atan(q̇/v)`; simulators apply their own law) and no
//!   rotors (the rotor terms of `M` are left out).
//! - MJCF `damping="b" frictionloss="c" armature="A"`: MuJoCo's `frictionloss` is dry friction
//!   solved as a constraint, without elbow's smoothing. `armature` adds to the diagonal of `M`
//!   only: `A1 = n1² Ir1 + Ir2`, `A2 = n2² Ir2` are exact, rotor 2's coupling `n2 Ir2` in
//!   `M12` cannot be written.
//! - Both: an inertia about the centre of mass must be positive; an identified link with
//!   `J < m lc²` (dynamically valid, not a rigid body) is written with `1e-12`, and `M` then
//!   differs from elbow's by the missing `|I_c|`.

pub mod mjcf;
pub mod urdf;

use elbow::Arm;

/// A file format an arm can be written in.
pub trait Exporter {
    /// The model as text.
    fn export(&self, arm: &Arm) -> String;
}

/// Principal moments `(ixx, iyy, izz)` about the centre of mass for a link along x rotating
/// about y: `iyy = izz = I` (a slender rod's), `ixx` tiny but positive. MuJoCo rejects zero
/// inertia on a moving body, so a point-mass link (`I = 0`) gets 1e-12 kg m², a change far
/// below any tolerance used against it. An identified link's negative `I` gets the same floor
/// (not a small change: [`limitations`] says so in the file).
pub fn principal_moments(inertia: f64) -> (f64, f64, f64) {
    let i = inertia.max(1e-12);
    (i * 1e-6, i, i)
}

/// Which file format a limitation is about.
#[derive(Clone, Copy, PartialEq)]
pub enum Format {
    Urdf,
    Mjcf,
}

/// What `format` cannot hold of `arm`, one sentence each, written into the file as comments
/// (empty for an arm it holds exactly).
pub fn limitations(arm: &Arm, format: Format) -> Vec<String> {
    let mut out = Vec::new();
    for (name, l) in [("link1", arm.link1()), ("link2", arm.link2())] {
        let ic = l.inertia_about_com();
        if ic < 0.0 {
            out.push(format!(
                "{name}'s inertia about its centre of mass is {ic:e} kg m^2 (an identified joint inertia below m lc^2: \
                 dynamically valid, not a rigid body); the format needs a positive one, so it is written as 1e-12 \
                 and this model's M lacks that {:e} kg m^2",
                -ic
            ));
        }
    }
    if arm.has_coulomb() {
        let c = arm.coulomb();
        out.push(format!(
            "Coulomb friction [{}, {}] N m is written as the simulator's dry friction; elbow smooths it as \
             c (2/pi) atan(qd / {}), which the format cannot express",
            c[0],
            c[1],
            arm.coulomb_speed()
        ));
    }
    if arm.coulomb_time() > 0.0 {
        out.push(format!(
            "the Coulomb switch's widening with the acceleration (coulomb_time = {} s: atan(qd / (v + {} |qdd|))) \
             cannot be expressed and is left out",
            arm.coulomb_time(),
            arm.coulomb_time()
        ));
    }
    let (ir, n) = (arm.rotor_inertia(), arm.gear_ratio());
    if ir != [0.0, 0.0] {
        out.push(match format {
            Format::Urdf => format!(
                "URDF has no rotor inertia: the rotors (Ir = [{}, {}] kg m^2, n = [{}, {}]) are left out, \
                 so M lacks n1^2 Ir1 + Ir2, n2 Ir2 and n2^2 Ir2",
                ir[0], ir[1], n[0], n[1]
            ),
            Format::Mjcf => format!(
                "armature holds the rotors' n1^2 Ir1 + Ir2 (joint1) and n2^2 Ir2 (joint2); rotor 2's coupling \
                 n2 Ir2 = {:e} kg m^2 in M12 cannot be expressed and is left out",
                n[1] * ir[1]
            ),
        });
    }
    out
}

/// [`limitations`] as XML comment lines (`  <!-- ... -->`), each ending in a newline.
pub fn limitation_comments(arm: &Arm, format: Format) -> String {
    limitations(arm, format)
        .iter()
        .map(|l| format!("  <!-- not expressible: {} -->\n", l.replace("--", "-")))
        .collect()
}
