//! The built-in arms: where each number comes from, and how another convention maps onto
//! elbow's (`q1` from +x, `q2` relative, x right and y up, gravity along −y).

use super::{Arm, Link};

/// A leaderboard arm of DFKI's RealAIGym (`double_pendulum`, BSD-3), in their convention:
/// joint inertias `I`, centres of mass `r`, torque limit of the driven joint.
struct Dfki {
    m: [f64; 2],
    l: [f64; 2],
    r: [f64; 2],
    i: [f64; 2],
    g: f64,
}

impl Dfki {
    /// DFKI measure `q1` from the downward vertical, elbow from +x: `q1_dfki = q1 + π/2`
    /// (hanging is `q1 = −π/2` here), `q2` and the torques are the same. Their gravity
    /// vector `G = −τ_g` enters as `M q̈ + C q̇ − G = τ`; with `sin(q1 + π/2) = cos q1` their
    /// `−G1 = g (m1 r1 + m2 l1) cos q1 + g m2 r2 cos(q1 + q2)` is elbow's `τ_g` with
    /// `lc = r`. Their `I1, I2` are about the joints: [`Link::about_joint`].
    fn arm(&self, actuated: [bool; 2]) -> Arm {
        let link = |k: usize| Link::about_joint(self.m[k], self.l[k], self.r[k], self.i[k]);
        let arm = Arm::preset(link(0), link(1), self.g);
        // The leaderboard limits the driven joint to 6 N·m; the passive joint's limit (the
        // same number) has no effect, as a passive joint gets no torque.
        match arm
            .with_actuated(actuated)
            .and_then(|a| a.with_torque_limits(Some([6.0, 6.0])))
        {
            Ok(arm) => arm,
            Err(e) => unreachable!("built-in preset is invalid: {e}"),
        }
    }
}

impl Arm {
    /// The built-in default: two uniform rods, 1 kg and 1 m each, `g = 9.81` m/s².
    pub fn uniform_default() -> Arm {
        Self::preset(
            Link::uniform_rod(1.0, 1.0),
            Link::uniform_rod(1.0, 1.0),
            9.81,
        )
    }

    /// The Spong acrobot as in Drake's `AcrobotParams`: `m = 1, 1` kg; `l = 1, 2` m;
    /// `lc = 0.5, 1` m; `I = 0.083, 0.33` kg·m² about the centres of mass; `g = 9.81` m/s².
    pub fn spong_acrobot() -> Arm {
        Self::preset(
            Link::about_com(1.0, 1.0, 0.5, 0.083),
            Link::about_com(1.0, 2.0, 1.0, 0.33),
            9.81,
        )
    }

    /// The links of Gymnasium's `Acrobot-v1`: `m = 1`, `l = 1`, `lc = 0.5`, `I = 1` kg·m²
    /// for both links, `g = 9.8` m/s².
    ///
    /// Gymnasium measures `θ1` from the downward vertical; here `q1` is from +x, so its
    /// hanging rest pose `θ = (0, 0)` is `q = (−π/2, 0)`.
    pub fn gymnasium_acrobot() -> Arm {
        let link = Link::about_com(1.0, 1.0, 0.5, 1.0);
        Self::preset(link, link, 9.8)
    }

    /// The acrobot of DFKI's RealAIGym leaderboard (v1): design C.0, model 3.0
    /// (`acrobot_model_parameters.yml`), as the leaderboard simulates it: the elbow driven
    /// with a 6 N·m limit, the shoulder passive, no friction, Coulomb friction or rotor.
    ///
    /// `m = 0.6417, 0.5639` kg, `l = 0.2, 0.3` m, `lc = 0.2, 0.3213` m (past the tip),
    /// joint inertias `J = 0.02671, 0.05388` kg·m² (link 2's implies `I_c < 0`: dynamically
    /// valid, not physically consistent), `g = 9.81` m/s². Hanging at rest is
    /// `q = (−π/2, 0)`, upright `(π/2, 0)` (DFKI's `(0, 0)` and `(π, 0)`).
    pub fn dfki_acrobot() -> Arm {
        Dfki {
            m: [0.6416937799349799, 0.563935954099688],
            l: [0.2, 0.3],
            r: [0.2, 0.3212669909674605],
            i: [0.02671076499939512, 0.053878129629650884],
            g: 9.81,
        }
        .arm([false, true])
    }

    /// The pendubot of DFKI's RealAIGym leaderboard (v1): design A.0, model 2.0
    /// (`pendubot_model_parameters.yml`), as the leaderboard simulates it: the shoulder
    /// driven with a 6 N·m limit, the elbow passive, no friction, Coulomb friction or rotor.
    ///
    /// `m = 0.5594, 0.6043` kg, `l = 0.3, 0.2` m, `lc = 0.3, 0.1838` m, joint inertias
    /// `J = 0.05347, 0.02392` kg·m², `g = 9.81` m/s²; `q1 = q1_dfki − π/2` as for
    /// [`Arm::dfki_acrobot`].
    pub fn dfki_pendubot() -> Arm {
        Dfki {
            m: [0.5593806151425046, 0.6043459469186889],
            l: [0.3, 0.2],
            r: [0.3, 0.18377686083653508],
            i: [0.053470810264216295, 0.02392374528789766],
            g: 9.81,
        }
        .arm([true, false])
    }

    /// Look a preset up by name: `"default"`, `"spong"` (also `"drake"`), `"gymnasium"`,
    /// `"dfki-acrobot"`, `"dfki-pendubot"`.
    pub fn preset_named(name: &str) -> Option<Arm> {
        match name {
            "default" => Some(Self::uniform_default()),
            "spong" | "drake" => Some(Self::spong_acrobot()),
            "gymnasium" | "acrobot-v1" => Some(Self::gymnasium_acrobot()),
            "dfki-acrobot" => Some(Self::dfki_acrobot()),
            "dfki-pendubot" => Some(Self::dfki_pendubot()),
            _ => None,
        }
    }

    /// The names [`Arm::preset_named`] accepts.
    pub const PRESET_NAMES: [&'static str; 5] = [
        "default",
        "spong",
        "gymnasium",
        "dfki-acrobot",
        "dfki-pendubot",
    ];

    // Presets are constants known to be valid; a failure here is a bug in this file.
    fn preset(l1: Link, l2: Link, g: f64) -> Arm {
        match Arm::new(l1, l2, g) {
            Ok(arm) => arm,
            Err(e) => unreachable!("built-in preset is invalid: {e}"),
        }
    }
}
