#pragma once
// The product by a scattering matrix that commutes with the lattice's axis
// reflections (c_a -> -c_a), done in the reflections' symmetry-adapted basis.
//
// A phase function of the scattering angle alone gives P_ij = p(c_i . c_j), so
// P commutes with every symmetry of the velocity set; lbl uses the reflections,
// an abelian group whose irreducible representations are the sign patterns s
// (odd in the axes of s, even in the others). Directions fall into orbits
// {(+-c_x, +-c_y, +-c_z)} of 2^k members (k nonzero components): the rest
// direction, 3 axial pairs, 3 face-diagonal quadruples on D3Q19 (and 1
// body-diagonal octuple on D3Q27). On an orbit the basis of pattern s is a
// Walsh-Hadamard row, y_{s,o} = sum_{c in o} chi_s(c) x_c with
// chi_s(c) = prod_{a in s} sign(c_a), and P is block diagonal:
//   (P x)_c = sum_s chi_s(c) z_{s,o(c)},   z_{s,o'} = sum_o M^s_{o'o} y_{s,o},
//   M^s_{o'o} = v_{s,o'}^T P v_{s,o} / (|o'| |o|).
// So a product is one butterfly transform per orbit, small dense blocks (6, 3,
// 3, 3, 1, 1, 1 orbits wide on D3Q19) and the transform back: 66 multiplies and
// 60 adds in place of 18 x 18 multiply-adds on D3Q19. The blocks are built from
// the matrix itself and checked to give it back; a matrix that does not commute
// with the reflections keeps the dense product (exact() is false then).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <type_traits>

#include "lbl/core/value.hpp"
#include "lbl/descriptor/descriptor.hpp"

namespace lbl::collision {

namespace reflection {

/// The orbits of directions first .. q-1 under the axis reflections, and the sign patterns they carry.
template <Descriptor D, int first>
struct Orbits {
    static constexpr int patterns = 1 << D::d;
    static constexpr int max_members = 1 << D::d;
    struct Orbit {
        int axes = 0;  // bit a: the members' component a is nonzero
        int k = 0;     // members: 2^k
        int offset = 0;  // where its coefficients start in a product's working arrays
        std::array<int, max_members> member{};  // by local sign bits: bit b set = b-th nonzero axis negative
    };
    std::array<Orbit, D::q> orbit{};
    int orbits = 0;
    std::array<int, D::q> orbit_of{};
    // Per pattern s: the orbits that carry it (s within their axes), in order.
    std::array<std::array<int, D::q>, patterns> carriers{};
    std::array<int, patterns> carrier_count{};

    /// The bits of s over an orbit's nonzero axes, as the orbit's local pattern.
    static constexpr int local(int s, int axes) {
        int bit = 0, out = 0;
        for (int a = 0; a < D::d; ++a)
            if (axes & (1 << a)) {
                if (s & (1 << a)) out |= 1 << bit;
                ++bit;
            }
        return out;
    }

    constexpr Orbits() {
        std::array<bool, D::q> placed{};
        for (int i = first; i < D::q; ++i) {
            if (placed[i]) continue;
            Orbit o;
            for (int a = 0; a < D::d; ++a)
                if (D::c[i][a] != 0) o.axes |= 1 << a, ++o.k;
            // Members: every sign choice over the nonzero axes of |c_i|.
            o.offset = orbits == 0 ? 0 : orbit[orbits - 1].offset + (1 << orbit[orbits - 1].k);
            for (int u = 0; u < (1 << o.k); ++u) {
                std::array<int, 3> c{};
                int bit = 0;
                for (int a = 0; a < D::d; ++a) {
                    const int m = D::c[i][a] < 0 ? -D::c[i][a] : D::c[i][a];
                    c[a] = m;
                    if (m != 0) c[a] = (u & (1 << bit++)) ? -m : m;
                }
                int found = -1;
                for (int j = first; j < D::q; ++j) {
                    bool same = true;
                    for (int a = 0; a < D::d; ++a) same = same && D::c[j][a] == c[a];
                    if (same) found = j;
                }
                o.member[u] = found;  // -1: the set is not closed under reflections (checked below)
                if (found >= 0) placed[found] = true, orbit_of[found] = orbits;
            }
            orbit[orbits++] = o;
        }
        for (int s = 0; s < patterns; ++s)
            for (int o = 0; o < orbits; ++o)
                if ((s & ~orbit[o].axes) == 0) carriers[s][carrier_count[s]++] = o;
    }

    [[nodiscard]] constexpr bool closed() const {
        for (int o = 0; o < orbits; ++o)
            for (int u = 0; u < (1 << orbit[o].k); ++u)
                if (orbit[o].member[u] < 0) return false;
        return true;
    }
    /// chi_s of direction i: -1 for an odd count of negative components among the axes of s.
    [[nodiscard]] constexpr int character(int s, int i) const {
        int sign = 1;
        for (int a = 0; a < D::d; ++a)
            if ((s & (1 << a)) && D::c[i][a] < 0) sign = -sign;
        return sign;
    }
};

/// The unnormalised Walsh-Hadamard transform (its own inverse up to 2^k) of the 2^k values
/// value(u), into a[offset + u].
template <int k, int offset, class V, std::size_t n, class Value>
LBL_INLINE void walsh_hadamard(std::array<V, n>& out, Value value) {
    V* a = out.data() + offset;
    unroll<(1 << k)>([&](auto u) { a[u] = value(u); });
    unroll<k>([&](auto b) {
        constexpr int bit = 1 << b;
        unroll<(1 << k) / 2>([&](auto p) {
            constexpr int lo = ((p >> b) << (b + 1)) | (p & (bit - 1));  // p with a 0 inserted at bit b
            const V t = a[lo];
            a[lo] = t + a[lo + bit];
            a[lo + bit] = t - a[lo + bit];
        });
    });
}

}  // namespace reflection

/// out_i = sum_j m_ij x_j over directions i, j >= first (0 with the rest direction, 1 without) by
/// the reflection blocks of m; entries before `first` are left default.
template <Descriptor D, int first>
class ReflectionBlocks {
    using Orbits = reflection::Orbits<D, first>;
    static constexpr Orbits tables{};
    static constexpr int q = D::q;
    static constexpr int patterns = Orbits::patterns;
    static_assert(tables.closed(), "the velocity set is not closed under the axis reflections");
    static constexpr int width = *std::max_element(tables.carrier_count.begin(), tables.carrier_count.end());
    template <class S>
    using Blocks = std::array<std::array<std::array<S, width>, width>, patterns>;

public:
    using Matrix = std::array<std::array<double, q>, q>;

    /// The blocks of m; exact() tells whether they give m back (to rounding).
    explicit ReflectionBlocks(const Matrix& m) {
        double largest = 0.0;
        for (int i = first; i < q; ++i)
            for (int j = first; j < q; ++j) largest = std::max(largest, std::abs(m[i][j]));
        for (int s = 0; s < patterns; ++s)
            for (int a = 0; a < tables.carrier_count[s]; ++a)
                for (int b = 0; b < tables.carrier_count[s]; ++b) {
                    const auto& to = tables.orbit[tables.carriers[s][a]];
                    const auto& from = tables.orbit[tables.carriers[s][b]];
                    double sum = 0.0;
                    for (int u = 0; u < (1 << to.k); ++u)
                        for (int w = 0; w < (1 << from.k); ++w) {
                            const int i = to.member[u], j = from.member[w];
                            sum += tables.character(s, i) * m[i][j] * tables.character(s, j);
                        }
                    block_[s][a][b] = sum / double((1 << to.k) * (1 << from.k));
                    block_float_[s][a][b] = static_cast<float>(block_[s][a][b]);
                }
        // Back to the matrix: entry ij is sum_s chi_s(i) M^s chi_s(j) over the patterns both orbits carry.
        double error = 0.0;
        for (int i = first; i < q; ++i)
            for (int j = first; j < q; ++j) {
                double sum = 0.0;
                for (int s = 0; s < patterns; ++s) {
                    const int a = position(s, tables.orbit_of[i]), b = position(s, tables.orbit_of[j]);
                    if (a >= 0 && b >= 0) sum += tables.character(s, i) * block_[s][a][b] * tables.character(s, j);
                }
                error = std::max(error, std::abs(sum - m[i][j]));
            }
        exact_ = error <= 1e-12 * std::max(1.0, largest);
    }

    /// Whether the blocks are the matrix: it commutes with the axis reflections.
    [[nodiscard]] bool exact() const { return exact_; }
    /// Multiplies in all: the blocks' entries.
    [[nodiscard]] static constexpr int multiplies() {
        int n = 0;
        for (int s = 0; s < patterns; ++s) n += tables.carrier_count[s] * tables.carrier_count[s];
        return n;
    }

    template <class V>
    [[nodiscard]] LBL_INLINE std::array<V, q> apply(const std::array<V, q>& x) const {
        using S = typename value_traits<V>::scalar_type;
        const auto& block = [&]() -> const auto& {
            if constexpr (std::is_same_v<S, float>) return block_float_;
            else return block_;
        }
        ();
        // y: each orbit's transform, at its offset by local pattern (one value a direction, so that
        // they stay in registers).
        std::array<V, q - first> y;
        unroll<tables.orbits>([&](auto o) {
            constexpr auto orbit = tables.orbit[o];
            reflection::walsh_hadamard<orbit.k, orbit.offset>(y, [&](auto u) { return x[orbit.member[u]]; });
        });
        // z: each pattern's block times its orbits' coefficients, in the same places.
        std::array<V, q - first> z;
        unroll<patterns>([&](auto s) {
            constexpr int n = tables.carrier_count[s];
            unroll<n>([&](auto a) {
                constexpr int to = slot(s, tables.carriers[s][a]);
                V sum = V(S(block[s][a][0])) * y[slot(s, tables.carriers[s][0])];
                unroll<n - 1>([&](auto b) {
                    sum = lbl::fma(V(S(block[s][a][b + 1])), y[slot(s, tables.carriers[s][b + 1])], sum);
                });
                z[to] = sum;
            });
        });
        std::array<V, q> out{};
        unroll<tables.orbits>([&](auto o) {
            constexpr auto orbit = tables.orbit[o];
            reflection::walsh_hadamard<orbit.k, orbit.offset>(z, [&](auto u) { return z[orbit.offset + u]; });
            unroll<(1 << orbit.k)>([&](auto u) { out[orbit.member[u]] = z[orbit.offset + u]; });
        });
        return out;
    }

private:
    /// Where pattern s of orbit o is in a product's working arrays.
    static constexpr int slot(int s, int o) { return tables.orbit[o].offset + Orbits::local(s, tables.orbit[o].axes); }
    /// Where orbit o stands among the carriers of pattern s (-1: it does not carry s).
    static constexpr int position(int s, int o) {
        for (int a = 0; a < tables.carrier_count[s]; ++a)
            if (tables.carriers[s][a] == o) return a;
        return -1;
    }

    Blocks<double> block_{};
    Blocks<float> block_float_{};
    bool exact_ = false;
};

}  // namespace lbl::collision
