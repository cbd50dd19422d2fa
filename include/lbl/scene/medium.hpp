#pragma once
// The medium a scene is made of, and its coefficients in the units each
// consumer integrates in: the lattice per step, the renderer per voxel length,
// the Monte Carlo reference per unit world length.
#include <string>

#include "lbl/collision/physical_coefficients.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/validate.hpp"

namespace lbl::scene {

/// Which collision lights the scene: the seed's (per-step coefficients, absorbed light parked in
/// the rest direction) or the physically calibrated one (collision/physical.hpp).
enum class Model { seed, physical };

inline std::string to_string(Model m) { return m == Model::seed ? "seed" : "physical"; }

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

/// Scattering and absorption at density 1 and a Henyey-Greenstein asymmetry; g = 0 is isotropic.
/// seed: per lattice step; physical: per unit world length (the scene's voxel size converts).
struct Medium {
    double sigma_s = 0.9;
    double sigma_a = 0.1;
    double g = 0.0;
    Model model = Model::seed;

    [[nodiscard]] bool isotropic() const { return g == 0.0; }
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

    /// "sigma_s = 0.9, sigma_a = 0.1, g = 0" (", physical model" for the physical one), for messages.
    [[nodiscard]] std::string describe() const {
        return "sigma_s = " + format_value(sigma_s) + ", sigma_a = " + format_value(sigma_a) +
               ", g = " + format_value(g) + (model == Model::physical ? ", physical model" : "");
    }
    void validate() const {
        if (model == Model::seed) coefficients().validate();
        else PhysicalCoefficients{sigma_s, sigma_a}.validate();  // the voxel size is the scene's
        require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    }
};

}  // namespace lbl::scene
