//! The standard figures of a run, built from its samples.

use crate::plot::{Chart, Overlay, Series};
use crate::theme::PALETTE;
use elbow::{Sample, Wall};

fn series(name: &str, color: usize, samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Series {
    Series {
        name: name.into(),
        points: samples.iter().map(|s| [s.t, f(s)]).collect(),
        color: PALETTE[color],
        dashed: false,
    }
}

fn time_chart(title: &str, y: &str, series: Vec<Series>) -> Chart {
    Chart {
        title: title.into(),
        x_label: "t (s)".into(),
        y_label: y.into(),
        series,
        overlays: vec![],
        equal_aspect: false,
    }
}

/// The figures `elbow simulate` writes, as `(file stem, chart)`. The contact force is
/// included only when there is a wall; `command` adds the commanded force as dashed lines.
pub fn run_figures(
    samples: &[Sample],
    wall: Option<&Wall>,
    command: Option<[f64; 2]>,
) -> Vec<(&'static str, Chart)> {
    let mut v = vec![
        (
            "joint_angles",
            time_chart(
                "Joint angles",
                "angle (rad)",
                vec![
                    series("q1", 0, samples, |s| s.state.q[0]),
                    series("q2 (relative)", 1, samples, |s| s.state.q[1]),
                ],
            ),
        ),
        (
            "joint_velocities",
            time_chart(
                "Joint velocities",
                "rate (rad/s)",
                vec![
                    series("q̇1", 0, samples, |s| s.state.qd[0]),
                    series("q̇2", 1, samples, |s| s.state.qd[1]),
                ],
            ),
        ),
        (
            "joint_torques",
            time_chart(
                "Joint torques (after saturation)",
                "torque (N·m)",
                vec![
                    series("τ1", 0, samples, |s| s.tau[0]),
                    series("τ2", 1, samples, |s| s.tau[1]),
                ],
            ),
        ),
        (
            "energy",
            time_chart(
                "Mechanical energy T + V",
                "energy (J)",
                vec![series("T + V", 2, samples, |s| s.energy)],
            ),
        ),
    ];
    let mut path = Chart {
        title: "Tip path".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series: vec![Series {
            name: "tip".into(),
            points: samples.iter().map(|s| s.tip).collect(),
            color: PALETTE[0],
            dashed: false,
        }],
        overlays: vec![],
        equal_aspect: true,
    };
    if let (Some(first), Some(last)) = (samples.first(), samples.last()) {
        path.overlays.push(Overlay::Marker {
            at: first.tip,
            label: "start".into(),
            color: PALETTE[2],
        });
        path.overlays.push(Overlay::Marker {
            at: last.tip,
            label: "end".into(),
            color: PALETTE[1],
        });
    }
    if let Some(w) = wall {
        let n = w.normal();
        path.overlays.push(Overlay::Line {
            point: w.point(),
            dir: [-n[1], n[0]],
            label: "wall".into(),
        });
    }
    v.insert(3, ("tip_path", path));
    if wall.is_some() {
        let mut s = vec![
            series("fx", 0, samples, |s| s.contact_force[0]),
            series("fy", 1, samples, |s| s.contact_force[1]),
        ];
        if let (Some(fd), Some(a), Some(b)) = (command, samples.first(), samples.last()) {
            for (i, name) in [(0, "fx command"), (1, "fy command")] {
                s.push(Series {
                    name: name.into(),
                    points: vec![[a.t, fd[i]], [b.t, fd[i]]],
                    color: PALETTE[i],
                    dashed: true,
                });
            }
        }
        v.push((
            "contact_force",
            time_chart("Contact force (tip on wall)", "force (N)", s),
        ));
    }
    v
}
