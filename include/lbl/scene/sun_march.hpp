#pragma once
// The sun's transmittance at every site: exp(-optical depth) from the site's
// centre to the box towards the sun, for the lighting's first-collision source
// (lighting.hpp) and the renderer's single scattering.
//
// Each site marches towards the sun in steps from one centre plane to the next
// along the axis the sunlight mostly follows, where trilinear density is
// bilinear in the plane, and sums the trapezoids between those points, and a
// last one to where the ray leaves the box: exact for a homogeneous box and for
// media layered along that axis, second order otherwise. Empty blocks are jumped
// over (their points read density 0), and a march ends once the optical depth
// passes 30 (T < 1e-13). The medium's coefficients are taken per voxel length.
//
// Over the parts of a Domain each trapezoid is summed by the part that owns its
// far point (the site under it), which reads the density within two sites of its
// block: the near point lies one plane back and at most one site sideways. A
// part sums the trapezoids of every site's ray in its block and each site's owner
// adds them up (Domain::sum_into); one process owns every point. A part cannot
// know the depth in front of it, so over several parts only its own trapezoids
// end at the opaque depth and its last trapezoid is always added; one process
// ends the ray there.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/domain.hpp"
#include "lbl/core/sampling.hpp"
#include "lbl/scene/medium.hpp"
#include "lbl/scene/sun.hpp"

namespace lbl::scene {

/// One part's share of every ray's march towards the sun.
class SunMarch {
public:
    /// `density` covers `mine` and two sites around it; `sigma_t` is per voxel length.
    SunMarch(const Block& mine, const DensityPart& density, double sigma_t, const Eigen::Vector3d& to_sun,
             bool whole_ray)
        : e_(mine.global),
          mine_(mine),
          density_(density),
          sigma_t_(sigma_t),
          to_sun_(to_sun),
          whole_ray_(whole_ray),
          empty_(density.region.extents(), density.values) {
        for (int k = 1; k < 3; ++k)
            if (std::abs(to_sun[k]) > std::abs(to_sun[a_])) a_ = k;
        b_ = (a_ + 1) % 3, c_ = (a_ + 2) % 3;
        step_ = to_sun[a_] > 0 ? 1 : -1;
        t_slice_ = 1.0 / std::abs(to_sun[a_]);
        size_ = box_size(e_);
        for (int k = 0; k < 3; ++k) origin_[k] = double(density.region.begin[std::size_t(k)]);
        const Extents r = density.region.extents();
        const std::array<long long, 3> stride{1, r.nx, r.nx * r.ny};
        for (int k = 0; k < 3; ++k) stride_[std::size_t(k)] = stride[std::size_t(k)];
        offset_ = 0;
        for (std::size_t k = 0; k < 3; ++k) offset_ -= density.region.begin[k] * stride_[k];
        const Region need = mine.grown(2);
        for (int k = 0; k < 3; ++k)
            if (need.begin[std::size_t(k)] < density.region.begin[std::size_t(k)] ||
                need.end[std::size_t(k)] > density.region.end[std::size_t(k)])
                throw std::invalid_argument("the sun's march over parts reads the density two sites around the block");
    }

    /// The optical depth (in voxel lengths times density) of the ray from site (x, y, z) towards
    /// the sun, the part of it whose points this part owns.
    [[nodiscard]] double part(long long x, long long y, long long z) const {
        const Eigen::Vector3d centre{double(x) + 0.5, double(y) + 0.5, double(z) + 0.5};
        double t_exit = std::numeric_limits<double>::infinity();
        for (int k = 0; k < 3; ++k)
            if (to_sun_[k] != 0)
                t_exit = std::min(t_exit, ((to_sun_[k] > 0 ? size_[k] : 0.0) - centre[k]) / to_sun_[k]);
        // The points j = 1 .. last lie before the exit: double(j) t_slice < t_exit.
        auto before_exit = [&](long long j) { return double(j) * t_slice_ < t_exit; };
        auto last = static_cast<long long>(std::max(0.0, std::ceil(t_exit / t_slice_)));
        while (last > 0 && !before_exit(last)) --last;
        while (before_exit(last + 1)) ++last;
        const long long own = a_ == 0 ? x : a_ == 1 ? y : z;
        auto point = [&](long long j) -> Eigen::Vector3d {
            const double t = double(j) * t_slice_;
            return centre + t * to_sun_;
        };
        auto density_before = [&](long long j) {  // at point j, the site itself for j = 0
            return j == 0 ? density_(x, y, z) : plane_density(own + step_ * j, point(j));
        };
        double depth = 0.0;
        // The points whose plane is in the block along a, then those over the block sideways.
        const long long lo_a = mine_.begin[std::size_t(a_)], hi_a = mine_.end[std::size_t(a_)] - 1;
        long long j0 = std::max(1LL, step_ > 0 ? lo_a - own : own - hi_a);
        long long j1 = std::min(last, step_ > 0 ? hi_a - own : own - lo_a);
        for (const int k : {b_, c_}) {
            if (j0 > j1) break;
            if (mine_.begin[std::size_t(k)] == 0 && mine_.end[std::size_t(k)] == e_[k]) continue;  // every point's
            const auto [first, after] = owned_span(k, j0, j1, point);
            j0 = first, j1 = after - 1;
        }
        constexpr double opaque = 30;  // exp(-30) ~ 1e-13: the rest changes nothing a float shows
        bool at_last = false;          // rho is the density at point `last`: the march reached it
        double rho = 0.0;
        if (j0 <= j1) {
            rho = density_before(j0 - 1);
            long long j = j0;
            for (; j <= j1; ++j) {
                if (j > j0) {
                    // Empty blocks are jumped over: their points read density 0.
                    const double t = double(j - 1) * t_slice_;
                    const double t_block = empty_.empty_block_exit(centre - origin_, to_sun_, t,
                                                                   point(j - 1) - origin_);
                    if (t_block >= 0) {
                        // Empty to where the ray leaves the box: the last trapezoid reads 0 as well.
                        if (t_block >= t_exit) return depth;
                        const auto inside = static_cast<long long>(std::floor(t_block / t_slice_));
                        if (inside >= j1) break;
                        if (inside > j - 1) {
                            j = inside;  // the loop's ++j: point inside + 1 next, from density 0
                            rho = 0;
                            continue;
                        }
                    }
                }
                if (sigma_t_ * depth > opaque) break;
                const double next = plane_density(own + step_ * j, point(j));
                depth += 0.5 * (rho + next) * t_slice_;
                rho = next;
            }
            at_last = j > j1 && j1 == last;
        }
        if (whole_ray_ && sigma_t_ * depth > opaque) return depth;
        // The last trapezoid, to where the ray leaves the box (clamped: rounding must not put the
        // exit point outside, where density reads 0).
        const Eigen::Vector3d exit = (centre + t_exit * to_sun_).cwiseMax(0.0).cwiseMin(size_);
        if (owns(exit))
            depth += 0.5 * ((at_last ? rho : density_before(last)) + trilinear(exit)) *
                     (t_exit - double(last) * t_slice_);
        return depth;
    }

private:
    /// The site index under a coordinate along axis k, as the owner is found.
    [[nodiscard]] long long under(int k, double p) const {
        return std::clamp(static_cast<long long>(std::floor(p)), 0LL, e_[k] - 1);
    }
    [[nodiscard]] bool owns(const Eigen::Vector3d& p) const {
        for (int k = 0; k < 3; ++k) {
            const long long i = under(k, p[k]);
            if (i < mine_.begin[std::size_t(k)] || i >= mine_.end[std::size_t(k)]) return false;
        }
        return true;
    }
    /// [first, after) of the points j0 .. j1 whose site along axis k is this part's: the points
    /// move monotonically along k, so they are one run.
    template <class Point>
    [[nodiscard]] std::array<long long, 2> owned_span(int k, long long j0, long long j1, const Point& point) const {
        const long long lo = mine_.begin[std::size_t(k)], hi = mine_.end[std::size_t(k)];
        const bool rising = to_sun_[k] >= 0;
        // The first j of j0 .. j1 + 1 where `past` holds (`past` turns true once and stays true).
        auto first_where = [&](auto past) {
            long long l = j0, h = j1 + 1;
            while (l < h) {
                const long long m = l + (h - l) / 2;
                if (past(under(k, point(m)[k]))) h = m;
                else l = m + 1;
            }
            return l;
        };
        if (rising)
            return {first_where([&](long long i) { return i >= lo; }),
                    first_where([&](long long i) { return i >= hi; })};
        return {first_where([&](long long i) { return i < hi; }), first_where([&](long long i) { return i < lo; })};
    }
    /// Trilinear density on the centre plane `plane` of axis a: bilinear over 4 sites.
    [[nodiscard]] double plane_density(long long plane, const Eigen::Vector3d& p) const {
        const AxisLerp lb = axis_lerp(p[b_], e_[b_]), lc = axis_lerp(p[c_], e_[c_]);
        const float* base = density_.values + offset_ + plane * stride_[std::size_t(a_)];
        const long long sb = stride_[std::size_t(b_)], sc = stride_[std::size_t(c_)];
        auto at = [&](long long ib, long long ic) { return double(base[ib * sb + ic * sc]); };
        return (1 - lc.f) * ((1 - lb.f) * at(lb.lo, lc.lo) + lb.f * at(lb.hi, lc.lo)) +
               lc.f * ((1 - lb.f) * at(lb.lo, lc.hi) + lb.f * at(lb.hi, lc.hi));
    }
    [[nodiscard]] double trilinear(const Eigen::Vector3d& p) const {
        if (!inside_box(e_, p)) return 0.0;
        return TrilinearStencil(density_.region.extents(), p - origin_)(density_.values);
    }

    Extents e_;
    Block mine_;
    DensityPart density_;
    double sigma_t_;
    Eigen::Vector3d to_sun_, size_, origin_;
    bool whole_ray_;
    EmptySpace empty_;
    std::array<long long, 3> stride_{};  ///< of the density's region, and its site 0's offset from the lattice's
    long long offset_ = 0;
    int a_ = 0, b_ = 1, c_ = 2;
    long long step_ = 1;
    double t_slice_ = 1.0;
};

/// exp(-optical depth) from each site this part owns (its owned extents' order) to the box towards
/// the sun. `density` covers the block and two sites around it (Block::grown(2)); nullptr: a
/// homogeneous medium. With `only_near_density` (what the renderer reads) the sites no lookup of
/// positive density reads are left at 1 and cost nothing. The medium's coefficients are per voxel
/// length `voxel_size`.
[[nodiscard]] inline std::vector<float> sun_transmittance(const Domain& domain, const DensityPart* density,
                                                          const Medium& medium, const Sun& sun, double voxel_size,
                                                          bool only_near_density = false) {
    const Block& mine = domain.block();
    require_lattice_box(mine.global, voxel_size);
    medium.validate();
    const VoxelCoefficients per_voxel = medium.per_voxel(voxel_size);
    per_voxel.validate();
    sun.validate();
    const double sigma_t = per_voxel.sigma_t;
    const Eigen::Vector3d to_sun = -sun.unit_vector();
    const Extents owned = mine.owned_extents();
    std::vector<float> transmittance(owned.sites());
    auto for_sites = [](const Block& b, auto&& f) {
        const Extents o = b.owned_extents();
#pragma omp parallel for collapse(2) schedule(dynamic, 4)
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x) f(o.site(x, y, z), b.begin[0] + x, b.begin[1] + y, b.begin[2] + z);
    };
    if (!density) {  // no march: the depth is the distance to the box
        const Eigen::Vector3d size = box_size(mine.global);
        for_sites(mine, [&](std::size_t s, long long x, long long y, long long z) {
            const Eigen::Vector3d centre{double(x) + 0.5, double(y) + 0.5, double(z) + 0.5};
            double t_exit = std::numeric_limits<double>::infinity();
            for (int k = 0; k < 3; ++k)
                if (to_sun[k] != 0)
                    t_exit = std::min(t_exit, ((to_sun[k] > 0 ? size[k] : 0.0) - centre[k]) / to_sun[k]);
            transmittance[s] = static_cast<float>(std::exp(-sigma_t * t_exit));
        });
        return transmittance;
    }
    const SunMarch march(mine, *density, sigma_t, to_sun, domain.whole());
    // Which of a block's sites a lookup of positive density reads, as its owner's density tells.
    auto near_of = [&](const Block& b) {
        std::vector<unsigned char> near(b.owned_extents().sites(), 1);
        if (!only_near_density) return near;
        const EmptySpace empty(density->region.extents(), density->values);
        const std::array<long long, 3>& r = density->region.begin;
        for_sites(b, [&](std::size_t s, long long x, long long y, long long z) {
            near[s] = empty.near_density(x - r[0], y - r[1], z - r[2]);
        });
        return near;
    };
    const std::vector<unsigned char> mine_near = near_of(mine);
    if (domain.whole()) {
        for_sites(mine, [&](std::size_t s, long long x, long long y, long long z) {
            transmittance[s] = mine_near[s] ? static_cast<float>(std::exp(-sigma_t * march.part(x, y, z))) : 1.0f;
        });
        return transmittance;
    }
    std::vector<double> part, depth;
    std::vector<unsigned char> needed;
    for (int other = 0; other < domain.parts(); ++other) {
        const Block theirs = domain.block_of(other);
        const std::size_t sites = theirs.owned_extents().sites();
        needed = other == domain.part() ? mine_near : std::vector<unsigned char>(sites);
        domain.broadcast(other, needed);  // the part whose sites they are says which are read
        part.assign(sites, 0.0);
        for_sites(theirs, [&](std::size_t s, long long x, long long y, long long z) {
            if (needed[s]) part[s] = march.part(x, y, z);
        });
        if (other == domain.part()) depth.assign(sites, 0.0);
        domain.sum_into(other, part, depth);
    }
    for (std::size_t s = 0; s < depth.size(); ++s)
        transmittance[s] = mine_near[s] ? static_cast<float>(std::exp(-sigma_t * depth[s])) : 1.0f;
    return transmittance;
}

/// The sun's transmittance at every site of a lattice in one process, of density `density` over
/// it (nullptr: density 1 in the whole box), checked to lie in [0, 1].
[[nodiscard]] inline std::vector<float> sun_transmittance(const Extents& extents, const float* density,
                                                          const Medium& medium, const Sun& sun, double voxel_size,
                                                          bool only_near_density = false) {
    require_lattice_box(extents, voxel_size);
    require_unit_density(extents, density);
    const OneProcess one(extents);
    const DensityPart whole{Region::whole(extents), density};
    return sun_transmittance(one, density ? &whole : nullptr, medium, sun, voxel_size, only_near_density);
}

}  // namespace lbl::scene
