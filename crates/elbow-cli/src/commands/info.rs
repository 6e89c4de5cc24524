//! `elbow info`: the arm's parameters, reach, workspace and DH table.

use crate::context::{sig, Context};
use crate::error::CliResult;
use elbow::Workspace;
use serde_json::json;

pub fn run(ctx: &Context) -> CliResult<()> {
    let arm = &ctx.arm;
    let w = Workspace::of(arm);
    let dh = arm.dh_table();
    if ctx.json {
        let link = |l: &elbow::Link| json!({"mass": l.mass, "length": l.length, "com": l.com, "inertia": l.inertia});
        ctx.print_json(&json!({
            "link1": link(arm.link1()),
            "link2": link(arm.link2()),
            "gravity": arm.gravity(),
            "friction": arm.friction(),
            "torque_limit": arm.torque_limit(),
            "actuated": arm.actuated(),
            "reach": {"inner": w.inner, "outer": w.outer, "area": w.area()},
            // alpha in the user's unit (degrees with --deg).
            "dh": dh.iter().map(|r| json!({"a": r.a, "alpha": if ctx.deg { r.alpha.to_degrees() } else { r.alpha }, "d": r.d, "theta": r.theta})).collect::<Vec<_>>(),
        }));
        return Ok(());
    }
    println!("link   mass(kg)  length(m)  com(m)  inertia(kg m^2, about com)");
    for (name, l) in [("1", arm.link1()), ("2", arm.link2())] {
        println!(
            "{name:<6} {:<9} {:<10} {:<7} {}",
            sig(l.mass),
            sig(l.length),
            sig(l.com),
            sig(l.inertia)
        );
    }
    println!("gravity {} m/s^2 along -y", sig(arm.gravity()));
    let f = arm.friction();
    println!("friction [{}, {}] N m s/rad", sig(f[0]), sig(f[1]));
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
    println!(
        "reach: {} m (outer), {} m (inner); workspace area {} m^2",
        sig(w.outer),
        sig(w.inner),
        sig(w.area())
    );
    println!("Denavit-Hartenberg (standard):");
    let unit = ctx.angle_unit();
    println!("joint  a(m)   {:<11} d(m)  theta", format!("alpha({unit})"));
    for (i, r) in dh.iter().enumerate() {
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
    Ok(())
}
