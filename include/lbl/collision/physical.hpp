#pragma once
// The physically calibrated collision (docs/theory.md, section 14): sigma_s
// and sigma_a per unit length, the voxel size h, true absorption. In a step a
// population moving along c_i crosses a link of length l_i = h |c_i| (h axial,
// sqrt(2) h diagonal on D3Q19). Of it, exp(-sigma_t l_i) goes on untouched; of
// the part that interacts, 1 - exp(-sigma_t l_i), the share sigma_a/sigma_t
// leaves the lattice and sigma_s/sigma_t is redistributed over the moving
// directions by the discrete phase matrix P (phase/discrete_ordinates.hpp):
//   Lambda_ij = delta_ij e_j + (1 - e_j) (sigma_s/sigma_t) P_ij,   e_j = exp(-sigma_t l_j).
// Columns sum to 1 - (1 - e_j) sigma_a/sigma_t. Nothing enters the rest
// direction, so the kernels leave it out (uses_rest = false).
//
// Like the seed's models the site update is f + density Omega f with
// Omega = Lambda - I: exact at density 1, linear in density between (a
// medium of density rho is treated as 1 - rho (1 - e_j) uncollided, not
// exp(-rho sigma_t l_j); the two agree to O((sigma_t l)^2)). Isotropic: P_ij = w_i,
// so the update is O(q), f_i + rho ((e_i - 1) f_i + albedo w_i sum_j (1 - e_j) f_j);
// HG: one dense product in the kernel's precision (collision/dense_update.hpp).
// Either way the CPU SIMD kernels and the GLSL generator run it as they run the others.
//
// Populations carry flux: f_i c_i summed over i is the energy current, so the
// inflow of a collimated beam and the faces' outflow need no conversion. The
// radiance of direction i is f_i |c_i| / (4 pi w_i), hence the fluence (what the
// renderer scatters) is sum_i |c_i| f_i: `fluence_weight`.
#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>

#include "lbl/collision/absorption.hpp"
#include "lbl/collision/collision.hpp"
#include "lbl/collision/dense_update.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/phase/discrete_ordinates.hpp"

namespace lbl {

/// Coefficients per unit length and the voxel size in the same unit.
struct PhysicalCoefficients {
    double sigma_s = 0.0;
    double sigma_a = 0.0;
    double voxel_size = 1.0;

    [[nodiscard]] double sigma_t() const { return sigma_s + sigma_a; }
    /// Optical thickness of one cell along an axis.
    [[nodiscard]] double cell_optical_thickness() const { return sigma_t() * voxel_size; }

    void validate() const {
        require_in_range("sigma_s", sigma_s, Range{0.0, infinity, Bound::closed, Bound::open});
        require_in_range("sigma_a", sigma_a, Range{0.0, infinity, Bound::closed, Bound::open});
        require_in_range("voxel_size", voxel_size, Range{0.0, infinity, Bound::open, Bound::open});
    }
};

/// Largest optical thickness per cell, sigma_t h, the lattice resolves (see resolution_warning).
inline constexpr double max_cell_optical_thickness = 1.0;

/// Empty, or why the voxel size is too coarse for the medium and what it should be. Light that
/// scatters in a cell is re-emitted from its site, an error of the order of sigma_t h in where
/// it starts; past one mean free path per cell the slab results are off by several percent
/// (docs/theory.md, section 14).
inline std::string resolution_warning(const PhysicalCoefficients& c) {
    const double t = c.cell_optical_thickness();
    if (!(t > max_cell_optical_thickness)) return {};
    std::ostringstream s;
    s << "optical thickness per cell sigma_t h = " << t << " > " << max_cell_optical_thickness
      << ": the lattice does not resolve the mean free path; use a voxel size <= "
      << max_cell_optical_thickness / c.sigma_t() << " (" << std::ceil(t / max_cell_optical_thickness)
      << " times finer)";
    return s.str();
}

namespace collision {

template <class Phase = phase::Isotropic, Descriptor D = D3Q19>
    requires(D::d == 3)
class Physical {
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

    explicit Physical(PhysicalCoefficients c, Phase phase = {}) : c_(c), phase_(phase) {
        c_.validate();
        const double t = c_.sigma_t();
        const double albedo = t > 0.0 ? c_.sigma_s / t : 0.0;
        phase_matrix_ = phase::ordinate_phase_matrix<D>(phase_);
        lambda_ = Matrix<D>::Identity();
        for (int j = 1; j < q; ++j) {
            const double kept = transmission(j);
            for (int i = 1; i < q; ++i)
                lambda_(i, j) = (i == j ? kept : 0.0) + (1.0 - kept) * albedo * phase_matrix_(i, j);
        }
        for (int i = 0; i < q; ++i) {
            for (int j = 0; j < q; ++j) {
                const double omega = lambda_(i, j) - (i == j ? 1.0 : 0.0);
                omega_[i][j] = omega;
                omega_float_[i][j] = static_cast<float>(omega);
            }
            const double interacting = i > 0 ? 1.0 - transmission(i) : 0.0;
            const double gain = albedo * phase::ordinate_weights<D>[i];
            interacting_[i] = interacting;
            interacting_float_[i] = static_cast<float>(interacting);
            gain_[i] = gain;
            gain_float_[i] = static_cast<float>(gain);
        }
    }

    [[nodiscard]] const PhysicalCoefficients& coefficients() const { return c_; }
    [[nodiscard]] const Phase& phase() const { return phase_; }
    /// Share of direction j that crosses its link without interacting: exp(-sigma_t h |c_j|).
    [[nodiscard]] double transmission(int j) const {
        return std::exp(-c_.sigma_t() * c_.voxel_size * speed<D>[j]);
    }
    /// P over the moving directions (rest row and column 0).
    [[nodiscard]] const Matrix<D>& phase_matrix() const { return phase_matrix_; }
    /// The update matrix at density 1; the rest direction is the identity (never touched).
    [[nodiscard]] Matrix<D> lambda() const { return lambda_; }

    template <class V>
    void collide(std::array<V, q>& f, const V& density) const {
        using S = typename value_traits<V>::scalar_type;
        constexpr bool single = std::is_same_v<S, float>;
        if constexpr (isotropic) {
            const auto& interacting = [&]() -> const auto& {
                if constexpr (single) return interacting_float_;
                else return interacting_;
            }();
            const auto& gain = [&]() -> const auto& {
                if constexpr (single) return gain_float_;
                else return gain_;
            }();
            // The scattered share of every link, redistributed by the ordinate weights.
            V scattered = V(S(interacting[1])) * f[1];
            unroll<q - 2>([&](auto k) {
                constexpr int j = k + 2;
                scattered = lbl::fma(V(S(interacting[j])), f[j], scattered);
            });
            unroll<q - 1>([&](auto k) {
                constexpr int i = k + 1;
                f[i] = f[i] + density * (V(S(gain[i])) * scattered - V(S(interacting[i])) * f[i]);
            });
        } else if constexpr (single) {
            f = dense_update<false>(omega_float_, f, density);
        } else {
            f = dense_update<false>(omega_, f, density);
        }
    }

private:
    PhysicalCoefficients c_;
    Phase phase_;
    Matrix<D> phase_matrix_;
    Matrix<D> lambda_;
    std::array<std::array<double, q>, q> omega_{};
    std::array<std::array<float, q>, q> omega_float_{};
    std::array<double, q> interacting_{}, gain_{};
    std::array<float, q> interacting_float_{}, gain_float_{};
};

}  // namespace collision
}  // namespace lbl
