//! One look for every figure: colours, sizes, fonts.

use crate::canvas::Color;

/// Figure background.
pub const BACKGROUND: Color = Color::rgb(255, 255, 255);
/// Axis lines and text.
pub const INK: Color = Color::rgb(40, 40, 40);
/// Secondary text.
pub const MUTED: Color = Color::rgb(110, 110, 110);
/// Grid lines.
pub const GRID: Color = Color::rgb(225, 225, 225);
/// Series colours in order (Okabe–Ito, readable by colour-blind readers).
pub const PALETTE: [Color; 6] = [
    Color::rgb(0, 114, 178),
    Color::rgb(213, 94, 0),
    Color::rgb(0, 158, 115),
    Color::rgb(204, 121, 167),
    Color::rgb(230, 159, 0),
    Color::rgb(86, 180, 233),
];
/// Link 1, link 2.
pub const LINKS: [Color; 2] = [Color::rgb(0, 114, 178), Color::rgb(213, 94, 0)];
/// Forces.
pub const FORCE: Color = Color::rgb(200, 30, 30);
/// Weights.
pub const WEIGHT: Color = Color::rgb(0, 130, 90);
/// Torques.
pub const TORQUE: Color = Color::rgb(120, 60, 170);
/// The wall.
pub const WALL: Color = Color::rgb(120, 120, 120);
/// Title size (px).
pub const TITLE: f64 = 18.0;
/// Label size (px).
pub const LABEL: f64 = 14.0;
/// Tick label size (px).
pub const TICK: f64 = 12.0;
/// Plot line width (px).
pub const LINE: f64 = 2.0;
