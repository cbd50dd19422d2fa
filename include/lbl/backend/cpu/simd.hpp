#pragma once
// SIMD batches as kernel value types: a batch holds one population of
// value_traits<V>::lanes neighbouring sites along x. cpu::simd takes xsimd's
// default architecture for the file's compile flags; simd_on<Arch> names one
// (the kernels built once per instruction set, backend/cpu/isa_stepper.hpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include <xsimd/xsimd.hpp>
#if defined(__F16C__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "lbl/core/value.hpp"

namespace lbl {

template <class T, class A>
struct value_traits<xsimd::batch<T, A>> {
    using V = xsimd::batch<T, A>;
    using scalar_type = T;
    static constexpr int lanes = static_cast<int>(V::size);
    static V constant(double c) { return V(static_cast<T>(c)); }
    static V fma(const V& a, const V& b, const V& c) { return xsimd::fma(a, b, c); }
    static V exp(const V& x) { return xsimd::exp(x); }
    static V load(const T* p) { return V::load_unaligned(p); }
    static V load_aligned(const T* p) { return V::load_aligned(p); }
    static void store(T* p, const V& v) { v.store_unaligned(p); }
    /// Half storage, converted with the instruction set's own instructions (F16C, AVX-512F) where
    /// the file is built for them, else lane by lane (bit for bit the same: core/half.hpp).
    static V load(const half* p) requires std::is_same_v<T, float> {
#if defined(__AVX512F__)
        if constexpr (V::size == 16) return _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
#endif
#if defined(__F16C__)
        if constexpr (V::size == 8) return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
        if constexpr (V::size == 4) return _mm_cvtph_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
#endif
        alignas(64) std::array<T, V::size> lane;
        for (std::size_t l = 0; l < V::size; ++l) lane[l] = static_cast<float>(p[l]);
        return V::load_aligned(lane.data());
    }
    static void store(half* p, const V& v) requires std::is_same_v<T, float> {
#if defined(__AVX512F__)
        if constexpr (V::size == 16) {
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), _mm512_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT));
            return;
        }
#endif
#if defined(__F16C__)
        if constexpr (V::size == 8) {
            _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm256_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT));
            return;
        }
        if constexpr (V::size == 4) {
            _mm_storel_epi64(reinterpret_cast<__m128i*>(p), _mm_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT));
            return;
        }
#endif
        alignas(64) std::array<T, V::size> lane;
        v.store_aligned(lane.data());
        for (std::size_t l = 0; l < V::size; ++l) p[l] = half(lane[l]);
    }
    /// Stochastic rounding to half, lane by lane as core/half.hpp's dither_for_half (bit for bit).
    using key_type = xsimd::batch<std::uint32_t, A>;
    static key_type lane_keys(std::uint32_t first, std::uint32_t stride) {
        alignas(64) static constexpr auto lane = [] {
            std::array<std::uint32_t, V::size> l{};
            for (std::size_t i = 0; i < V::size; ++i) l[i] = static_cast<std::uint32_t>(i);
            return l;
        }();
        return key_type(first) + key_type::load_aligned(lane.data()) * key_type(stride);
    }
    static V dither_for_half(const V& v, const key_type& site_key, std::uint32_t i) requires std::is_same_v<T, float> {
        const key_type r = ((site_key + key_type(i)) * key_type(dither_multiplier)) >> 19;
        return xsimd::bitwise_cast<V>((xsimd::bitwise_cast<key_type>(v) + r) & key_type(half_kept_bits));
    }
    /// Lanes [0, k) from a, the rest from b.
    static V blend_first(int k, const V& a, const V& b) {
        alignas(64) static constexpr auto lane_index = [] {
            std::array<T, V::size> l{};
            for (std::size_t i = 0; i < V::size; ++i) l[i] = static_cast<T>(i);
            return l;
        }();
        return xsimd::select(V::load_aligned(lane_index.data()) < V(static_cast<T>(k)), a, b);
    }
};

namespace cpu {

/// Execution policies of the CPU step: one site at a time, or a SIMD batch of sites.
struct scalar {
    static constexpr const char* name = "scalar";
    template <class T>
    using value = T;
};
template <class Arch>
struct simd_on {
    static constexpr const char* name = "simd";
    template <class T>
    using value = xsimd::batch<T, Arch>;
};
struct simd : simd_on<xsimd::default_arch> {};

}  // namespace cpu
}  // namespace lbl
