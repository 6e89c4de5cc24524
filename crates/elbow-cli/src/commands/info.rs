//! `elbow info`: the arm's parameters, reach, workspace and DH table.
//!
//! An identified link whose inertia about the joint is below `m lc²` (an implied negative
//! inertia about its centre of mass) is simulated as given: `info` says so on standard error
//! (`warning: ...`) and in the JSON's `warnings`, and does not refuse it.

use crate::context::{sig, Context};
use crate::error::{CliError, CliResult};
use elbow::Workspace;
use serde_json::json;

pub fn run(ctx: &Context) -> CliResult<()> {
    // The reach's area is π (outer² − inner²): lengths near 1e154 and above overflow it, and
    // an answer with no finite value to print is an input error, not a `null`.
    let w = Workspace::of(&ctx.arm);
    if !w.area().is_finite() {
        return Err(CliError::input(format!(
            "link lengths {} m and {} m: the workspace's area overflows; give lengths of a physical size",
            elbow_scenario::text::num(ctx.arm.link1().length),
            elbow_scenario::text::num(ctx.arm.link2().length)
        )));
    }
    if ctx.json {
        print_json(ctx);
        return Ok(());
    }
    let arm = &ctx.arm;
    for w in warnings(arm) {
        eprintln!("warning: {w}");
    }
    print_parameters(arm);
    print_geometry(ctx);
    Ok(())
}

/// The whole answer as one JSON object (`docs/cli.md`).
fn print_json(ctx: &Context) {
    let arm = &ctx.arm;
    let w = Workspace::of(arm);
    let link = |l: &elbow::Link| {
        json!({"mass": l.mass, "length": l.length, "com": l.com,
               "inertia": l.inertia_about_com(), "joint_inertia": l.inertia_about_joint()})
    };
    ctx.print_json(&json!({
        "link1": link(arm.link1()),
        "link2": link(arm.link2()),
        "gravity": arm.gravity(),
        "friction": arm.friction(),
        "coulomb": arm.coulomb(),
        "coulomb_speed": arm.coulomb_speed(),
        "coulomb_time": arm.coulomb_time(),
        "rotor_inertia": arm.rotor_inertia(),
        "gear_ratio": arm.gear_ratio(),
        "warnings": warnings(arm),
        "torque_limit": arm.torque_limit(),
        "actuated": arm.actuated(),
        "reach": {"inner": w.inner, "outer": w.outer, "area": w.area()},
        // alpha in the user's unit (degrees with --deg).
        "dh": arm.dh_table().iter().map(|r| json!({"a": r.a, "alpha": if ctx.deg { r.alpha.to_degrees() } else { r.alpha }, "d": r.d, "theta": r.theta})).collect::<Vec<_>>(),
    }));
}

/// Text: the links, gravity, friction, rotors, limits and which joints are driven.
fn print_parameters(arm: &elbow::Arm) {
    println!("link   mass(kg)  length(m)  com(m)  inertia(kg m^2, about com)  (about the joint)");
    for (name, l) in [("1", arm.link1()), ("2", arm.link2())] {
        println!(
            "{name:<6} {:<9} {:<10} {:<7} {:<27} {}",
            sig(l.mass),
            sig(l.length),
            sig(l.com),
            sig(l.inertia_about_com()),
            sig(l.inertia_about_joint())
        );
    }
    println!("gravity {} m/s^2 along -y", sig(arm.gravity()));
    let f = arm.friction();
    println!("friction [{}, {}] N m s/rad", sig(f[0]), sig(f[1]));
    if arm.has_coulomb() {
        let c = arm.coulomb();
        println!(
            "coulomb [{}, {}] N m, c (2/pi) atan(qd / {} rad/s)",
            sig(c[0]),
            sig(c[1]),
            sig(arm.coulomb_speed())
        );
    }
    if arm.coulomb_time() > 0.0 {
        println!(
            "coulomb switch widened by coulomb_time {} s: atan(qd / ({} + {} |qdd|))",
            sig(arm.coulomb_time()),
            sig(arm.coulomb_speed()),
            sig(arm.coulomb_time())
        );
    }
    let (ir, n) = (arm.rotor_inertia(), arm.gear_ratio());
    if ir != [0.0, 0.0] {
        println!(
            "rotors: inertia [{}, {}] kg m^2, gear ratio [{}, {}]",
            sig(ir[0]),
            sig(ir[1]),
            sig(n[0]),
            sig(n[1])
        );
    }
    match arm.torque_limit() {
        Some(t) => println!("torque limits [{}, {}] N m", sig(t[0]), sig(t[1])),
        None => println!("torque limits none"),
    }
    let act = arm.actuated();
    let says = |a: bool| if a { "motor" } else { "passive" };
    let kind = match act {
        [false, true] => " (acrobot)",
        [true, false] => " (pendubot)",
        _ => "",
    };
    println!("joints: 1 {}, 2 {}{kind}", says(act[0]), says(act[1]));
}

/// Text: the reach, the workspace's area and the Denavit-Hartenberg table.
fn print_geometry(ctx: &Context) {
    let arm = &ctx.arm;
    let w = Workspace::of(arm);
    println!(
        "reach: {} m (outer), {} m (inner); workspace area {} m^2",
        sig(w.outer),
        sig(w.inner),
        sig(w.area())
    );
    println!("Denavit-Hartenberg (standard):");
    let unit = ctx.angle_unit();
    println!("joint  a(m)   {:<11} d(m)  theta", format!("alpha({unit})"));
    for (i, r) in arm.dh_table().iter().enumerate() {
        let alpha = if ctx.deg {
            r.alpha.to_degrees()
        } else {
            r.alpha
        };
        println!(
            "{:<6} {:<6} {:<11} {:<5} {}",
            i + 1,
            sig(r.a),
            sig(alpha),
            sig(r.d),
            r.theta
        );
    }
}

/// What `info` warns about without refusing: links that are dynamically valid (the arm's mass
/// matrix is positive definite) but not physically consistent (`I_c = J − m lc² < 0`).
fn warnings(arm: &elbow::Arm) -> Vec<String> {
    [("link1", arm.link1()), ("link2", arm.link2())]
        .into_iter()
        .filter(|(_, l)| !l.is_physically_consistent())
        .map(|(name, l)| {
            format!(
                "{name}: inertia about the centre of mass {} kg m^2 < 0 (joint inertia {} < m lc^2 = {}): \
                 dynamically valid, not physically consistent",
                sig(l.inertia_about_com()),
                sig(l.inertia_about_joint()),
                sig(l.mass * l.com * l.com)
            )
        })
        .collect()
}
