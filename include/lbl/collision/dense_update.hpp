#pragma once
// The dense product over the moving directions, shared by the collisions
// whose matrix is full (seed_anisotropic.hpp, physical.hpp), and the seed's
// site update built on it:
//   out_i = f_i + density * sum_j omega_ij f_j,   i = 1 .. q-1,
// with j from 0 when the rest population is kept (with_rest) and from 1
// otherwise; out_0 = f_0 (the caller balances the rest direction if it keeps one).
#include <algorithm>
#include <array>
#include <cstddef>

#include "lbl/core/value.hpp"

namespace lbl::collision {

/// sum_j omega_ij f_j for i = 1 .. q-1 (entry 0 left default).
template <bool with_rest, std::size_t q, class V, class S>
std::array<V, q> dense_product(const std::array<std::array<S, q>, q>& omega, const std::array<V, q>& f) {
    std::array<V, q> out{};
    // Rows in blocks: `block` independent FMA chains in flight hide the FMA latency
    // and fit the SIMD registers; each row still sums over j in order.
    constexpr int block = 6;
    unroll<(static_cast<int>(q) - 1 + block - 1) / block>([&](auto b) {
        constexpr int i0 = 1 + b * block;
        constexpr int nq = static_cast<int>(q);
        constexpr int n = std::min(block, nq - i0);
        std::array<V, n> s;
        constexpr int j0 = with_rest ? 0 : 1;
        unroll<n>([&](auto k) { s[k] = V(omega[i0 + k][j0]) * f[j0]; });
        unroll<nq - 1 - j0>([&](auto j) {
            unroll<n>([&](auto k) { s[k] = lbl::fma(V(omega[i0 + k][j0 + j + 1]), f[j0 + j + 1], s[k]); });
        });
        unroll<n>([&](auto k) { out[i0 + k] = s[k]; });
    });
    return out;
}

template <bool with_rest, std::size_t q, class V, class S>
std::array<V, q> dense_update(const std::array<std::array<S, q>, q>& omega, const std::array<V, q>& f,
                              const V& density) {
    std::array<V, q> out = dense_product<with_rest>(omega, f);
    unroll<static_cast<int>(q) - 1>([&](auto k) { out[k + 1] = f[k + 1] + density * out[k + 1]; });
    out[0] = f[0];
    return out;
}

}  // namespace lbl::collision
