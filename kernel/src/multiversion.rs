//! Run-time selection of instruction sets for plain loops.
//!
//! [`multiversion!`] defines a function that runs an `#[inline(always)]` implementation
//! compiled three times: for AVX-512F, for AVX2 + FMA, and for the build's baseline
//! target. On x86-64 with `std` the CPU's features pick one at run time; elsewhere (no_std,
//! wasm, other architectures) the baseline copy runs. The compiler vectorises the same
//! source for each width. Rust never contracts `a·b + c` into a fused multiply-add on its
//! own and keeps the order of floating-point reductions, so every copy computes the same
//! bits: the choice changes the speed, not the result.

/// Defines `fn $name<T: Bound>(args) -> R` (or a non-generic `fn $name(args) -> R`)
/// dispatching to `$imp(args)` compiled for the best available instruction set (see the
/// module docs). `$imp` must be `#[inline(always)]` so that each copy is compiled with its
/// own features.
macro_rules! multiversion {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($a:ident: $t:ty),* $(,)?) $(-> $r:ty)? => $imp:ident) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($a: $t),*) $(-> $r)? {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            {
                #[target_feature(enable = "avx512f")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx512($($a: $t),*) $(-> $r)? {
                    $imp($($a),*)
                }
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx2($($a: $t),*) $(-> $r)? {
                    $imp($($a),*)
                }
                if std::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F (checked at run time).
                    return unsafe { avx512($($a),*) };
                }
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    // SAFETY: the CPU supports AVX2 and FMA (checked at run time).
                    return unsafe { avx2($($a),*) };
                }
            }
            $imp($($a),*)
        }
    };
    ($(#[$m:meta])* $vis:vis fn $name:ident<$T:ident: $bound:path>($($a:ident: $t:ty),* $(,)?) $(-> $r:ty)? => $imp:ident) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name<$T: $bound>($($a: $t),*) $(-> $r)? {
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            {
                #[target_feature(enable = "avx512f")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx512<$T: $bound>($($a: $t),*) $(-> $r)? {
                    $imp::<$T>($($a),*)
                }
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx2<$T: $bound>($($a: $t),*) $(-> $r)? {
                    $imp::<$T>($($a),*)
                }
                if std::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F (checked at run time).
                    return unsafe { avx512::<$T>($($a),*) };
                }
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    // SAFETY: the CPU supports AVX2 and FMA (checked at run time).
                    return unsafe { avx2::<$T>($($a),*) };
                }
            }
            $imp::<$T>($($a),*)
        }
    };
}
pub(crate) use multiversion;
