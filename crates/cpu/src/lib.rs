//! `cpu`: the one place that says which CPU features the hot loops' second copies are
//! compiled for, and that checks them at run time. The simulator (`World::step`,
//! `World::observe_into`) and the network (`Network::forward`) each keep a generic copy
//! and, on x86-64, a copy compiled for x86-64-v3 (AVX2, FMA, BMI1, BMI2, LZCNT, POPCNT),
//! chosen at run time when [`has_v3`] holds. The shipped build stays generic.
//!
//! The feature list is written once, in `with_v3_features!`; [`v3_copy!`] (the attribute
//! of a copy) and [`has_v3`] (the check) are both generated from it, so they cannot
//! disagree.
//!
//! # The inline rule (the compiler does not check it)
//! A function compiled with `#[target_feature]` gets the features only for its own body
//! and for what is inlined *into* it. Every function reached from a copy's body that is
//! not inlined runs the generic code, silently, with the same results and less speed. So
//! everything a copy reaches on its hot path must be `#[inline(always)]` (or a generic
//! function the compiler reliably inlines). Two ways to break the rule, both invisible to
//! the tests and visible only in `bench/instructions.sh`: a new helper without
//! `#[inline(always)]`, and a helper made `#[inline(never)]` or `#[cold]` on the hot path.
//!
//! The copies change no result: Rust never fuses a multiply and an add by itself, libm is
//! called either way, and every other operation is the same IEEE operation in another
//! encoding (VEX, three operands) or with wider vectors. Each crate tests its copy against
//! the generic code; those tests refuse to run (fail, saying why) on a CPU without the
//! features, rather than compare the generic code with itself ([`require_v3`]).
//!
//! This crate never does IO and holds no state of its own (the standard library caches
//! the CPU's answer).

/// Hands the x86-64-v3 feature list — the one place it is written — to the macro `$then`
/// of this crate, followed by `$rest`.
#[doc(hidden)]
#[macro_export]
macro_rules! with_v3_features {
    ($then:ident $($rest:tt)*) => {
        $crate::$then! { ["avx2", "fma", "bmi1", "bmi2", "lzcnt", "popcnt"] $($rest)* }
    };
}

/// Defines `unsafe fn` items compiled for x86-64-v3 (on x86-64 only): the copy's entry,
/// which a dispatcher calls when [`has_v3`] holds.
///
/// ```
/// cpu::v3_copy! {
///     /// Sums, compiled for x86-64-v3.
///     ///
///     /// # Safety
///     /// The CPU must have the features (`cpu::has_v3`).
///     unsafe fn sum_v3(v: &[f64]) -> f64 {
///         sum_any(v)
///     }
/// }
///
/// // Reached from the copy: `#[inline(always)]`, or it runs generic code (module docs).
/// #[inline(always)]
/// fn sum_any(v: &[f64]) -> f64 {
///     v.iter().sum()
/// }
///
/// fn sum(v: &[f64]) -> f64 {
///     #[cfg(target_arch = "x86_64")]
///     if cpu::has_v3() {
///         // SAFETY: the CPU has the features.
///         return unsafe { sum_v3(v) };
///     }
///     sum_any(v)
/// }
/// assert_eq!(sum(&[1.0, 2.0]), 3.0);
/// ```
#[macro_export]
macro_rules! v3_copy {
    ($($item:tt)*) => {
        $crate::with_v3_features! { __v3_copy $($item)* }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __v3_copy {
    ([$($feature:tt),*] $(#[$attr:meta])* $vis:vis unsafe fn $($rest:tt)*) => {
        $(#[$attr])*
        #[cfg(target_arch = "x86_64")]
        $(#[target_feature(enable = $feature)])*
        $vis unsafe fn $($rest)*
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __detect {
    ([$($feature:tt),*]) => {
        true $(&& ::std::arch::is_x86_feature_detected!($feature))*
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __list {
    ([$($feature:tt),*]) => {
        &[$($feature),*]
    };
}

/// The features of the x86-64-v3 copies, as `#[target_feature]` spells them.
pub const V3_FEATURES: &[&str] = with_v3_features!(__list);

/// Whether this CPU has every feature of the x86-64-v3 copies (false off x86-64), so a
/// function defined with [`v3_copy!`] may be called.
#[inline]
pub fn has_v3() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        with_v3_features!(__detect)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// For the tests that compare a v3 copy with the generic code: panics, saying so, on a
/// CPU without the features (such a test would compare the generic code with itself and
/// pass without testing anything).
#[track_caller]
pub fn require_v3(what: &str) {
    assert!(
        has_v3(),
        "{what} compares the x86-64-v3 copy with the generic code, but this CPU lacks some \
         of {V3_FEATURES:?}: it would compare the generic code with itself. Run it on an \
         x86-64-v3 CPU (Intel Haswell, AMD Excavator or later)."
    );
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_check_covers_exactly_the_features_of_the_copies() {
        assert_eq!(
            super::V3_FEATURES,
            ["avx2", "fma", "bmi1", "bmi2", "lzcnt", "popcnt"]
        );
        #[cfg(target_arch = "x86_64")]
        {
            let each = super::V3_FEATURES.iter().all(|f| match *f {
                "avx2" => std::arch::is_x86_feature_detected!("avx2"),
                "fma" => std::arch::is_x86_feature_detected!("fma"),
                "bmi1" => std::arch::is_x86_feature_detected!("bmi1"),
                "bmi2" => std::arch::is_x86_feature_detected!("bmi2"),
                "lzcnt" => std::arch::is_x86_feature_detected!("lzcnt"),
                "popcnt" => std::arch::is_x86_feature_detected!("popcnt"),
                _ => panic!("unknown feature {f}"),
            });
            assert_eq!(super::has_v3(), each);
        }
    }

    #[test]
    #[should_panic(expected = "compares the x86-64-v3 copy")]
    #[cfg(not(target_arch = "x86_64"))]
    fn requiring_v3_off_x86_64_refuses() {
        super::require_v3("this test");
    }
}
