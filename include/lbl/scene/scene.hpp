#pragma once
// A scene for the lattice: sites and their size, a medium (medium.hpp), an optional
// per-site density scaling Omega (none: homogeneous), a sun and a sky. Every
// face is open; the sun and sky enter as inflow (sun.hpp).
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "lbl/core/density_field.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/descriptor/d3q27.hpp"
#include "lbl/scene/medium.hpp"
#include "lbl/scene/sun.hpp"

namespace lbl::scene {

/// The lattice a scene is lit on: D3Q19 (the seed's) or D3Q27 (Lebedev's weights, exact to degree 7).
enum class LatticeKind { d3q19, d3q27 };

/// A LatticeKind's descriptor type.
template <LatticeKind L>
struct descriptor_of;
template <>
struct descriptor_of<LatticeKind::d3q19> {
    using type = D3Q19;
};
template <>
struct descriptor_of<LatticeKind::d3q27> {
    using type = D3Q27;
};

/// "d3q19" or "d3q27" as a LatticeKind (the names the tools' --lattice takes).
inline LatticeKind parse_lattice(std::string_view name) {
    if (name == "d3q19") return LatticeKind::d3q19;
    if (name == "d3q27") return LatticeKind::d3q27;
    throw std::invalid_argument("lattice " + std::string(name) + ": expected d3q19 or d3q27");
}

/// How the physical model's lattice carries a forward-peaked phase function (scene/truncation.hpp):
/// delta-M, the peak its directions cannot resolve moved into the unscattered beam, or none.
enum class Truncation { delta_m, none };

inline Truncation parse_truncation(std::string_view name) {
    if (name == "delta-m") return Truncation::delta_m;
    if (name == "none") return Truncation::none;
    throw std::invalid_argument("truncation " + std::string(name) + ": expected delta-m or none");
}

/// What the scattered light's lattice stores its populations in: float, or IEEE half (2 bytes,
/// computed in float; the CPU kernels of the physical model).
enum class Storage { float32, float16 };

constexpr std::string_view token(Storage s) { return s == Storage::float16 ? "half" : "float"; }

inline Storage parse_storage(std::string_view name) {
    if (name == "float") return Storage::float32;
    if (name == "half") return Storage::float16;
    throw std::invalid_argument("storage " + std::string(name) + ": expected float or half");
}

struct Scene {
    Extents extents{128, 128, 128};
    double voxel_size = 1.0;  ///< world length of one site, for output files and the camera
    Medium medium;
    std::optional<DensityField<float>> density;  ///< none: density 1 everywhere
    Sun sun;
    double sky = 0.0;                             ///< isotropic sky radiance entering every face
    LatticeKind lattice = LatticeKind::d3q19;     ///< D3Q27 for the physical model only (scene/kernel.hpp)
    Truncation truncation = Truncation::delta_m;  ///< the physical model's; the seed's model has none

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
        medium.require_voxel_thickness(voxel_size);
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
