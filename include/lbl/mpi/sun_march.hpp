#pragma once
// The sun's transmittance over ranks: render::sun_transmittance_grid's march,
// each rank summing the parts of every ray that lie in its block.
//
// On one rank a site's optical depth towards the sun is a sum of trapezoids
// between the points where its ray crosses the centre planes of the axis the
// sunlight mostly follows, and a last one to the box (render/renderer.hpp).
// Over ranks each trapezoid is summed by the rank that owns its far point (the
// site under it), which reads the density within two sites of its block: the
// near point lies one plane back and at most one site sideways. A rank sums the
// trapezoids of every site's ray in its block and sends each rank the sums for
// its sites; that rank adds them. The trapezoids are one rank's; only the order
// of the additions differs, and a ray is not cut short where the optical depth
// passes 30 on its way through other blocks (where T < 1e-13).
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "lbl/mpi/distributed_lattice.hpp"
#include "lbl/render/renderer.hpp"

namespace lbl::mpi {

/// The density of a rank's part of the lattice: a Region of the whole lattice and its values.
struct DensityPart {
    Region region;
    const float* values = nullptr;

    [[nodiscard]] double operator()(long long x, long long y, long long z) const {
        return double(values[region.site(x, y, z)]);
    }
};

namespace detail {

/// One rank's share of every ray's march towards the sun.
class SunMarch {
public:
    SunMarch(const Block& mine, const DensityPart& density, double sigma_t, const Eigen::Vector3d& to_sun)
        : e_(mine.global), mine_(mine), density_(density), sigma_t_(sigma_t), to_sun_(to_sun),
          empty_(render::Volume{density.region.extents(), 1.0, density.values, nullptr, nullptr}) {
        for (int k = 1; k < 3; ++k)
            if (std::abs(to_sun[k]) > std::abs(to_sun[a_])) a_ = k;
        b_ = (a_ + 1) % 3, c_ = (a_ + 2) % 3;
        step_ = to_sun[a_] > 0 ? 1 : -1;
        t_slice_ = 1.0 / std::abs(to_sun[a_]);
        size_ = render::detail::box_size(e_);
        for (int k = 0; k < 3; ++k) origin_[k] = double(density.region.begin[std::size_t(k)]);
        const Region need = mine.grown(2);
        for (int k = 0; k < 3; ++k)
            if (need.begin[std::size_t(k)] < density.region.begin[std::size_t(k)] ||
                need.end[std::size_t(k)] > density.region.end[std::size_t(k)])
                throw std::invalid_argument("the sun's march over ranks reads the density two sites around the block");
    }

    /// The optical depth (in voxel lengths times density) of the ray from site (x, y, z) towards
    /// the sun, the part of it whose points this rank owns.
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
            const auto [first, after] = owned_span(k, j0, j1, point);
            j0 = first, j1 = after - 1;
        }
        if (j0 <= j1) {
            constexpr double opaque = 30;  // as one rank's march: exp(-30) ~ 1e-13
            double rho = density_before(j0 - 1);
            for (long long j = j0; j <= j1; ++j) {
                if (j > j0) {
                    // Empty blocks are jumped over as one rank does: their points read density 0.
                    const double t = double(j - 1) * t_slice_;
                    const double t_block = empty_.empty_block_exit(centre - origin_, to_sun_, t, point(j - 1) - origin_);
                    if (t_block >= 0) {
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
        }
        // The last trapezoid, to where the ray leaves the box (clamped as one rank clamps it).
        const Eigen::Vector3d exit = (centre + t_exit * to_sun_).cwiseMax(0.0).cwiseMin(size_);
        if (owns(exit)) depth += 0.5 * (density_before(last) + trilinear(exit)) * (t_exit - double(last) * t_slice_);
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
    /// [first, after) of the points j0 .. j1 whose site along axis k is this rank's: the points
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
        if (rising) return {first_where([&](long long i) { return i >= lo; }), first_where([&](long long i) { return i >= hi; })};
        return {first_where([&](long long i) { return i < hi; }), first_where([&](long long i) { return i < lo; })};
    }
    /// Trilinear density on the centre plane `plane` of axis a: bilinear over 4 sites (one rank's formula).
    [[nodiscard]] double plane_density(long long plane, const Eigen::Vector3d& p) const {
        const auto lb = render::detail::axis_lerp(p[b_], e_[b_]), lc = render::detail::axis_lerp(p[c_], e_[c_]);
        auto at = [&](long long ib, long long ic) {
            std::array<long long, 3> s{};
            s[std::size_t(a_)] = plane, s[std::size_t(b_)] = ib, s[std::size_t(c_)] = ic;
            return density_(s[0], s[1], s[2]);
        };
        return (1 - lc.f) * ((1 - lb.f) * at(lb.lo, lc.lo) + lb.f * at(lb.hi, lc.lo)) +
               lc.f * ((1 - lb.f) * at(lb.lo, lc.hi) + lb.f * at(lb.hi, lc.hi));
    }
    [[nodiscard]] double trilinear(const Eigen::Vector3d& p) const {
        if (!render::detail::inside_box(e_, p)) return 0.0;
        const Region& r = density_.region;
        return render::detail::Stencil(r.extents(), p - origin_)(density_.values);
    }

    Extents e_;
    Block mine_;
    DensityPart density_;
    double sigma_t_;
    Eigen::Vector3d to_sun_, size_, origin_;
    render::detail::EmptySpace empty_;
    int a_ = 0, b_ = 1, c_ = 2;
    long long step_ = 1;
    double t_slice_ = 1.0;
};

}  // namespace detail

/// Per site this rank owns, whether a lookup at a point of positive density can read it: a site
/// with density lies within one site.
inline std::vector<unsigned char> near_density(const Block& b, const DensityPart& density) {
    const Extents o = b.owned_extents();
    std::vector<unsigned char> near(o.sites(), 0);
#pragma omp parallel for collapse(2) schedule(static)
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y)
            for (long long x = 0; x < o.nx; ++x) {
                const std::array<long long, 3> at{x + b.begin[0], y + b.begin[1], z + b.begin[2]};
                std::array<long long, 3> lo{}, hi{};
                for (std::size_t a = 0; a < 3; ++a) {
                    lo[a] = std::max(0LL, at[a] - 1);
                    hi[a] = std::min(b.global[int(a)] - 1, at[a] + 1);
                }
                bool found = false;
                for (long long k = lo[2]; k <= hi[2] && !found; ++k)
                    for (long long j = lo[1]; j <= hi[1] && !found; ++j)
                        for (long long i = lo[0]; i <= hi[0] && !found; ++i) found = density(i, j, k) > 0.0;
                near[o.site(x, y, z)] = found;
            }
    return near;
}

/// exp(-optical depth) from each site this rank owns (its owned extents' order) to the box towards
/// the sun, as render::sun_transmittance_grid gives it on one rank. `density` covers the block and
/// two sites around it (Block::grown(2)); no density: a homogeneous medium. With
/// `only_near_density` (what the renderer reads) the sites no lookup of positive density reads
/// are left at 1 and cost nothing.
[[nodiscard]] inline std::vector<float> sun_transmittance(const CartesianGrid& grid, const DensityPart* density,
                                                          const scene::Medium& medium, const scene::Sun& sun,
                                                          double voxel_size, bool only_near_density = false) {
    const Block& mine = grid.block();
    render::Volume whole;
    whole.extents = mine.global;
    whole.voxel_size = voxel_size;
    const render::detail::MarchInput input = render::detail::checked_input(whole, medium, sun);
    const double sigma_t = input.medium.sigma_t;
    const Eigen::Vector3d to_sun = -input.sun_direction;
    const Extents owned = mine.owned_extents();
    std::vector<float> transmittance(owned.sites());
    auto for_sites = [](const Block& b, auto&& f) {
        const Extents o = b.owned_extents();
#pragma omp parallel for collapse(2) schedule(dynamic, 4)
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    f(o.site(x, y, z), b.begin[0] + x, b.begin[1] + y, b.begin[2] + z);
    };
    if (!density) {  // no march: the depth is the distance to the box
        const Eigen::Vector3d size = render::detail::box_size(mine.global);
        for_sites(mine, [&](std::size_t s, long long x, long long y, long long z) {
            const Eigen::Vector3d centre{double(x) + 0.5, double(y) + 0.5, double(z) + 0.5};
            double t_exit = std::numeric_limits<double>::infinity();
            for (int k = 0; k < 3; ++k)
                if (to_sun[k] != 0) t_exit = std::min(t_exit, ((to_sun[k] > 0 ? size[k] : 0.0) - centre[k]) / to_sun[k]);
            transmittance[s] = static_cast<float>(std::exp(-sigma_t * t_exit));
        });
        return transmittance;
    }
    const detail::SunMarch march(mine, *density, sigma_t, to_sun);
    std::vector<double> part, depth;
    const std::vector<unsigned char> mine_near = only_near_density ? near_density(mine, *density)
                                                                   : std::vector<unsigned char>{};
    std::vector<unsigned char> needed;
    for (int rank = 0; rank < grid.ranks(); ++rank) {
        const Block theirs = grid.block_of(rank);
        const std::size_t sites = theirs.owned_extents().sites();
        if (only_near_density) {  // the rank whose sites they are says which are read
            needed = rank == grid.rank() ? mine_near : std::vector<unsigned char>(sites);
            require_success(MPI_Bcast(needed.data(), int(sites), MPI_UNSIGNED_CHAR, rank, grid.comm()), "MPI_Bcast");
        }
        part.assign(sites, 0.0);
        for_sites(theirs, [&](std::size_t s, long long x, long long y, long long z) {
            if (!only_near_density || needed[s]) part[s] = march.part(x, y, z);
        });
        if (rank == grid.rank()) depth.assign(part.size(), 0.0);
        require_success(MPI_Reduce(part.data(), rank == grid.rank() ? depth.data() : nullptr, int(part.size()),
                                   MPI_DOUBLE, MPI_SUM, rank, grid.comm()),
                        "MPI_Reduce");
    }
    for (std::size_t s = 0; s < depth.size(); ++s)
        transmittance[s] = only_near_density && !mine_near[s] ? 1.0f
                                                              : static_cast<float>(std::exp(-sigma_t * depth[s]));
    return transmittance;
}

}  // namespace lbl::mpi
