#pragma once
// The physically calibrated collision (docs/theory.md, section 14): sigma_s
// and sigma_a per unit length, the voxel size h (collision/physical_coefficients.hpp),
// true absorption, on any 3-D descriptor. In a step a population moving along
// c_i crosses a link of length l_i = h |c_i| (h axial, sqrt(2) h face diagonal,
// sqrt(3) h body diagonal). Of it, exp(-sigma_t l_i) goes on untouched; of
// the part that interacts, 1 - exp(-sigma_t l_i), the share sigma_a/sigma_t
// leaves the lattice and sigma_s/sigma_t is redistributed over the moving
// directions by the discrete phase matrix P (phase/discrete_ordinates.hpp):
//   Lambda_ij = delta_ij e_j + (1 - e_j) (sigma_s/sigma_t) P_ij,   e_j = exp(-sigma_t l_j).
// Columns sum to 1 - (1 - e_j) sigma_a/sigma_t. Nothing enters the rest
// direction, so the kernels leave it out (uses_rest = false).
//
// At a site of density rho every link keeps e_j(rho) = exp(-rho sigma_t l_j), not
// the seed's linearisation 1 - rho (1 - e_j) (which at sigma_t h = 1 and rho = 1/2
// lets 68% through an axial link instead of 61%): one exponential per link length
// and site. Isotropic: P_ij = w_i, so the update is O(q),
//   f_i <- e_i f_i + albedo w_i sum_j (1 - e_j) f_j;
// HG: the same with the product by albedo P on its reflection blocks (collision/dense_update.hpp).
// Either way the CPU SIMD kernels and the GLSL generator run it as they run the others.
//
// Populations carry flux: f_i c_i summed over i is the energy current, so the
// inflow of a collimated beam and the faces' outflow need no conversion. The
// radiance of direction i is f_i |c_i| / (4 pi w_i), hence the fluence (what the
// renderer scatters) is sum_i |c_i| f_i: `fluence_weight`.
#include <array>
#include <cmath>
#include <type_traits>

#include "lbl/collision/collision.hpp"
#include "lbl/collision/dense_update.hpp"
#include "lbl/collision/physical_coefficients.hpp"
#include "lbl/core/value.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/phase/discrete_ordinates.hpp"

namespace lbl::collision {

template <class Phase = phase::Isotropic, Descriptor D = D3Q19>
requires(D::d == 3) class Physical {
public:
    using descriptor = D;
    using phase_type = Phase;
    static constexpr int q = D::q;
    static constexpr bool isotropic = Phase::isotropic;
    static constexpr bool uses_rest = false;
    /// Fluence of a site: sum_i fluence_weight_i f_i (path length per step, in voxels).
    static constexpr std::array<double, q> fluence_weight = speed<D>;
    /// Inflow of isotropic radiance L on direction i: 4 pi L sky_weight_i (radiance to flux).
    static constexpr std::array<double, q> sky_weight = [] {
        std::array<double, q> w{};
        for (int i = 0; i < q; ++i) w[i] = speed<D>[i] > 0.0 ? phase::ordinate_weights<D>[i] / speed<D>[i] : 0.0;
        return w;
    }();

    explicit Physical(PhysicalCoefficients c, Phase phase = {})
        : c_(validated(c)),
          phase_(phase),
          phase_matrix_(phase::ordinate_phase_matrix<D>(phase_)),
          scattering_(scattering_matrix(c_, phase_matrix_)),
          product_(scattering_) {
        const double albedo = albedo_of(c_);
        for (int i = 0; i < q; ++i) {
            gain_[i] = albedo * phase::ordinate_weights<D>[i];
            gain_float_[i] = static_cast<float>(gain_[i]);
        }
        for (int k = 1; k <= 3; ++k) {
            exponent_[k] = -c_.sigma_t() * c_.voxel_size * std::sqrt(double(k));
            exponent_float_[k] = static_cast<float>(exponent_[k]);
        }
    }

    [[nodiscard]] const PhysicalCoefficients& coefficients() const { return c_; }
    [[nodiscard]] const Phase& phase() const { return phase_; }
    /// Share of direction j that crosses its link without interacting at medium density rho:
    /// exp(-rho sigma_t h |c_j|).
    [[nodiscard]] double transmission(int j, double density = 1.0) const {
        return std::exp(-density * c_.sigma_t() * c_.voxel_size * speed<D>[j]);
    }
    /// P over the moving directions (rest row and column 0).
    [[nodiscard]] const Matrix<D>& phase_matrix() const { return phase_matrix_; }
    /// The update matrix at medium density rho (exact in rho); the rest direction is the identity.
    [[nodiscard]] Matrix<D> lambda_at(double density) const {
        Matrix<D> m = Matrix<D>::Identity();
        for (int j = 1; j < q; ++j) {
            const double kept = transmission(j, density);
            for (int i = 1; i < q; ++i) m(i, j) = (i == j ? kept : 0.0) + (1.0 - kept) * scattering_[i][j];
        }
        return m;
    }
    [[nodiscard]] Matrix<D> lambda() const { return lambda_at(1.0); }
    /// Whether the product runs on the reflection blocks (collision/reflection_blocks.hpp).
    [[nodiscard]] bool blocked() const { return product_.blocked(); }

    template <class V>
    LBL_INLINE void collide(std::array<V, q>& f, const V& density) const {
        using S = typename value_traits<V>::scalar_type;
        constexpr bool single = std::is_same_v<S, float>;
        const auto& exponent = [&]() -> const auto& {
            if constexpr (single) return exponent_float_;
            else return exponent_;
        }
        ();
        // One exponential per link length present in D.
        std::array<V, 4> kept{};
        unroll<3>([&](auto k) {
            constexpr int length2 = k + 1;
            if constexpr (has_length2(length2)) kept[length2] = lbl::exp(density * V(S(exponent[length2])));
        });
        // What crosses each link untouched, and what interacts on it.
        std::array<V, q> through{}, interacting{};
        unroll<q - 1>([&](auto k) {
            constexpr int j = k + 1;
            through[j] = kept[norm2<D>(j)] * f[j];
            interacting[j] = f[j] - through[j];
        });
        if constexpr (isotropic) {
            const auto& gain = [&]() -> const auto& {
                if constexpr (single) return gain_float_;
                else return gain_;
            }
            ();
            V scattered = interacting[1];
            unroll<q - 2>([&](auto k) { scattered = scattered + interacting[k + 2]; });
            unroll<q - 1>([&](auto k) {
                constexpr int i = k + 1;
                f[i] = lbl::fma(V(S(gain[i])), scattered, through[i]);
            });
        } else {
            const std::array<V, q> in = product_(interacting);
            unroll<q - 1>([&](auto k) {
                constexpr int i = k + 1;
                f[i] = through[i] + in[i];
            });
        }
    }

    /// Lambda_ii at medium density rho, for every direction (the rest's 1): what stays on its own
    /// direction across a link, e_i + (1 - e_i) albedo P_ii, which the sweeps (backend/cpu/sweep.hpp)
    /// carry along it.
    template <class V>
    LBL_INLINE std::array<V, q> diagonal(const V& density) const {
        using S = typename value_traits<V>::scalar_type;
        std::array<V, 4> kept{};
        unroll<3>([&](auto k) {
            constexpr int length2 = k + 1;
            if constexpr (has_length2(length2)) kept[length2] = lbl::exp(density * V(S(exponent_[length2])));
        });
        std::array<V, q> d{};
        d[0] = V(S(1));
        unroll<q - 1>([&](auto k) {
            constexpr int i = k + 1;
            const V e = kept[norm2<D>(i)];
            d[i] = lbl::fma(V(S(1)) - e, V(S(scattering_[i][i])), e);
        });
        return d;
    }

private:
    static constexpr bool has_length2(int k) {
        for (int i = 0; i < q; ++i)
            if (norm2<D>(i) == k) return true;
        return false;
    }

    using Scattering = std::array<std::array<double, q>, q>;

    static PhysicalCoefficients validated(PhysicalCoefficients c) {
        c.validate();
        return c;
    }
    static double albedo_of(const PhysicalCoefficients& c) {
        const double t = c.sigma_t();
        return t > 0.0 ? c.sigma_s / t : 0.0;
    }
    /// albedo P
    static Scattering scattering_matrix(const PhysicalCoefficients& c, const Matrix<D>& phase) {
        const double albedo = albedo_of(c);
        Scattering out{};
        for (int i = 0; i < q; ++i)
            for (int j = 0; j < q; ++j) out[i][j] = albedo * phase(i, j);
        return out;
    }

    PhysicalCoefficients c_;
    Phase phase_;
    Matrix<D> phase_matrix_;
    Scattering scattering_;  // albedo P
    ScatteringProduct<D, false> product_;
    std::array<double, q> gain_{};  // albedo w_i
    std::array<float, q> gain_float_{};
    std::array<double, 4> exponent_{};  // -sigma_t h sqrt(|c|^2) by |c|^2
    std::array<float, 4> exponent_float_{};
};

}  // namespace lbl::collision
