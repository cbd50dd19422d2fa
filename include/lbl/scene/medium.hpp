#pragma once
// The medium a scene is made of, and its coefficients in the units each
// consumer integrates in: the lattice per step, the renderer per voxel length,
// the Monte Carlo reference per unit world length.
#include <stdexcept>
#include <string>

#include "lbl/collision/physical_coefficients.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/phase/phase_function.hpp"

namespace lbl::scene {

/// Which collision lights the scene: the seed's (per-step coefficients, absorbed light parked in
/// the rest direction) or the physically calibrated one (collision/physical.hpp).
enum class Model { seed, physical };

inline std::string to_string(Model m) { return m == Model::seed ? "seed" : "physical"; }

/// The largest optical thickness per voxel a scene may have: the lattice computes in float, whose
/// coefficients would overflow past it, and a voxel is opaque long before (exp(-100) = 4e-44).
inline constexpr double max_voxel_thickness = 1e30;

/// Scattering and extinction per voxel length at density 1: what a march in lattice units integrates.
struct VoxelCoefficients {
    double sigma_s = 0.0;
    double sigma_t = 0.0;

    void validate() const {
        // A valid medium's coefficients can still overflow when multiplied by a huge voxel size.
        require_in_range("sigma_t per voxel", sigma_t, Range{0.0, infinity, Bound::closed, Bound::open});
        require_in_range("sigma_s per voxel", sigma_s, Range{0.0, sigma_t});
    }
};

/// Scattering and absorption at density 1 and a phase function: Henyey-Greenstein of asymmetry g
/// (g = 0 is isotropic), or the droplet cloud's (phase/cloud.hpp, physical model only), whose
/// parameters follow from the droplet diameter (g stays 0 then).
/// seed: per lattice step; physical: per unit world length (the scene's voxel size converts).
struct Medium {
    double sigma_s = 0.9;
    double sigma_a = 0.1;
    double g = 0.0;
    Model model = Model::seed;
    phase::PhaseKind phase = phase::PhaseKind::henyey_greenstein;
    double droplet_diameter = 20.0;  ///< micrometres, for the cloud phase

    [[nodiscard]] bool isotropic() const { return phase == phase::PhaseKind::henyey_greenstein && g == 0.0; }
    [[nodiscard]] phase::PhaseFunction phase_function() const {
        return phase == phase::PhaseKind::cloud ? phase::PhaseFunction::cloud(droplet_diameter)
                                                : phase::PhaseFunction::henyey_greenstein(g);
    }
    [[nodiscard]] ScatteringCoefficients coefficients() const { return {sigma_s, sigma_a}; }

    /// Per voxel length: the seed's per-step coefficients as they are (a step crosses one voxel),
    /// the physical ones times the voxel size.
    [[nodiscard]] VoxelCoefficients per_voxel(double voxel_size) const {
        if (model == Model::seed) return {sigma_s, sigma_s + sigma_a};
        return {sigma_s * voxel_size, (sigma_s + sigma_a) * voxel_size};
    }
    /// Per unit world length, with the voxel size: the physical coefficients as they are, the
    /// seed's per-step ones divided by the voxel size.
    [[nodiscard]] PhysicalCoefficients per_length(double voxel_size) const {
        if (model == Model::physical) return {sigma_s, sigma_a, voxel_size};
        return {sigma_s / voxel_size, sigma_a / voxel_size, voxel_size};
    }

    /// Refuses coefficients whose optical thickness per voxel (of the scene's voxel size) is past
    /// max_voxel_thickness.
    void require_voxel_thickness(double voxel_size) const {
        const double thickness = per_voxel(voxel_size).sigma_t;
        if (thickness <= max_voxel_thickness) return;
        const std::string per = model == Model::seed ? " per step"
                                                     : " per unit length at voxel size " + format_value(voxel_size);
        throw std::invalid_argument("sigma_s + sigma_a = " + format_value(sigma_s + sigma_a) + per +
                                    " is an optical thickness of " + format_value(thickness) + " per voxel, past the " +
                                    format_value(max_voxel_thickness) +
                                    " the lattice's float arithmetic holds (a voxel is opaque from about 100)");
    }

    /// "sigma_s = 0.9, sigma_a = 0.1, g = 0" (the cloud phase and ", physical model" where they
    /// apply), for messages.
    [[nodiscard]] std::string describe() const {
        const std::string phase_text = phase == phase::PhaseKind::cloud
                                           ? "cloud phase (droplets " + format_value(droplet_diameter) + " um)"
                                           : "g = " + format_value(g);
        return "sigma_s = " + format_value(sigma_s) + ", sigma_a = " + format_value(sigma_a) + ", " + phase_text +
               (model == Model::physical ? ", physical model" : "");
    }
    void validate() const {
        if (model == Model::seed) coefficients().validate();
        else PhysicalCoefficients{sigma_s, sigma_a}.validate();  // the voxel size is the scene's
        require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
        if (phase == phase::PhaseKind::cloud) {
            if (model == Model::seed)
                throw std::invalid_argument(
                    "the cloud phase function needs the physical model (the seed's "
                    "collision takes Henyey-Greenstein only)");
            if (g != 0.0)
                throw std::invalid_argument("g = " + format_value(g) +
                                            " with the cloud phase function: its asymmetry follows from the "
                                            "droplet diameter; leave g at 0");
            (void)phase_function();  // checks the diameter
        }
    }
};

}  // namespace lbl::scene
