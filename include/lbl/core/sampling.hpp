#pragma once
// Fields on a lattice's cell-centred sites, looked up between them: what the
// sun's march (scene/sun_march.hpp), the renderer and the Monte Carlo reference
// read the density and the light with.
//
// Geometry, in lattice units (one unit = one voxel): site (x, y, z) has its
// centre at (x + 0.5, y + 0.5, z + 0.5); the volume is the box [0, n] per axis.
// Fields are interpolated trilinearly between site centres, clamped to the
// outermost centres inside the box and zero outside it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"

namespace lbl {

/// Refuses a lattice box that is not one: invalid extents, or a voxel size not in (0, inf).
inline void require_lattice_box(const Extents& e, double voxel_size) {
    e.validate();
    require_in_range("voxel_size", voxel_size, Range{0.0, infinity, Bound::open, Bound::open});
}

/// Refuses a density field (nullptr: none, density 1) with a value outside [0, 1], naming its site.
inline void require_unit_density(const Extents& e, const float* density) {
    if (!density) return;
    for (std::size_t i = 0; i < e.sites(); ++i) {
        const float v = density[i];
        if (v >= 0.0f && v <= 1.0f) continue;
        const auto s = static_cast<long long>(i);
        std::ostringstream m;
        m << "density at site (" << s % e.nx << ", " << s / e.nx % e.ny << ", " << s / e.nx / e.ny << ") = " << v
          << (std::isnan(v) ? " is not a number; the valid range is [0, 1]" : " is outside the valid range [0, 1]");
        throw std::invalid_argument(m.str());
    }
}

/// The two site indices around continuous coordinate u along an axis of n
/// cell-centred sites, and the weight of the upper one; clamped at the ends.
struct AxisLerp {
    long long lo, hi;
    double f;
};
inline AxisLerp axis_lerp(double u, long long n) {
    const double c = u - 0.5;
    const double fl = std::floor(c);
    const auto i = static_cast<long long>(fl);
    if (i < 0) return {0, 0, 0.0};
    if (i >= n - 1) return {n - 1, n - 1, 0.0};
    return {i, i + 1, c - fl};
}

/// Trilinear weights at one point, shared by every field looked up there.
struct TrilinearStencil {
    std::array<std::size_t, 8> site;
    std::array<double, 8> weight;

    TrilinearStencil(const Extents& e, const Eigen::Vector3d& p) {
        const AxisLerp x = axis_lerp(p.x(), e.nx), y = axis_lerp(p.y(), e.ny), z = axis_lerp(p.z(), e.nz);
        const std::size_t base = e.site(x.lo, y.lo, z.lo);
        const auto dx = static_cast<std::size_t>(x.hi - x.lo);
        const auto dy = static_cast<std::size_t>((y.hi - y.lo) * e.nx);
        const auto dz = static_cast<std::size_t>((z.hi - z.lo) * e.nx * e.ny);
        site = {base,      base + dx,      base + dy,      base + dx + dy,
                base + dz, base + dx + dz, base + dy + dz, base + dx + dy + dz};
        const double wy[2] = {1 - y.f, y.f}, wz[2] = {1 - z.f, z.f};
        for (int k = 0; k < 4; ++k) {
            const double wyz = wy[k & 1] * wz[k >> 1];
            weight[2 * k] = (1 - x.f) * wyz;
            weight[2 * k + 1] = x.f * wyz;
        }
    }
    [[nodiscard]] double operator()(const float* field) const {
        double v = 0;
        for (int k = 0; k < 8; ++k) v += weight[k] * double(field[site[k]]);
        return v;
    }
};

/// Whether a point lies in the box of a lattice of extents e.
inline bool inside_box(const Extents& e, const Eigen::Vector3d& p) {
    return p.x() >= 0 && p.y() >= 0 && p.z() >= 0 && p.x() <= double(e.nx) && p.y() <= double(e.ny) &&
           p.z() <= double(e.nz);
}

inline Eigen::Vector3d box_size(const Extents& e) { return {double(e.nx), double(e.ny), double(e.nz)}; }

/// Where a ray meets the box [lo, hi]: the entry and exit parameters (entry > exit: a miss).
inline std::array<double, 2> box_span(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                                      const Eigen::Vector3d& hi) {
    double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0) {
            if (o[a] < lo[a] || o[a] > hi[a]) return {1.0, 0.0};
            continue;
        }
        const double inv = 1.0 / d[a];
        double ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    return {t0, t1};
}

/// The density over a region of a lattice (a part's block and the sites around it), in the
/// region's site order.
struct DensityPart {
    Region region;
    const float* values = nullptr;

    [[nodiscard]] double operator()(long long x, long long y, long long z) const {
        return double(values[region.site(x, y, z)]);
    }
};

/// Blocks of block^3 sites with no density that any point inside them could
/// interpolate from: a march jumps over them.
struct EmptySpace {
    static constexpr long long block = 8;
    long long bx = 0, by = 0, bz = 0;
    std::vector<unsigned char> occupied;  ///< per block; empty means the whole volume is occupied

    /// Of a density field of extents e (nullptr: density 1 everywhere, nothing empty).
    EmptySpace(const Extents& e, const float* density) {
        if (!density) return;
        bx = (e.nx + block - 1) / block, by = (e.ny + block - 1) / block, bz = (e.nz + block - 1) / block;
        occupied.assign(static_cast<std::size_t>(bx * by * bz), 0);
        // A point in a block reads sites one beyond its faces: a site with density
        // marks every block that holds it or one of its neighbours.
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) {
                    if (!(density[e.site(x, y, z)] > 0.0f)) continue;
                    auto first = [](long long i) { return std::max(0LL, (i - 1) / block); };
                    auto last = [](long long i, long long count) { return std::min(count - 1, (i + 1) / block); };
                    for (long long cz = first(z); cz <= last(z, bz); ++cz)
                        for (long long cy = first(y); cy <= last(y, by); ++cy)
                            for (long long cx = first(x); cx <= last(x, bx); ++cx)
                                occupied[static_cast<std::size_t>((cz * by + cy) * bx + cx)] = 1;
                }
    }

    /// Whether a lookup at some point of positive density can read site (x, y, z).
    /// Such a lookup reads sites within one of a site with density, and the
    /// blocks of all those are marked occupied: the site's own block tells.
    [[nodiscard]] bool near_density(long long x, long long y, long long z) const {
        return occupied.empty() || occupied[static_cast<std::size_t>(((z / block) * by + y / block) * bx + x / block)];
    }

    /// The parameter where the ray leaves p's block if that block is empty, else a negative value.
    [[nodiscard]] double empty_block_exit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t,
                                          const Eigen::Vector3d& p) const {
        if (occupied.empty()) return -1;
        const long long cx = std::clamp(static_cast<long long>(p.x()) / block, 0LL, bx - 1);
        const long long cy = std::clamp(static_cast<long long>(p.y()) / block, 0LL, by - 1);
        const long long cz = std::clamp(static_cast<long long>(p.z()) / block, 0LL, bz - 1);
        if (occupied[static_cast<std::size_t>((cz * by + cy) * bx + cx)]) return -1;
        const Eigen::Vector3d lo = Eigen::Vector3d(double(cx), double(cy), double(cz)) * double(block);
        const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(double(block));
        return std::max(t, box_span(o, d, lo, hi)[1]);
    }
};

}  // namespace lbl
