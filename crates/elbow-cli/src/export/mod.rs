//! Model exporters, one file per format, behind one trait.
//!
//! Both formats put the arm's plane in the world x–z plane with the joint axes along −y, so
//! that a positive `q` turns +x towards +z and the loaders' default gravity (−z) is the
//! arm's −y. Link frames sit at the joints with x along the link; centres of mass at
//! `(lc, 0, 0)`. Inertia about the joint axis is the arm's `I`; the two other principal
//! moments, which a planar motion never excites, are set to keep the tensor physical.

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
/// below any tolerance used against it.
pub fn principal_moments(inertia: f64) -> (f64, f64, f64) {
    let i = inertia.max(1e-12);
    (i * 1e-6, i, i)
}
