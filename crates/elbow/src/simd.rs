//! The one place that asks the CPU which vector instructions it has.
//!
//! The struct-of-arrays loops ([`crate::batch`]) are written once, as plain `f64` loops the
//! compiler vectorises, and compiled several times with `#[target_feature]`: for the build
//! target's baseline (SSE2 on x86-64: 2 lanes of `f64`), for AVX2 (4 lanes) and, where it
//! pays, for AVX-512 (8 lanes). A caller states the widest set it allows ([`Simd`]);
//! [`Level::detect`] turns that into the set to run, with runtime feature detection, and
//! every `unsafe` call of a feature-gated build is justified by that answer alone.
//!
//! No build enables FMA, so every level gives the baseline's results bit for bit where the
//! loops are elementwise (the tests compare them).

/// Which vector instructions a batch loop may use (a cap; the CPU may have fewer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// The widest the CPU has, found at run time (AVX-512 or AVX2 on x86-64 today).
    Best,
    /// AVX2 at most (to test that build on an AVX-512 machine).
    Avx2,
    /// Only what the build target guarantees (SSE2 on x86-64): the baseline, and what the
    /// tests compare the dispatched code with.
    Portable,
}

/// The instruction set a loop runs with: the cap of a [`Simd`] met by the CPU's features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The build target's baseline.
    Baseline,
    /// AVX2 (x86-64 only): the CPU has it.
    Avx2,
    /// AVX-512 F, DQ and VL (x86-64 only): the CPU has them.
    Avx512,
}

impl Level {
    /// The widest level allowed by `cap` that this CPU supports (detected at run time; the
    /// standard library caches the answer, so this costs a few loads).
    #[inline]
    pub fn detect(cap: Simd) -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            let avx512 = || {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512dq")
                    && std::is_x86_feature_detected!("avx512vl")
            };
            let avx2 = || std::is_x86_feature_detected!("avx2");
            match cap {
                Simd::Best if avx512() => return Level::Avx512,
                Simd::Best | Simd::Avx2 if avx2() => return Level::Avx2,
                _ => {}
            }
        }
        let _ = cap;
        Level::Baseline
    }

    /// [`Level::detect`] capped at AVX2, for loops that have no AVX-512 build (there it did
    /// not pay: the loop is bound by its divisions, not by its width).
    #[inline]
    pub fn detect_up_to_avx2(cap: Simd) -> Level {
        Level::detect(cap).min(Level::Avx2)
    }
}
