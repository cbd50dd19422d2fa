#pragma once
// The per-site update is written once, generic over its value type V. A V is
// one site (a float or double) or several neighbouring sites at once (a SIMD
// batch); the symbolic GLSL type is a third kind. Besides V's arithmetic the
// kernels need only what value_traits<V> gives: a coefficient as a V, the
// number of lanes, fma and exp, and loads and stores of consecutive lanes.
#include <cmath>
#include <concepts>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "lbl/core/half.hpp"

/// Per-site code is forced inline into the stepper's loop: a call left out of line (the compiler's
/// growth limits leave large ones so) takes its std::array<V, q> through memory, every population
/// of the site a round trip through the stack. Measured: the HG update 45 -> 71 MLUPS per thread.
/// A build that checks results rather than speed (lbl's tests) may define LBL_INLINE as plain
/// `inline`: the results are the same, bit for bit, and it compiles in two thirds of the time.
#ifndef LBL_INLINE
#if defined(__GNUC__) || defined(__clang__)
#define LBL_INLINE [[gnu::always_inline]] inline
#else
#define LBL_INLINE inline
#endif
#endif

namespace lbl {

/// What a lattice stores its populations in: a floating-point type, or half (computed in float).
template <class T>
concept PopulationType = std::floating_point<T> || std::same_as<T, half>;

/// The type a stored population is computed in.
template <PopulationType T>
using compute_type_t = std::conditional_t<std::is_same_v<T, half>, float, T>;

template <class V>
struct value_traits;

template <std::floating_point V>
struct value_traits<V> {
    using scalar_type = V;
    static constexpr int lanes = 1;
    static constexpr V constant(double c) { return static_cast<V>(c); }
    /// a * b + c, fused where the target has FMA (as the SIMD batches are).
    static V fma(const V& a, const V& b, const V& c) {
#ifdef __FMA__
        return std::fma(a, b, c);
#else
        return a * b + c;
#endif
    }
    static V exp(const V& x) { return std::exp(x); }
    static V load(const V* p) { return *p; }
    static V load_aligned(const V* p) { return *p; }
    static void store(V* p, const V& v) { *p = v; }
    static V load(const half* p) { return static_cast<V>(static_cast<float>(*p)); }
    static void store(half* p, const V& v) { *p = half(v); }
    /// Lanes [0, k) from a, the rest from b (one lane: a when k > 0).
    static V blend_first(int k, const V& a, const V& b) { return k > 0 ? a : b; }
    /// Stochastic rounding to half (core/half.hpp): a key per lane, lane l's first + l stride.
    using key_type = std::uint32_t;
    static key_type lane_keys(std::uint32_t first, std::uint32_t /*stride*/) { return first; }
    static V dither_for_half(const V& v, key_type site_key, std::uint32_t i) requires std::is_same_v<V, float> {
        return lbl::dither_for_half(v, dither_bits(site_key, i));
    }
};

/// A model coefficient as a value of the kernel's type (a literal in generated code).
template <class V>
constexpr V constant(double c) {
    return value_traits<V>::constant(c);
}

/// a * b + c in the kernel's type: one rounding on targets with FMA.
template <class V>
V fma(const V& a, const V& b, const V& c) {
    return value_traits<V>::fma(a, b, c);
}

/// e^x in the kernel's type (the physical model's transmission at a site's density).
template <class V>
V exp(const V& x) {
    return value_traits<V>::exp(x);
}

template <class V>
inline constexpr int lanes = value_traits<V>::lanes;

namespace detail {
template <class Body, int... k>
LBL_INLINE constexpr void unroll_each(Body& body, std::integer_sequence<int, k...>) {
    (body(std::integral_constant<int, k>{}), ...);
}
}  // namespace detail

/// Calls body(std::integral_constant<int, k>) for k = 0 .. N-1, unrolled: kernels index
/// small arrays of values by constants so that they stay in registers.
template <int N, class Body>
LBL_INLINE constexpr void unroll(Body&& body) {
    detail::unroll_each(body, std::make_integer_sequence<int, N>{});
}

}  // namespace lbl
