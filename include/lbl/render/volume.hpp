#pragma once
// The renderer's input: a lattice's cell-centred volume (core/sampling.hpp gives
// its geometry and lookups) with its density and the lattice's light, whole or
// one part of a lattice split over a Domain's parts.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/decomposition.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/sampling.hpp"

namespace lbl::render {

/// The lattice's light by direction: per site, the share of its light density each direction carries.
struct AngularLight {
    std::vector<std::array<int, 3>> velocities;  ///< the lattice's c_i (the rest direction: 0)
    std::vector<double> weights;                 ///< the directions' quadrature weights on the sphere
    const float* values = nullptr;               ///< site-major: q values per site, summing to its light density
};

/// Where a volume's fields are one part of a larger lattice's (sort-last rendering over a Domain's
/// parts, renderer.hpp): they cover the sites from `region_begin` on of the lattice `whole`, and
/// the part's samples are those over the sites [owned_begin, owned_end).
struct VolumePart {
    Extents whole;
    std::array<long long, 3> region_begin{0, 0, 0}, owned_begin{0, 0, 0}, owned_end{0, 0, 0};

    /// The part of a block's local lattice (Block::local()): its owned sites, halos around them.
    [[nodiscard]] static VolumePart of(const Block& b) {
        VolumePart part;
        part.whole = b.global;
        for (std::size_t a = 0; a < 3; ++a) {
            part.region_begin[a] = b.origin(int(a));
            part.owned_begin[a] = b.begin[a];
            part.owned_end[a] = b.end[a];
        }
        return part;
    }
    /// Whether the sample at p (the whole lattice's units) is this part's: the site under it is.
    [[nodiscard]] bool owns(const Eigen::Vector3d& p) const {
        for (int a = 0; a < 3; ++a) {
            const long long i = std::clamp(static_cast<long long>(std::floor(p[a])), 0LL, whole[a] - 1);
            if (i < owned_begin[std::size_t(a)] || i >= owned_end[std::size_t(a)]) return false;
        }
        return true;
    }
    [[nodiscard]] Eigen::Vector3d origin() const {
        return {double(region_begin[0]), double(region_begin[1]), double(region_begin[2])};
    }
};

struct Volume {
    Extents extents;
    double voxel_size = 1;                     ///< world length of one lattice unit
    const float* density = nullptr;            ///< per site in [0, 1]; nullptr: density 1 in the whole box
    const float* lattice_light = nullptr;      ///< per site light density from the lattice solver; nullptr: none
    const float* sun_transmittance = nullptr;  ///< optional precomputed scene::sun_transmittance
    const AngularLight* angular = nullptr;     ///< the same light by direction, for an anisotropic lattice phase
    const VolumePart* part = nullptr;          ///< set: the fields are this part of a larger lattice

    void validate() const {
        require_lattice_box(extents, voxel_size);
        require_unit_density(extents, density);
    }
};

}  // namespace lbl::render
