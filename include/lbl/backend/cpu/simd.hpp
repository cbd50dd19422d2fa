#pragma once
// SIMD batches as kernel value types: a batch holds one population of
// value_traits<V>::lanes neighbouring sites along x. cpu::simd takes xsimd's
// default architecture for the file's compile flags; simd_on<Arch> names one
// (the kernels built once per instruction set, backend/cpu/isa_stepper.hpp).
#include <array>
#include <cstddef>

#include <xsimd/xsimd.hpp>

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
