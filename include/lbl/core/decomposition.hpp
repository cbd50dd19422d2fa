#pragma once
// A block decomposition of a lattice over ranks: the geometry alone (core/domain.hpp
// joins the blocks; lbl/mpi runs them over MPI ranks).
//
// The ranks form a grid of dims[0] x dims[1] x dims[2] blocks; along an axis of
// n sites split in d, block k owns the sites [k n / d, (k + 1) n / d), so the
// blocks differ by one site at most. Each rank's lattice is its block plus a
// halo of one site on every side that has a neighbouring block: there the
// neighbour's light is copied in after each step, and the rank's step reads it
// as it would read its own. A periodic axis is not split (its wrap stays in one
// rank's lattice), nor is an axis of one site.
#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "lbl/core/extents.hpp"

namespace lbl {

/// The grid of blocks for `ranks` ranks: every factorisation d0 d1 d2 = ranks whose axes can be
/// split (not periodic, at least d sites each) is weighed by the halo it exchanges, the sum over
/// the cut planes of their areas; the least wins, ties going to splitting z first (rows along x
/// stay whole, as the SIMD steps and the sweeps want them). `fixed` entries above 0 are kept.
inline std::array<int, 3> choose_dims(int ranks, const Extents& e, const Boundaries& b,
                                      std::array<int, 3> fixed = {0, 0, 0}) {
    if (ranks < 1) throw std::invalid_argument("a decomposition over " + std::to_string(ranks) + " ranks");
    auto splittable = [&](int a) { return !b.is_periodic(a) && e[a] > 1; };
    for (int a = 0; a < 3; ++a) {
        if (fixed[a] < 0)
            throw std::invalid_argument("blocks along axis " + std::to_string(a) + ": " + std::to_string(fixed[a]));
        if (fixed[a] > 1 && !splittable(a))
            throw std::invalid_argument("axis " + std::to_string(a) +
                                        (b.is_periodic(a) ? " is periodic" : " has one site") +
                                        ": it is not split over ranks");
        if (fixed[a] > e[a])
            throw std::invalid_argument(std::to_string(fixed[a]) + " blocks along axis " + std::to_string(a) + " of " +
                                        std::to_string(e[a]) + " sites");
    }
    std::array<int, 3> best{0, 0, 0};
    double best_halo = std::numeric_limits<double>::infinity();
    const std::array<double, 3> area{double(e.ny) * double(e.nz), double(e.nx) * double(e.nz),
                                     double(e.nx) * double(e.ny)};
    for (int dz = 1; dz <= ranks; ++dz)
        for (int dy = 1; dy <= ranks / dz; ++dy) {
            if (ranks % (dz * dy) != 0) continue;
            const std::array<int, 3> d{ranks / (dz * dy), dy, dz};
            bool ok = true;
            for (int a = 0; a < 3; ++a) {
                if (fixed[a] > 0 && d[a] != fixed[a]) ok = false;
                if (d[a] > 1 && (!splittable(a) || d[a] > e[a])) ok = false;
            }
            if (!ok) continue;
            double halo = 0.0;
            for (int a = 0; a < 3; ++a) halo += double(d[a] - 1) * area[a];
            if (halo < best_halo || (halo == best_halo && std::tie(d[2], d[1]) > std::tie(best[2], best[1]))) {
                best_halo = halo;
                best = d;
            }
        }
    if (best[0] == 0)
        throw std::invalid_argument("no block decomposition of a " + std::to_string(e.nx) + " x " +
                                    std::to_string(e.ny) + " x " + std::to_string(e.nz) + " lattice over " +
                                    std::to_string(ranks) +
                                    " ranks (periodic axes and axes of fewer sites than "
                                    "blocks are not split)");
    return best;
}

/// One rank's part of the lattice.
struct Block {
    Extents global;         ///< the whole lattice
    Boundaries boundaries;  ///< the whole lattice's
    std::array<int, 3> dims{1, 1, 1};
    std::array<int, 3> coords{0, 0, 0};
    std::array<long long, 3> begin{0, 0, 0}, end{0, 0, 0};  ///< owned sites, global coordinates
    std::array<std::array<bool, 2>, 3> halo{};              ///< [axis][low, high]: a neighbour there

    Block() = default;
    Block(const Extents& whole, const Boundaries& b, const std::array<int, 3>& grid, const std::array<int, 3>& at)
        : global(whole), boundaries(b), dims(grid), coords(at) {
        for (int a = 0; a < 3; ++a) {
            if (dims[a] < 1 || coords[a] < 0 || coords[a] >= dims[a])
                throw std::invalid_argument("block " + std::to_string(coords[a]) + " of " + std::to_string(dims[a]) +
                                            " along axis " + std::to_string(a));
            if (dims[a] > 1 && (b.is_periodic(a) || dims[a] > whole[a]))
                throw std::invalid_argument("axis " + std::to_string(a) + " cannot be split in " +
                                            std::to_string(dims[a]));
            begin[a] = whole[a] * coords[a] / dims[a];
            end[a] = whole[a] * (coords[a] + 1) / dims[a];
            halo[a] = {coords[a] > 0, coords[a] + 1 < dims[a]};
        }
    }
    /// Owned sites along an axis.
    [[nodiscard]] long long owned(int a) const { return end[a] - begin[a]; }
    [[nodiscard]] Extents owned_extents() const { return {owned(0), owned(1), owned(2)}; }
    /// The rank's lattice: owned sites and halos.
    [[nodiscard]] Extents local() const {
        return {owned(0) + halo[0][0] + halo[0][1], owned(1) + halo[1][0] + halo[1][1],
                owned(2) + halo[2][0] + halo[2][1]};
    }
    /// The owned sites.
    [[nodiscard]] Region owned_region() const { return {begin, end}; }
    /// The owned sites grown by `width` on every side that has a neighbour (width 1: the local
    /// lattice), cut at the whole lattice's faces: a side without a neighbour is a face of the
    /// whole lattice (or of a periodic axis that is not split), where Region::grown stops.
    [[nodiscard]] Region grown(long long width) const { return owned_region().grown(width, global); }
    /// The global coordinate of the local lattice's site 0 along an axis.
    [[nodiscard]] long long origin(int a) const { return begin[a] - (halo[a][0] ? 1 : 0); }
    /// The local lattice's site of a global site in it.
    [[nodiscard]] std::size_t local_site(long long x, long long y, long long z) const {
        return local().site(x - origin(0), y - origin(1), z - origin(2));
    }
    /// The local lattice's boundaries: open where a halo is (its outer face only ever feeds the
    /// halo, which the exchange overwrites), else the whole lattice's.
    [[nodiscard]] Boundaries local_boundaries() const {
        Boundaries b = boundaries;
        for (int a = 0; a < 3; ++a)
            if (dims[a] > 1) b.axis[std::size_t(a)] = BoundaryKind::open;
        return b;
    }
};

/// Sites of a local lattice in a plane normal to axis a.
inline std::size_t plane_sites(const Extents& e, int a) { return e.sites() / std::size_t(e[a]); }

/// Per axis and face (0 low, 1 high), the directions whose velocity crosses it out of a block.
using CrossingDirections = std::array<std::array<std::vector<int>, 2>, 3>;
inline CrossingDirections crossing_directions(std::span<const std::array<int, 3>> velocities) {
    CrossingDirections crossing;
    for (std::size_t a = 0; a < 3; ++a)
        for (std::size_t i = 0; i < velocities.size(); ++i) {
            if (velocities[i][a] < 0) crossing[a][0].push_back(int(i));
            if (velocities[i][a] > 0) crossing[a][1].push_back(int(i));
        }
    return crossing;
}

/// The values of the sites a part owns, in its owned extents' order, of a field on its local lattice.
inline void owned_part(const Block& b, const std::vector<float>& local, std::vector<float>& out) {
    const Extents o = b.owned_extents();
    out.resize(o.sites());
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y) {
            const std::size_t from = b.local_site(b.begin[0], y + b.begin[1], z + b.begin[2]);
            std::copy_n(local.begin() + std::ptrdiff_t(from), o.nx, out.begin() + std::ptrdiff_t(o.site(0, y, z)));
        }
}

}  // namespace lbl
