#pragma once
// The dense product over the moving directions, shared by the collisions
// whose matrix is full (seed_anisotropic.hpp, physical.hpp), and the seed's
// site update built on it:
//   out_i = f_i + density * sum_j omega_ij f_j,   i = 1 .. q-1,
// with j from 0 when the rest population is kept (with_rest) and from 1
// otherwise; out_0 = f_0 (the caller balances the rest direction if it keeps one).
// ScatteringProduct takes the reflection blocks of omega (reflection_blocks.hpp)
// where they are exact, as they are for every phase of the scattering angle,
// and the dense product otherwise.
#include <algorithm>
#include <array>
#include <cstddef>
#include <type_traits>

#include "lbl/collision/reflection_blocks.hpp"
#include "lbl/core/value.hpp"

namespace lbl::collision {

/// sum_j omega_ij f_j for i = 1 .. q-1 (entry 0 left default).
template <bool with_rest, std::size_t q, class V, class S>
LBL_INLINE std::array<V, q> dense_product(const std::array<std::array<S, q>, q>& omega, const std::array<V, q>& f) {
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

/// sum_j omega_ij f_j for i = 1 .. q-1 (j from 0 with the rest direction), by the reflection blocks
/// where they are exact and the dense product otherwise; entry 0 is not to be used.
template <Descriptor D, bool with_rest>
class ScatteringProduct {
public:
    static constexpr int q = D::q;
    using Matrix = std::array<std::array<double, q>, q>;

    explicit ScatteringProduct(const Matrix& omega) : blocks_(omega) {
        for (int i = 0; i < q; ++i)
            for (int j = 0; j < q; ++j) {
                dense_[i][j] = omega[i][j];
                dense_float_[i][j] = static_cast<float>(omega[i][j]);
            }
    }

    /// Whether the product runs on the reflection blocks.
    [[nodiscard]] bool blocked() const { return blocks_.exact(); }

    template <class V>
    [[nodiscard]] LBL_INLINE std::array<V, q> operator()(const std::array<V, q>& f) const {
        if (blocks_.exact()) return blocks_.apply(f);
        using S = typename value_traits<V>::scalar_type;
        if constexpr (std::is_same_v<S, float>) return dense_product<with_rest>(dense_float_, f);
        else return dense_product<with_rest>(dense_, f);
    }

private:
    ReflectionBlocks<D, with_rest ? 0 : 1> blocks_;
    std::array<std::array<double, q>, q> dense_{};
    std::array<std::array<float, q>, q> dense_float_{};
};

/// f_i + density (omega f)_i for i = 1 .. q-1; out_0 = f_0.
template <Descriptor D, bool with_rest, class V>
LBL_INLINE std::array<V, D::q> dense_update(const ScatteringProduct<D, with_rest>& omega, const std::array<V, D::q>& f,
                                 const V& density) {
    std::array<V, D::q> out = omega(f);
    unroll<D::q - 1>([&](auto k) { out[k + 1] = f[k + 1] + density * out[k + 1]; });
    out[0] = f[0];
    return out;
}

}  // namespace lbl::collision
