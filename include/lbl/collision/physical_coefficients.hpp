#pragma once
// The physical model's coefficients: sigma_s and sigma_a per unit length and the
// voxel size h in the same unit (collision/physical.hpp is the collision), and
// the check that h resolves the mean free path. Light enough for the scene's
// medium to validate with.
#include <cmath>
#include <sstream>
#include <string>

#include "lbl/core/validate.hpp"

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

}  // namespace lbl
