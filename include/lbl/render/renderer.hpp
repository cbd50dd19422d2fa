#pragma once
// A ray marcher over the lattice's cell-centred volume: the image of a cloud lit
// by the sun and by the light field the lattice solver computed.
//
// Geometry, in lattice units (one unit = one voxel): site (x, y, z) has its
// centre at (x + 0.5, y + 0.5, z + 0.5); the volume is the box [0, n] per axis,
// scaled by voxel_size into the camera's world units; z is up. Fields are
// interpolated trilinearly between site centres, clamped to the outermost
// centres inside the box and zero outside it.
//
// Along a view ray, radiance = integral T(s) J(s) ds * light_color + T(total) * sky,
// with T the view transmittance and J the in-scattered radiance:
//   lattice:               J = sigma_s rho J_lattice
//   single_plus_multiple:  J = rho (sigma_s I T_sun p(cos theta) / (4 pi) + sigma_s J_lattice)
// where cos theta is the cosine between the sunlight's direction and the
// direction towards the camera, w, and J_lattice the lattice's light scattered
// towards the camera (in single_plus_multiple, only its multiply-scattered part):
// E / (4 pi) for an isotropic phase, E the light density at the point; with the
// light by direction (Volume::angular), for any phase,
//   J_lattice = sum_i Q_i(w) a_i / (4 pi),   Q_i(w) = p'(n_i.w) / sum_k w_k p'(n_k.w),
// a_i the share of E direction i carries, w_k the directions' weights and p'
// HG with the parameter whose discrete mean cosine towards w is the lattice's g,
// as the lattice builds its own phase matrix (phase/discrete_ordinates.hpp):
// energy and mean cosine kept. Off the lattice's directions HG's weights tend to
// w_i (1 - n_i.w)^(-3/2) as g' -> 1, so a mean cosine above about 0.8 is out of
// reach there and the weights stop at the largest one (delta-M's g* is 0.6-0.7). Where the lattice ran a truncated
// medium (RenderSettings::lattice_medium, scene/truncation.hpp) its extinction sigma_t* attenuates the view and the sun
// and its sigma_s* and g* scatter J_lattice, while the sun's single scattering keeps the scene's sigma_s and
// untruncated p.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/extents.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/phase/discrete_ordinates.hpp"
#include "lbl/phase/phase_function.hpp"
#include "lbl/render/camera.hpp"
#include "lbl/render/image.hpp"
#include "lbl/scene/medium.hpp"
#include "lbl/scene/sun.hpp"

namespace lbl::render {

/// The lattice's light by direction: per site, the share of its light density each direction carries.
struct AngularLight {
    std::vector<std::array<int, 3>> velocities;  ///< the lattice's c_i (the rest direction: 0)
    std::vector<double> weights;                 ///< the directions' quadrature weights on the sphere
    const float* values = nullptr;               ///< site-major: q values per site, summing to its light density
};

/// Where a volume's fields are one part of a larger lattice's (sort-last rendering over ranks,
/// mpi/render.hpp): they cover the sites from `region_begin` on of the lattice `whole`, and the
/// part's samples are those over the sites [owned_begin, owned_end).
struct VolumePart {
    Extents whole;
    std::array<long long, 3> region_begin{0, 0, 0}, owned_begin{0, 0, 0}, owned_end{0, 0, 0};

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
    const float* sun_transmittance = nullptr;  ///< optional precomputed sun_transmittance_grid
    const AngularLight* angular = nullptr;     ///< the same light by direction, for an anisotropic lattice phase
    const VolumePart* part = nullptr;          ///< set: the fields are this part of a larger lattice

    void validate() const {
        extents.validate();
        require_in_range("voxel_size", voxel_size, Range{0.0, infinity, Bound::open, Bound::open});
        if (!density) return;
        for (std::size_t i = 0; i < extents.sites(); ++i) {
            const float v = density[i];
            if (v >= 0.0f && v <= 1.0f) continue;
            const auto s = static_cast<long long>(i);
            std::ostringstream m;
            m << "density at site (" << s % extents.nx << ", " << s / extents.nx % extents.ny << ", "
              << s / extents.nx / extents.ny << ") = " << v
              << (std::isnan(v) ? " is not a number; the valid range is [0, 1]" : " is outside the valid range [0, 1]");
            throw std::invalid_argument(m.str());
        }
    }
};

struct Sky {
    Eigen::Vector3d zenith{0.25, 0.45, 0.9}, horizon{0.75, 0.85, 1.0};  ///< background radiance, linear RGB
    Eigen::Vector3d light_color{1, 1, 1};                               ///< colour of the in-scattered light

    /// Background seen along a unit view direction: horizon at and below the
    /// horizon, zenith straight up, linear in the sine of the elevation between.
    [[nodiscard]] Eigen::Vector3d background(const Eigen::Vector3d& direction) const {
        const double t = std::clamp(direction.z(), 0.0, 1.0);
        return horizon + t * (zenith - horizon);
    }
    void validate() const {
        detail::require_finite("sky zenith", zenith);
        detail::require_finite("sky horizon", horizon);
        detail::require_finite("sky light_color", light_color);
    }
};

enum class InScattering { lattice, single_plus_multiple };

struct RenderSettings {
    RenderSettings() = default;
    RenderSettings(InScattering m, double march_step = 0.5, std::optional<scene::Medium> lattice = {})
        : mode(m), step(march_step), lattice_medium(std::move(lattice)) {}

    InScattering mode = InScattering::lattice;
    double step = 0.5;  ///< march step in voxels; samples sit at the middle of each step, so images are deterministic
    /// The medium the lattice ran where it is not the scene's (Illumination::lattice_medium: delta-M).
    std::optional<scene::Medium> lattice_medium;

    /// The smallest step: the march costs 1 / step samples per voxel (1e-9 ran for hours).
    static constexpr double min_step = 1e-3;

    void validate() const {
        require_in_range("march step (voxels)", step, Range{min_step, infinity, Bound::closed, Bound::open});
        if (lattice_medium) lattice_medium->validate();
    }
};

namespace detail {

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
struct Stencil {
    std::array<std::size_t, 8> site;
    std::array<double, 8> weight;

    Stencil(const Extents& e, const Eigen::Vector3d& p) {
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

inline bool inside_box(const Extents& e, const Eigen::Vector3d& p) {
    return p.x() >= 0 && p.y() >= 0 && p.z() >= 0 && p.x() <= double(e.nx) && p.y() <= double(e.ny) &&
           p.z() <= double(e.nz);
}

/// Density at a point in lattice units: trilinear inside the box, zero outside.
inline double density_at(const Volume& v, const Eigen::Vector3d& p) {
    if (!inside_box(v.extents, p)) return 0.0;
    return v.density ? Stencil(v.extents, p)(v.density) : 1.0;
}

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

inline Eigen::Vector3d box_size(const Extents& e) { return {double(e.nx), double(e.ny), double(e.nz)}; }

/// Blocks of block^3 sites with no density that any point inside them could
/// interpolate from: the march jumps over them.
struct EmptySpace {
    static constexpr long long block = 8;
    long long bx = 0, by = 0, bz = 0;
    std::vector<unsigned char> occupied;  ///< per block; empty means the whole volume is occupied

    explicit EmptySpace(const Volume& v) {
        if (!v.density) return;
        const Extents& e = v.extents;
        bx = (e.nx + block - 1) / block, by = (e.ny + block - 1) / block, bz = (e.nz + block - 1) / block;
        occupied.assign(static_cast<std::size_t>(bx * by * bz), 0);
        // A point in a block reads sites one beyond its faces: a site with density
        // marks every block that holds it or one of its neighbours.
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) {
                    if (!(v.density[e.site(x, y, z)] > 0.0f)) continue;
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

/// What a march needs of the medium and the sun, from checked input.
struct MarchInput {
    scene::VoxelCoefficients medium;  ///< per voxel length of the volume
    Eigen::Vector3d sun_direction;    ///< unit, the way sunlight travels
};

inline MarchInput checked_input(const Volume& volume, const scene::Medium& medium, const scene::Sun& sun) {
    volume.validate();
    medium.validate();
    const scene::VoxelCoefficients per_voxel = medium.per_voxel(volume.voxel_size);
    per_voxel.validate();
    sun.validate();
    return {per_voxel, sun.unit_vector()};
}

/// sun_transmittance_grid on validated input; with only_near_density, sites no
/// density lookup can read are left at 1 and cost nothing.
[[nodiscard]] inline std::vector<float> sun_transmittance(const Volume& volume, const MarchInput& input,
                                                          const EmptySpace& empty, bool only_near_density) {
    const Extents& e = volume.extents;
    const double sigma_t = input.medium.sigma_t;
    const Eigen::Vector3d to_sun = -input.sun_direction;
    int a = 0;
    for (int k = 1; k < 3; ++k)
        if (std::abs(to_sun[k]) > std::abs(to_sun[a])) a = k;
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const std::array<long long, 3> stride{1, e.nx, e.nx * e.ny};
    const long long plane_step = to_sun[a] > 0 ? 1 : -1;
    const double t_slice = 1.0 / std::abs(to_sun[a]);
    const Eigen::Vector3d size = box_size(e);

    // Trilinear density on the centre plane of axis a: bilinear over 4 sites.
    auto plane_density = [&](long long plane, const Eigen::Vector3d& p) {
        const AxisLerp lb = axis_lerp(p[b], e[b]), lc = axis_lerp(p[c], e[c]);
        const float* base = volume.density + plane * stride[a];
        auto at = [&](long long ib, long long ic) { return double(base[ib * stride[b] + ic * stride[c]]); };
        return (1 - lc.f) * ((1 - lb.f) * at(lb.lo, lc.lo) + lb.f * at(lb.hi, lc.lo)) +
               lc.f * ((1 - lb.f) * at(lb.lo, lc.hi) + lb.f * at(lb.hi, lc.hi));
    };

    constexpr double opaque = 30;  // exp(-30) ~ 1e-13
    std::vector<float> transmittance(e.sites());
#pragma omp parallel for collapse(2) schedule(dynamic, 4)
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const Eigen::Vector3d centre{double(x) + 0.5, double(y) + 0.5, double(z) + 0.5};
                double t_exit = std::numeric_limits<double>::infinity();
                for (int k = 0; k < 3; ++k)
                    if (to_sun[k] != 0)
                        t_exit = std::min(t_exit, ((to_sun[k] > 0 ? size[k] : 0.0) - centre[k]) / to_sun[k]);
                const std::size_t s = e.site(x, y, z);
                if (only_near_density && !empty.near_density(x, y, z)) {
                    transmittance[s] = 1.0f;
                    continue;
                }
                if (!volume.density) {
                    transmittance[s] = static_cast<float>(std::exp(-sigma_t * t_exit));
                    continue;
                }
                const long long own_plane = a == 0 ? x : a == 1 ? y : z;
                double depth = 0, t = 0, rho = volume.density[s];
                for (long long j = 0;;) {
                    const double t_block = empty.empty_block_exit(centre, to_sun, t, centre + t * to_sun);
                    if (t_block >= t_exit) break;         // empty from here to the boundary
                    if (sigma_t * depth > opaque) break;  // the rest changes nothing a float shows
                    if (t_block >= 0) {
                        // The last centre plane inside the empty block: density 0 there and before it.
                        const auto last = static_cast<long long>(std::floor(t_block / t_slice));
                        if (last > j) {
                            j = last, t = double(j) * t_slice, rho = 0;
                            continue;
                        }
                    }
                    const double t_next = double(j + 1) * t_slice;
                    if (t_next >= t_exit) {
                        // Clamped: rounding must not put the exit point outside, where density reads 0.
                        const Eigen::Vector3d exit = (centre + t_exit * to_sun).cwiseMax(0.0).cwiseMin(size);
                        depth += 0.5 * (rho + density_at(volume, exit)) * (t_exit - t);
                        break;
                    }
                    const double next = plane_density(own_plane + plane_step * (j + 1), centre + t_next * to_sun);
                    depth += 0.5 * (rho + next) * t_slice;
                    ++j, t = t_next, rho = next;
                }
                transmittance[s] = static_cast<float>(std::exp(-sigma_t * depth));
            }
    return transmittance;
}

/// Q_i(w) / (4 pi) per direction of `light` (the renderer's header): the lattice's light
/// scattered towards w by HG of discrete mean cosine g, energy kept (sum_i w_i Q_i = 1). A
/// direction of weight 0 (the rest) scatters isotropically: 1 / (4 pi).
inline std::vector<double> directional_weights(const AngularLight& light, const Eigen::Vector3d& w, double g) {
    const std::size_t q = light.velocities.size();
    std::vector<double> mu(q, 0.0), out(q, 1.0 / (4.0 * std::numbers::pi));
    for (std::size_t i = 0; i < q; ++i) {
        const auto& c = light.velocities[i];
        const Eigen::Vector3d n(c[0], c[1], c[2]);
        if (light.weights[i] > 0.0 && n.norm() > 0.0) mu[i] = n.normalized().dot(w);
    }
    // As the lattice builds its columns, towards w: Q_i = share_i / w_i.
    const std::vector<double> share = phase::discrete_shares(light.weights, mu, g);
    for (std::size_t i = 0; i < q; ++i)
        if (light.weights[i] > 0.0) out[i] = share[i] / light.weights[i] / (4.0 * std::numbers::pi);
    return out;
}

}  // namespace detail

/// exp(-optical depth) from each site centre to the box boundary towards the
/// sun, per site in lattice order. Each site marches towards the sun in steps
/// from one centre plane to the next along the axis the sunlight mostly
/// follows, where trilinear density is bilinear in the plane, and sums the
/// trapezoids: exact for a homogeneous box and for media layered along that
/// axis, second order otherwise. Empty blocks are jumped over, and a march
/// ends once the optical depth passes 30. The medium's coefficients are taken
/// per voxel length of the volume (Medium::per_voxel).
[[nodiscard]] inline std::vector<float> sun_transmittance_grid(const Volume& volume, const scene::Medium& medium,
                                                               const scene::Sun& sun) {
    const detail::MarchInput input = detail::checked_input(volume, medium, sun);
    return detail::sun_transmittance(volume, input, detail::EmptySpace(volume), false);
}

/// Whether the ray through some pixel's centre meets the volume's box.
[[nodiscard]] inline bool view_sees_volume(const Camera& camera, const Volume& volume) {
    camera.validate();
    volume.extents.validate();
    const Eigen::Vector3d hi = detail::box_size(volume.extents) * volume.voxel_size;
    const Eigen::Vector3d lo = Eigen::Vector3d::Zero();
    for (int row = 0; row < camera.height; ++row)
        for (int column = 0; column < camera.width; ++column) {
            const Ray r = camera.ray(column + 0.5, row + 0.5);
            const auto [t0, t1] = detail::box_span(r.origin, r.direction, lo, hi);
            if (t0 <= t1 && t1 >= 0) return true;
        }
    return false;
}

/// Per pixel (row-major) what its ray's march gave: the in-scattered radiance (times the sky's
/// light_color in the image), the view transmittance left, and whether the march ended as opaque.
struct RayResults {
    std::vector<double> scattered, transmittance;
    std::vector<unsigned char> opaque;
    static constexpr double bytes_per_pixel = 2.0 * sizeof(double) + 1.0;
};

/// The most an image costs a pixel from its rays to its file: the rays' results beside the image
/// they compose (compose), or the image beside its 8-bit copy and the PNG encoder's filtered rows,
/// deflate output (grown by doubling: up to twice its size) and the output's copy. (Counting the
/// image and its 8-bit copy alone, the estimate was half the peak at 2600 x 2600.)
inline constexpr double rendering_bytes_per_pixel = 3.0 * sizeof(float) +
                                                    std::max(RayResults::bytes_per_pixel, 3.0 + 3.0 * 3.0);

/// What a march computes: the light, or the view transmittance alone.
enum class March { light, transmittance };

/// The view transmittance below which a march ends: what lies behind no longer shows.
inline constexpr double opaque_transmittance = 1e-4;

/// The march of every pixel's ray (render's), each starting at a transmittance (nullptr: 1). A
/// volume that is a part (Volume::part) takes only its own samples, of the whole box's sequence,
/// and needs its sun transmittance given.
[[nodiscard]] inline RayResults march_rays(const Camera& camera, const Volume& volume, const scene::Medium& medium,
                                           const scene::Sun& sun, const RenderSettings& settings,
                                           const double* start_transmittance = nullptr, March what = March::light) {
    camera.validate();
    settings.validate();
    // The lattice's medium attenuates and scatters the lattice's light; the scene's scatters the sun once.
    const scene::Medium& lattice_medium = settings.lattice_medium ? *settings.lattice_medium : medium;
    medium.validate();
    const detail::MarchInput input = detail::checked_input(volume, lattice_medium, sun);
    const bool light_too = what == March::light;
    const bool single = light_too && settings.mode == InScattering::single_plus_multiple;
    const bool directional = light_too && volume.angular && volume.angular->values && !lattice_medium.isotropic();
    if (volume.angular) {
        const AngularLight& a = *volume.angular;
        if (a.velocities.empty() || a.weights.size() != a.velocities.size())
            throw std::invalid_argument("the volume's light by direction needs a weight per direction");
    }
    if (light_too && !directional && !volume.lattice_light && !single)
        throw std::invalid_argument("InScattering::lattice needs the volume's lattice_light field");
    const VolumePart* part = volume.part;
    if (part && single && !volume.sun_transmittance)
        throw std::invalid_argument("a volume that is a part of the lattice needs its sun transmittance given");

    const detail::EmptySpace empty(volume);
    // The sun's optical depth, not its transmittance, is interpolated between the sites: across
    // a sunlit edge one site can take most of the beam (optical thickness ~1 per voxel), and T
    // interpolated linearly there is ~10% too bright, exp(-depth) second order.
    std::vector<float> sun_depth;
    if (single) {
        sun_depth = volume.sun_transmittance
                        ? std::vector<float>(volume.sun_transmittance, volume.sun_transmittance + volume.extents.sites())
                        : detail::sun_transmittance(volume, input, empty, true);
        for (float& t : sun_depth) t = t > 0.0f ? -std::log(t) : std::numeric_limits<float>::max();
    }
    const Eigen::Vector3d& sun_direction = input.sun_direction;
    const scene::VoxelCoefficients& per_voxel = input.medium;
    // The sun's single scattering is the scene's sigma_s p, the lattice's light scatters by its own
    // sigma_s* (each its own product: sigma_s* can be 0, or underflow, where sigma_s is not).
    const double scene_sigma_s = medium.per_voxel(volume.voxel_size).sigma_s;
    const phase::PhaseFunction phase = medium.phase_function();
    const double isotropic = 1.0 / (4.0 * std::numbers::pi);
    // A part's samples are placed in the whole box and looked up in its own fields.
    const Eigen::Vector3d size = detail::box_size(part ? part->whole : volume.extents);
    const Eigen::Vector3d shift = part ? part->origin() : Eigen::Vector3d::Zero();
    const double h = settings.step;
    const std::size_t q = directional ? volume.angular->velocities.size() : 0;

    const std::size_t pixels = std::size_t(camera.width) * std::size_t(camera.height);
    RayResults out{std::vector<double>(pixels, 0.0), std::vector<double>(pixels, 1.0),
                   std::vector<unsigned char>(pixels, 0)};
#pragma omp parallel for schedule(dynamic, 1)
    for (int row = 0; row < camera.height; ++row)
        for (int column = 0; column < camera.width; ++column) {
            const std::size_t pixel = std::size_t(row) * std::size_t(camera.width) + std::size_t(column);
            double transmittance = start_transmittance ? start_transmittance[pixel] : 1.0;
            if (transmittance < opaque_transmittance) {  // ended in front of this part
                out.transmittance[pixel] = 0.0;
                out.opaque[pixel] = 1;
                continue;
            }
            const Ray ray = camera.ray(column + 0.5, row + 0.5);
            const Eigen::Vector3d origin = ray.origin / volume.voxel_size;  // lattice units from here on
            const Eigen::Vector3d& d = ray.direction;
            double scattered = 0.0;
            auto [t0, t1] = detail::box_span(origin, d, Eigen::Vector3d::Zero(), size);
            t0 = std::max(t0, 0.0);
            const auto steps = t0 < t1 ? static_cast<long long>(std::ceil((t1 - t0) / h)) : 0LL;
            long long first = 0, end = steps;
            if (part && steps > 0) {  // only samples in the part's box can be its own
                auto corner = [](const std::array<long long, 3>& c) {
                    return Eigen::Vector3d(double(c[0]), double(c[1]), double(c[2]));
                };
                const auto [b0, b1] = detail::box_span(origin, d, corner(part->owned_begin), corner(part->owned_end));
                first = b0 > b1 ? steps : std::max(0LL, static_cast<long long>(std::floor((b0 - t0) / h)) - 1);
                end = b0 > b1 ? steps : std::min(steps, static_cast<long long>(std::ceil((b1 - t0) / h)) + 1);
            }
            if (first < end) {
                // The direction towards the camera is -d: the sun's phase value is one per ray, and
                // so are the weights of the lattice's directions.
                const double sun_phase = single ? sun.intensity * phase(-sun_direction.dot(d)) * isotropic : 0.0;
                const std::vector<double> towards_camera = directional ? detail::directional_weights(
                                                                             *volume.angular, -d, lattice_medium.g)
                                                                       : std::vector<double>{};
                const Eigen::Vector3d local_origin = origin - shift;
                for (long long i = first; i < end; ++i) {
                    const double ta = t0 + double(i) * h, tb = std::min(ta + h, t1), dt = tb - ta;
                    const double tm = 0.5 * (ta + tb);
                    const Eigen::Vector3d p = origin + tm * d;
                    if (part && !part->owns(p)) continue;
                    const Eigen::Vector3d local = p - shift;
                    const double skip_to = empty.empty_block_exit(local_origin, d, tm, local);
                    if (skip_to >= 0) {
                        // The next sample past the empty block; those skipped would read density 0.
                        const auto next = static_cast<long long>(std::ceil((skip_to - t0) / h - 0.5));
                        i = std::max(i, next - 1);
                        continue;
                    }
                    const detail::Stencil at(volume.extents, local);
                    const double rho = volume.density ? at(volume.density) : 1.0;
                    if (!(rho > 0)) continue;
                    const double extinction = per_voxel.sigma_t * rho;
                    // The source is taken as constant over the step; the step's own attenuation is exact.
                    const double segment_loss = -std::expm1(-extinction * dt);
                    if (light_too) {
                        double light = 0.0;
                        if (directional) {
                            const float* a = volume.angular->values;
                            for (int k = 0; k < 8; ++k) {
                                const float* site = a + at.site[std::size_t(k)] * q;
                                double j = 0.0;
                                for (std::size_t n = 0; n < q; ++n) j += towards_camera[n] * double(site[n]);
                                light += at.weight[std::size_t(k)] * j;
                            }
                        } else if (volume.lattice_light) {
                            light = at(volume.lattice_light) * isotropic;
                        }
                        const double source = rho *
                                              ((single ? scene_sigma_s * sun_phase * std::exp(-at(sun_depth.data()))
                                                       : 0.0) +
                                               per_voxel.sigma_s * light);
                        scattered += transmittance * (extinction > 0 ? source / extinction * segment_loss : source * dt);
                    }
                    transmittance *= 1.0 - segment_loss;
                    if (transmittance < opaque_transmittance) {
                        transmittance = 0;  // opaque from here: what lies behind no longer shows
                        out.opaque[pixel] = 1;
                        break;
                    }
                }
            }
            out.scattered[pixel] = scattered;
            out.transmittance[pixel] = transmittance;
        }
    return out;
}

/// The image of marched rays: the in-scattered light in the sky's light colour, and the sky
/// behind through what transmittance is left.
[[nodiscard]] inline Image compose(const Camera& camera, const Sky& sky, const RayResults& rays) {
    sky.validate();
    Image image = Image::blank(camera.width, camera.height);
    for (int row = 0; row < camera.height; ++row)
        for (int column = 0; column < camera.width; ++column) {
            const std::size_t pixel = std::size_t(row) * std::size_t(camera.width) + std::size_t(column);
            const Eigen::Vector3d d = camera.ray(column + 0.5, row + 0.5).direction;
            const Eigen::Vector3d radiance = rays.scattered[pixel] * sky.light_color +
                                             rays.transmittance[pixel] * sky.background(d);
            for (int ch = 0; ch < 3; ++ch) image.at(row, column, ch) = static_cast<float>(radiance[ch]);
        }
    return image;
}

/// The image the camera sees: one ray per pixel centre, marched through the volume. The medium's
/// coefficients are taken per voxel length of the volume (Medium::per_voxel).
[[nodiscard]] inline Image render(const Camera& camera, const Volume& volume, const scene::Medium& medium,
                                  const scene::Sun& sun, const Sky& sky, const RenderSettings& settings) {
    sky.validate();
    if (volume.part) throw std::invalid_argument("a volume that is a part of the lattice is rendered over its ranks");
    return compose(camera, sky, march_rays(camera, volume, medium, sun, settings));
}

}  // namespace lbl::render
