#pragma once
// Lattice size and per-axis boundary kind.
#include <algorithm>
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "lbl/core/validate.hpp"

namespace lbl {

struct Extents {
    long long nx = 1, ny = 1, nz = 1;

    [[nodiscard]] std::size_t sites() const {
        return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
    }
    /// The site count in double: what a memory estimate multiplies, exact below 2^53 and past
    /// 64 bits too (where sites() wraps).
    [[nodiscard]] double site_count() const { return double(nx) * double(ny) * double(nz); }
    [[nodiscard]] long long operator[](int axis) const { return axis == 0 ? nx : axis == 1 ? ny : nz; }
    [[nodiscard]] std::size_t site(long long x, long long y, long long z) const {
        return static_cast<std::size_t>((z * ny + y) * nx + x);
    }
    void validate() const {
        require_positive("nx", nx);
        require_positive("ny", ny);
        require_positive("nz", nz);
        constexpr long long limit = 1LL << 40;
        if (nx > limit / ny / nz)
            throw std::invalid_argument("lattice " + std::to_string(nx) + " x " + std::to_string(ny) + " x " +
                                        std::to_string(nz) + " has more than 2^40 sites");
    }
};

/// periodic: what leaves one face enters the opposite one.
/// open: what leaves is lost; what enters is the lattice's inflow for that direction.
enum class BoundaryKind { periodic, open };

struct Boundaries {
    std::array<BoundaryKind, 3> axis{BoundaryKind::periodic, BoundaryKind::periodic, BoundaryKind::periodic};

    static Boundaries periodic() { return {}; }
    static Boundaries open() { return {{BoundaryKind::open, BoundaryKind::open, BoundaryKind::open}}; }
    [[nodiscard]] bool is_periodic(int a) const { return axis[a] == BoundaryKind::periodic; }
};

namespace detail {

/// s on a periodic axis of n sites, in [0, n).
constexpr long long wrap(long long s, long long n) { return ((s % n) + n) % n; }

}  // namespace detail

/// A box of sites [begin, end) in a lattice's coordinates, and its own site order (x fastest).
struct Region {
    std::array<long long, 3> begin{0, 0, 0}, end{0, 0, 0};

    [[nodiscard]] static Region whole(const Extents& e) { return {{0, 0, 0}, {e.nx, e.ny, e.nz}}; }
    [[nodiscard]] Extents extents() const { return {end[0] - begin[0], end[1] - begin[1], end[2] - begin[2]}; }
    [[nodiscard]] bool contains(long long x, long long y, long long z) const {
        return x >= begin[0] && x < end[0] && y >= begin[1] && y < end[1] && z >= begin[2] && z < end[2];
    }
    /// The region's site of a lattice site it contains.
    [[nodiscard]] std::size_t site(long long x, long long y, long long z) const {
        return extents().site(x - begin[0], y - begin[1], z - begin[2]);
    }
    /// Grown by `width` on every side, cut at the faces of a lattice of extents e.
    [[nodiscard]] Region grown(long long width, const Extents& e) const {
        Region r = *this;
        for (int a = 0; a < 3; ++a) {
            r.begin[std::size_t(a)] = std::max(0LL, begin[std::size_t(a)] - width);
            r.end[std::size_t(a)] = std::min(e[a], end[std::size_t(a)] + width);
        }
        return r;
    }
};

/// Calls f(site) for the sites of the plane at index `plane` normal to `axis`, in site order
/// (what a halo exchange over ranks copies).
template <class F>
void for_each_in_plane(const Extents& e, int axis, long long plane, F&& f) {
    std::array<long long, 3> lo{0, 0, 0}, hi{e.nx, e.ny, e.nz};
    lo[std::size_t(axis)] = plane;
    hi[std::size_t(axis)] = plane + 1;
    for (long long z = lo[2]; z < hi[2]; ++z)
        for (long long y = lo[1]; y < hi[1]; ++y)
            for (long long x = lo[0]; x < hi[0]; ++x) f(e.site(x, y, z));
}

}  // namespace lbl
