#pragma once
// A scene for the lattice: sites and their size, a medium, an optional
// per-site density scaling Omega (none: homogeneous), a sun and a sky. Every
// face is open; the sun and sky enter as inflow (sun.hpp).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "lbl/collision/physical_coefficients.hpp"
#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/density_field.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/scene/sun.hpp"

namespace lbl::scene {

/// Which collision lights the scene: the seed's (per-step coefficients, absorbed light parked in
/// the rest direction) or the physically calibrated one (collision/physical.hpp).
enum class Model { seed, physical };

inline std::string to_string(Model m) { return m == Model::seed ? "seed" : "physical"; }

/// The lattice a scene is lit on: D3Q19 (the seed's) or D3Q27 (Lebedev's weights, exact to degree 7).
enum class LatticeKind { d3q19, d3q27 };

/// Scattering and absorption at density 1 and a Henyey-Greenstein asymmetry; g = 0 is isotropic.
/// seed: per lattice step; physical: per unit world length (the scene's voxel size converts).
struct Medium {
    double sigma_s = 0.9;
    double sigma_a = 0.1;
    double g = 0.0;
    Model model = Model::seed;

    [[nodiscard]] bool isotropic() const { return g == 0.0; }
    [[nodiscard]] ScatteringCoefficients coefficients() const { return {sigma_s, sigma_a}; }
    /// "sigma_s = 0.9, sigma_a = 0.1, g = 0" (", physical model" for the physical one), for messages.
    [[nodiscard]] std::string describe() const {
        return "sigma_s = " + format_value(sigma_s) + ", sigma_a = " + format_value(sigma_a) + ", g = " + format_value(g) +
               (model == Model::physical ? ", physical model" : "");
    }
    void validate() const {
        if (model == Model::seed) coefficients().validate();
        else PhysicalCoefficients{sigma_s, sigma_a}.validate();  // the voxel size is the scene's
        require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    }
};

struct Scene {
    Extents extents{128, 128, 128};
    double voxel_size = 1.0;                     ///< world length of one site, for output files and the camera
    Medium medium;
    std::optional<DensityField<float>> density;  ///< none: density 1 everywhere
    Sun sun;
    double sky = 0.0;                            ///< isotropic sky radiance entering every face
    std::optional<LatticeKind> lattice;          ///< none: the model's default (scene/kernel.hpp)

    /// The largest medium density a site sees: where the collision is stiffest.
    [[nodiscard]] double max_density() const {
        if (!density) return 1.0;
        const auto& v = density->values();
        return v.empty() ? 0.0 : double(*std::max_element(v.begin(), v.end()));
    }

    void validate() const {
        extents.validate();
        require_in_range("voxel size", voxel_size, Range{0.0, 1e30, Bound::open});
        medium.validate();
        sun.validate();
        require_in_range("sky radiance", sky, Range{0.0, 1e30});
        if (density) {
            const Extents& d = density->extents();
            if (d.nx != extents.nx || d.ny != extents.ny || d.nz != extents.nz)
                throw std::invalid_argument("the density field's extents differ from the scene's");
        }
    }
};

}  // namespace lbl::scene
