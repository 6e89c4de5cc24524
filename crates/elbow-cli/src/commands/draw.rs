//! `elbow draw fbd|pose|workspace|ik|ik-triangle|strobe`: figures of a pose (and the strobe
//! figure of a scenario's run), as SVG or PNG by the `--out` extension.

use crate::context::{angle, finite, finite_result, typed, Context, Joints};
use crate::error::{CliError, CliResult};
use elbow_draw::{arm_view, fbd, render, Format};
use serde_json::json;
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand)]
pub enum What {
    /// Free-body diagrams of both links in a static pose with a tip force.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow draw fbd 0.3 0.5 --force 20 0 --out fbd.svg\n  elbow draw fbd 30 60 --deg --force 0 -10 --out fbd.png\n  elbow draw fbd 0.3 0.5 --force 20 0 --json"
    )]
    Fbd {
        #[command(flatten)]
        q: Joints,
        /// Force the tip exerts on its surroundings (N).
        #[arg(long, num_args = 2, value_names = ["FX", "FY"], value_parser = finite, default_values_t = [0.0, 0.0])]
        force: Vec<f64>,
        /// Output file, .svg or .png.
        #[arg(long, default_value = "fbd.svg")]
        out: PathBuf,
    },
    /// The arm in one pose, with its joint angles marked.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow draw pose 0.3 0.5 --out pose.svg\n  elbow draw pose 30 -45 --deg --title \"Elbow up\" --out pose.png"
    )]
    Pose {
        #[command(flatten)]
        q: Joints,
        /// The figure's title.
        #[arg(long, default_value = "Pose")]
        title: String,
        /// Output file, .svg or .png.
        #[arg(long, default_value = "pose.svg")]
        out: PathBuf,
    },
    /// The reachable annulus with a manipulability heat map.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow draw workspace --out workspace.svg\n  elbow draw workspace --pose 0.3 0.5 --arm spong --out workspace.png"
    )]
    Workspace {
        /// Draw the arm in this pose on the map (rad, or degrees with --deg).
        #[arg(long, num_args = 2, value_names = ["Q1", "Q2"], value_parser = angle)]
        pose: Option<Vec<f64>>,
        /// Output file, .svg or .png.
        #[arg(long, default_value = "workspace.svg")]
        out: PathBuf,
    },
    /// Both elbow branches reaching a target.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow draw ik 1.2 0.5 --out ik.svg\n  elbow draw ik 0.8 -0.3 --arm spong --out ik.png --json"
    )]
    Ik {
        /// Target x (m).
        #[arg(value_parser = finite, allow_hyphen_values = true)]
        x: f64,
        /// Target y (m).
        #[arg(value_parser = finite, allow_hyphen_values = true)]
        y: f64,
        /// Output file, .svg or .png.
        #[arg(long, default_value = "ik.svg")]
        out: PathBuf,
    },
    /// The IK triangle base-elbow-tip of one branch, with beta, gamma and the elbow's interior
    /// angle pi - |q2|.
    #[command(allow_negative_numbers = true)]
    #[command(
        after_help = "Examples:\n  elbow draw ik-triangle 1.2 0.5 --out ik-triangle.svg\n  elbow draw ik-triangle 1.2 0.5 --branch up --out up.png"
    )]
    IkTriangle {
        /// Target x (m).
        #[arg(value_parser = finite, allow_hyphen_values = true)]
        x: f64,
        /// Target y (m).
        #[arg(value_parser = finite, allow_hyphen_values = true)]
        y: f64,
        /// Which elbow branch: up (q2 < 0) or down (q2 > 0).
        #[arg(long, value_enum, default_value = "down")]
        branch: TriangleBranch,
        /// Output file, .svg or .png.
        #[arg(long, default_value = "ik-triangle.svg")]
        out: PathBuf,
    },
    /// The strobe figure of a scenario's run: the arm at 30 evenly spaced instants over one
    /// picture, older poses fainter, on the tip's path (as `simulate` writes to
    /// plots/strobe.*), without writing the run's other files.
    #[command(
        after_help = "Examples:\n  elbow draw strobe scenarios/acrobot-swingup.toml --out strobe.png\n  elbow draw strobe scenarios/pendubot-swingup.toml --json"
    )]
    Strobe {
        /// Scenario file (TOML), as `elbow simulate` takes.
        scenario: PathBuf,
        /// Output file, .svg or .png.
        #[arg(long, default_value = "strobe.svg")]
        out: PathBuf,
    },
}

/// The branch of `draw ik-triangle`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum TriangleBranch {
    Up,
    Down,
}

fn format_of(p: &Path) -> CliResult<Format> {
    Format::from_path(p).ok_or_else(|| {
        CliError::input(format!(
            "--out {}: use a .svg or .png file name",
            p.display()
        ))
    })
}

fn write(ctx: &Context, out: &Path, bytes: &[u8], extra: serde_json::Value) -> CliResult<()> {
    let _lock = elbow_scenario::output::Lock::for_file(out)?;
    write_held(ctx, out, bytes, extra)
}

/// [`write`] for a caller that already holds `out`'s lock (taken before a long computation,
/// so that a second run into the same file is refused at once, not overwritten at the end).
fn write_held(ctx: &Context, out: &Path, bytes: &[u8], extra: serde_json::Value) -> CliResult<()> {
    elbow_scenario::output::write_file(out, bytes)?;
    if ctx.json {
        let mut v = json!({ "out": out.display().to_string() });
        if let (Some(o), Some(e)) = (v.as_object_mut(), extra.as_object()) {
            o.extend(e.clone());
        }
        ctx.print_json(&v);
    } else {
        println!("wrote {}", out.display());
    }
    Ok(())
}

pub fn run(ctx: &Context, what: &What) -> CliResult<()> {
    // Labels in the units asked for.
    let style = elbow_draw::AngleStyle {
        degrees: ctx.deg,
        absolute: ctx.absolute,
    };
    match what {
        What::Fbd { q, force, out } => draw_fbd(ctx, style, q, force, out),
        What::Pose { q, title, out } => draw_pose(ctx, style, q, title, out),
        What::Workspace { pose, out } => draw_workspace(ctx, pose.as_deref(), out),
        What::IkTriangle { x, y, branch, out } => draw_ik_triangle(ctx, [*x, *y], *branch, out),
        What::Ik { x, y, out } => draw_ik(ctx, style, [*x, *y], out),
        What::Strobe { scenario, out } => strobe(ctx, scenario, out),
    }
}

/// `draw fbd`: the free-body diagrams of both links at `q` under a tip force.
fn draw_fbd(
    ctx: &Context,
    style: elbow_draw::AngleStyle,
    q: &Joints,
    force: &[f64],
    out: &Path,
) -> CliResult<()> {
    let arm = &ctx.arm;

    let fmt = format_of(out)?;
    let typed_q = typed(&q.get());
    let q = ctx.q_in(q.get());
    let f = [force[0], force[1]];
    let p = elbow::forward_kinematics(arm, q);
    let tau = elbow::statics::joint_torques(arm, q, f, true)?;
    let what = format!("draw fbd {typed_q} --force {}", typed(force));
    finite_result(&what, &[p.tip[0], p.tip[1], tau[0], tau[1]])?;
    drawable(&what, q)?;
    let bodies = fbd::free_bodies(arm, q, f)?;
    let bytes = render(fmt, 1100, 640, &|c| {
        fbd::fbd_labels(c, arm, q, f, &bodies, style);
    })
    .map_err(draw_err)?;
    write(
        ctx,
        out,
        &bytes,
        json!({ "tau": tau, "q": ctx.q_out(q), "force": f, "tip": p.tip }),
    )
}

/// `draw pose`: the arm at `q`, with its angles.
fn draw_pose(
    ctx: &Context,
    style: elbow_draw::AngleStyle,
    q: &Joints,
    title: &str,
    out: &Path,
) -> CliResult<()> {
    let arm = &ctx.arm;

    let fmt = format_of(out)?;
    let typed_q = typed(&q.get());
    let q = ctx.q_in(q.get());
    let p = elbow::forward_kinematics(arm, q);
    finite_result(
        &format!("draw pose {typed_q}"),
        &[p.elbow[0], p.elbow[1], p.tip[0], p.tip[1]],
    )?;
    drawable(&format!("draw pose {typed_q}"), q)?;
    let bytes = render(fmt, 640, 640, &|c| {
        arm_view::pose_labels(c, arm, q, title, style);
    })
    .map_err(draw_err)?;
    write(
        ctx,
        out,
        &bytes,
        json!({ "q": ctx.q_out(q), "elbow": p.elbow, "tip": p.tip }),
    )
}

/// `draw workspace`: the reachable annulus, optionally with a pose.
fn draw_workspace(ctx: &Context, pose: Option<&[f64]>, out: &Path) -> CliResult<()> {
    let arm = &ctx.arm;

    let fmt = format_of(out)?;
    let q = pose.map(|p| ctx.q_in([p[0], p[1]]));
    let bytes =
        render(fmt, 720, 660, &|c| arm_view::draw_workspace(c, arm, q)).map_err(draw_err)?;
    let w = elbow::Workspace::of(arm);
    write(
        ctx,
        out,
        &bytes,
        json!({ "reach": {"inner": w.inner, "outer": w.outer, "area": w.area()} }),
    )
}

/// `draw ik-triangle`: the law-of-cosines triangle of one IK branch.
fn draw_ik_triangle(
    ctx: &Context,
    [x, y]: [f64; 2],
    branch: TriangleBranch,
    out: &Path,
) -> CliResult<()> {
    let arm = &ctx.arm;

    let fmt = format_of(out)?;
    let b = match branch {
        TriangleBranch::Up => elbow::ElbowBranch::Up,
        TriangleBranch::Down => elbow::ElbowBranch::Down,
    };
    let q = elbow::ik(arm, [x, y], b)?;
    let bytes = render(fmt, 640, 640, &|c| {
        arm_view::draw_ik_triangle(c, arm, [x, y], q)
    })
    .map_err(draw_err)?;
    write(ctx, out, &bytes, json!({ "q": ctx.q_out(q) }))
}

/// `draw ik`: every IK solution for a tip target.
fn draw_ik(
    ctx: &Context,
    style: elbow_draw::AngleStyle,
    [x, y]: [f64; 2],
    out: &Path,
) -> CliResult<()> {
    let arm = &ctx.arm;

    let fmt = format_of(out)?;
    let sols = elbow::ik_all(arm, [x, y])?;
    let named: Vec<(String, [f64; 2])> = sols
        .as_slice()
        .iter()
        .map(|s| (s.branch.name().to_string(), s.q))
        .collect();
    let bytes = render(fmt, 640, 640, &|c| {
        arm_view::ik_labels(c, arm, [x, y], &named, style);
    })
    .map_err(draw_err)?;
    let solutions: Vec<_> = named
        .iter()
        .map(|(b, q)| json!({"branch": b, "q": ctx.q_out(*q)}))
        .collect();
    write(ctx, out, &bytes, json!({ "solutions": solutions }))
}

/// `draw strobe`: run the scenario (writing nothing else), draw what it computed, and fail
/// as `simulate` does when the run did not complete (the figure shows it up to then).
fn strobe(ctx: &Context, scenario: &Path, out: &Path) -> CliResult<()> {
    use elbow::sim::RunOptions;
    let fmt = format_of(out)?;
    // Held from before the run to the write: a second `draw strobe` into the same file is
    // refused at once instead of both running and the last one winning.
    let _lock = elbow_scenario::output::Lock::for_file(out)?;
    let (label, mut sc) = super::simulate::load(ctx, Some(scenario))?;
    let mut sim = super::simulate::start(&label, &mut sc)?;
    let mut kept = super::simulate::Thinned::new();
    let run = sim.run(
        &mut kept,
        RunOptions {
            progress: None,
            stop: Some(crate::signals::stop_flag()),
        },
    );
    drop(sim);
    let samples = kept.into_samples();
    elbow_draw::check_samples(&samples).map_err(draw_err)?;
    let bytes = render(
        fmt,
        elbow_draw::strobe::SIZE.0,
        elbow_draw::strobe::SIZE.1,
        &|c| {
            elbow_draw::strobe::draw_strobe(c, &sc.arm, sc.wall.as_ref(), &samples);
        },
    )
    .map_err(draw_err)?;
    let times = elbow_draw::strobe::pose_times(&samples);
    write_held(
        ctx,
        out,
        &bytes,
        json!({ "scenario": sc.name, "poses": times.len(), "times": times }),
    )?;
    let Some(kind) = elbow_scenario::report::outcome_kind(&run.outcome) else {
        return Ok(());
    };
    Err(CliError::new(
        kind,
        format!(
            "{label}: {}; the figure shows the run up to then",
            elbow_scenario::report::outcome_text(&run.outcome)
        ),
    ))
}

/// The angle arcs of a picture are sampled between `0`, `q1` and `q1 + q2`: angles so
/// large that those differences overflow (|q| near 1e308) cannot be drawn.
fn drawable(what: &str, q: elbow::Vec2) -> CliResult<()> {
    let arcs = [q[0], q[1], q[0] + q[1]].map(|a| a * 64.0);
    if arcs.iter().all(|a| a.is_finite()) {
        Ok(())
    } else {
        Err(CliError::input(format!(
            "{what}: the angles are too large to draw their arcs; give angles of a sane size (the pose repeats every 2 pi)"
        )))
    }
}

fn draw_err(e: elbow_draw::DrawError) -> CliError {
    CliError::input(format!("cannot draw: {e}"))
}
