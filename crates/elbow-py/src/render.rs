//! Frames of the Gymnasium environments (`render_mode="rgb_array"`), drawn by `elbow-draw`.
//!
//! One call draws the frames of `N` arms, in parallel above a few frames and with the GIL
//! released, into one `(N, H, W, 3)` uint8 array (RGB, row 0 at the top). The view is square
//! and centred on the base: `radius` metres from the base to the nearer image edge, x to the
//! right and y up, so a point `(x, y)` (m) lands on pixel column `W/2 + s·x`, row `H/2 − s·y`
//! with `s = min(W, H) / (2·radius)` px/m ([`elbow_draw::arm_view::View::fit`], no padding).
//! The links are drawn by [`elbow_draw::arm_view::draw_arm`] (a passive joint as a dashed ring),
//! with optional extras: a target marker per arm, a wall, a horizontal goal line.

use crate::value_error;
use crate::vectorized::{busy, try_zeroed};
use elbow::{Arm, Link, Wall};
use elbow_draw::arm_view::{draw_arm, draw_wall, View};
use elbow_draw::canvas::{Canvas, Raster, Stroke};
use elbow_draw::theme;
use numpy::ndarray::Array4;
use numpy::{IntoPyArray, PyArray2, PyArray4, PyArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;

/// Largest width or height of a frame (px).
const MAX_SIDE: u32 = 4096;

/// What every frame of one call shares.
struct Scene {
    arm: Arm,
    view: View,
    wall: Option<(Wall, f64)>,
    goal_y: Option<f64>,
    radius: f64,
}

impl Scene {
    /// Draw arm `q` (and its `target`) into `rgb` (`H·W·3` bytes).
    fn frame(&self, w: u32, h: u32, q: [f64; 2], target: Option<[f64; 2]>, rgb: &mut [u8]) {
        let Some(mut c) = Raster::new(w, h) else {
            return; // sizes were checked; a blank frame rather than a panic
        };
        if let Some(y) = self.goal_y {
            let r = self.radius * 2.0;
            c.line(
                self.view.px([-r, y]),
                self.view.px([r, y]),
                Stroke::solid(theme::INK, 1.0),
            );
        }
        if let Some((wall, half)) = &self.wall {
            draw_wall(&mut c, &self.view, wall, *half);
        }
        if let Some(t) = target.filter(|t| t.iter().all(|x| x.is_finite())) {
            let p = self.view.px(t);
            let (r, s) = (7.0, Stroke::solid(theme::PALETTE[2], 2.0));
            c.circle(p, r, None, Some(s));
            c.line([p[0] - r, p[1]], [p[0] + r, p[1]], s);
            c.line([p[0], p[1] - r], [p[0], p[1] + r], s);
        }
        if q.iter().all(|x| x.is_finite()) {
            draw_arm(&mut c, &self.view, &self.arm, q, 255);
        }
        for (px, out) in c.rgba().chunks_exact(4).zip(rgb.chunks_exact_mut(3)) {
            out.copy_from_slice(&px[..3]);
        }
    }
}

impl Scene {
    /// The shared settings of a call, checked (ValueError with the rule broken).
    fn new(
        lengths: [f64; 2],
        actuated: [bool; 2],
        (w, h): (u32, u32),
        radius: f64,
        wall: Option<([f64; 2], [f64; 2])>,
        wall_half_length: f64,
        goal_y: Option<f64>,
    ) -> PyResult<Scene> {
        if !(1..=MAX_SIDE).contains(&w) || !(1..=MAX_SIDE).contains(&h) {
            return Err(value_error(format!(
                "render size must be 1..={MAX_SIDE} px on each side, got {w}×{h}"
            )));
        }
        if !(radius.is_finite() && radius > 0.0) {
            return Err(value_error(format!(
                "render radius must be finite and > 0 (m), got {radius}"
            )));
        }
        let rod = |l: f64| Link::uniform_rod(1.0, l);
        let arm = Arm::new(rod(lengths[0]), rod(lengths[1]), 9.81)
            .and_then(|a| a.with_actuated(actuated))
            .map_err(value_error)?;
        let wall = match wall {
            None => None,
            Some((p, n)) => {
                if !(wall_half_length.is_finite() && wall_half_length > 0.0) {
                    return Err(value_error(format!(
                        "wall_half_length must be finite and > 0 (m), got {wall_half_length}"
                    )));
                }
                let wl = Wall::new(p, n, 1.0, 0.0, 0.0).map_err(value_error)?;
                Some((wl, wall_half_length))
            }
        };
        if goal_y.is_some_and(|y| !y.is_finite()) {
            return Err(value_error("goal_y must be finite (m)"));
        }
        Ok(Scene {
            arm,
            view: View::fit(w as f64, h as f64, radius, 0.0),
            wall,
            goal_y,
            radius,
        })
    }
}

/// Draw `N` poses of a two-link arm: an `(N, H, W, 3)` uint8 RGB array.
///
/// `lengths` `(l1, l2)` (m) and `actuated` `(joint 1, joint 2)` describe the arm; `q` is
/// `(N, 2)` joint angles (rad; `q1` from +x, `q2` relative to link 1); `size` is `(W, H)` px;
/// `radius` (m) the half-width of the view about the base. Optional: `targets` `(N, 2)` (m), a
/// marker per frame; `wall` `((x, y), (nx, ny))`, a wall through the point with that outward
/// normal, drawn `wall_half_length` m to each side; `goal_y` (m), a horizontal line. A frame
/// whose pose (or target) is not finite (a diverged env) shows no arm (no marker).
/// Raises ValueError for bad sizes, shapes or settings.
#[pyfunction]
#[pyo3(signature = (lengths, actuated, q, size, radius, targets=None, wall=None, wall_half_length=1.0, goal_y=None))]
#[allow(clippy::too_many_arguments)]
fn render_arms<'py>(
    py: Python<'py>,
    lengths: [f64; 2],
    actuated: [bool; 2],
    q: &Bound<'py, PyArray2<f64>>,
    size: (u32, u32),
    radius: f64,
    targets: Option<&Bound<'py, PyArray2<f64>>>,
    wall: Option<([f64; 2], [f64; 2])>,
    wall_half_length: f64,
    goal_y: Option<f64>,
) -> PyResult<Bound<'py, PyArray4<u8>>> {
    let (w, h) = size;
    let scene = Scene::new(
        lengths,
        actuated,
        size,
        radius,
        wall,
        wall_half_length,
        goal_y,
    )?;
    let q = q.try_readonly().map_err(|_| busy("q"))?;
    let targets = match targets {
        Some(t) => Some(t.try_readonly().map_err(|_| busy("targets"))?),
        None => None,
    };
    let q = q.as_array();
    let n = q.nrows();
    if q.ncols() != 2 {
        return Err(value_error(format!(
            "q must have shape (N, 2), got (N, {})",
            q.ncols()
        )));
    }
    let qs: Vec<[f64; 2]> = q.rows().into_iter().map(|r| [r[0], r[1]]).collect();
    let tg: Option<Vec<[f64; 2]>> = match &targets {
        None => None,
        Some(t) => {
            let t = t.as_array();
            if t.shape() != [n, 2] {
                return Err(value_error(format!(
                    "targets must have shape ({n}, 2), got {:?}",
                    t.shape()
                )));
            }
            Some(t.rows().into_iter().map(|r| [r[0], r[1]]).collect())
        }
    };
    let frame_len = (w as usize) * (h as usize) * 3;
    let count = n
        .checked_mul(frame_len)
        .ok_or_else(|| value_error(format!("{n} frames of {w}×{h} px are too many")))?;
    let mut buf = try_zeroed::<u8>(count, &format!("{n} frames of {w}×{h} px"))?;
    py.detach(|| {
        let one = |(i, out): (usize, &mut [u8])| {
            scene.frame(w, h, qs[i], tg.as_ref().map(|t| t[i]), out);
        };
        if n > 1 {
            crate::parallel::install(|| buf.par_chunks_mut(frame_len).enumerate().for_each(one));
        } else {
            buf.chunks_mut(frame_len).enumerate().for_each(one);
        }
    });
    let arr = Array4::from_shape_vec((n, h as usize, w as usize, 3), buf)
        .map_err(|e| value_error(format!("render: {e}")))?;
    Ok(arr.into_pyarray(py))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(render_arms, m)?)?;
    Ok(())
}
