#pragma once
// A ray marcher over the lattice's cell-centred volume: the image of a cloud lit
// by the sun and by the light field the lattice solver computed.
//
// The volume is the lattice's box in lattice units (core/sampling.hpp), scaled
// by voxel_size into the camera's world units; z is up.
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
//
// Over the parts of a Domain (lbl/mpi: MPI ranks) the image is rendered
// sort-last: each part marches every pixel's ray through its block only, and the
// parts are composited in depth order per pixel. A ray's samples are one
// process's sequence over the whole box (the steps from where the ray enters the
// box); each part takes those over its own sites (VolumePart), reading its fields
// and their one-site halos. Radiance along the ray is sum_k T_k L_k, T_k the view
// transmittance in front of block k and L_k what block k scatters towards the
// camera from its entry, so the parts compose exactly. One process ends a ray
// where its transmittance falls below opaque_transmittance; to end it at the same
// sample, a first pass over several parts marches the transmittance alone, and
// every part starts its march at the product of the blocks in front of it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/domain.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/sampling.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/phase/discrete_ordinates.hpp"
#include "lbl/phase/phase_function.hpp"
#include "lbl/render/camera.hpp"
#include "lbl/render/image.hpp"
#include "lbl/render/volume.hpp"
#include "lbl/scene/medium.hpp"
#include "lbl/scene/sun.hpp"
#include "lbl/scene/sun_march.hpp"

namespace lbl::render {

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
        require_finite("sky zenith", zenith);
        require_finite("sky horizon", horizon);
        require_finite("sky light_color", light_color);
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

}  // namespace detail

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

/// Whether the ray through some pixel's centre meets the volume's box.
[[nodiscard]] inline bool view_sees_volume(const Camera& camera, const Volume& volume) {
    camera.validate();
    volume.extents.validate();
    const Eigen::Vector3d hi = box_size(volume.extents) * volume.voxel_size;
    const Eigen::Vector3d lo = Eigen::Vector3d::Zero();
    for (int row = 0; row < camera.height; ++row)
        for (int column = 0; column < camera.width; ++column) {
            const Ray r = camera.ray(column + 0.5, row + 0.5);
            const auto [t0, t1] = box_span(r.origin, r.direction, lo, hi);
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

/// The most render() over a domain of `parts` parts holds a pixel on the part that composes the
/// image: over several parts both passes' rays, every part's transmittance, the transmittance in
/// front and behind, the summed light and the image; then what writing it holds.
inline double rendering_bytes_per_pixel_over(int parts) {
    if (parts <= 1) return rendering_bytes_per_pixel;
    const double marching = 2.0 * RayResults::bytes_per_pixel + sizeof(double) * (double(parts) + 3.0) +
                            3.0 * sizeof(float);
    return std::max(marching, rendering_bytes_per_pixel);
}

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

    const EmptySpace empty(volume.extents, volume.density);
    // The sun's optical depth, not its transmittance, is interpolated between the sites: across
    // a sunlit edge one site can take most of the beam (optical thickness ~1 per voxel), and T
    // interpolated linearly there is ~10% too bright, exp(-depth) second order.
    std::vector<float> sun_depth;
    if (single) {
        const DensityPart whole{Region::whole(volume.extents), volume.density};
        sun_depth = volume.sun_transmittance
                        ? std::vector<float>(volume.sun_transmittance,
                                             volume.sun_transmittance + volume.extents.sites())
                        : scene::sun_transmittance(OneProcess(volume.extents), volume.density ? &whole : nullptr,
                                                   lattice_medium, sun, volume.voxel_size, true);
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
    const Eigen::Vector3d size = box_size(part ? part->whole : volume.extents);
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
            auto [t0, t1] = box_span(origin, d, Eigen::Vector3d::Zero(), size);
            t0 = std::max(t0, 0.0);
            const auto steps = t0 < t1 ? static_cast<long long>(std::ceil((t1 - t0) / h)) : 0LL;
            long long first = 0, end = steps;
            if (part && steps > 0) {  // only samples in the part's box can be its own
                auto corner = [](const std::array<long long, 3>& c) {
                    return Eigen::Vector3d(double(c[0]), double(c[1]), double(c[2]));
                };
                const auto [b0, b1] = box_span(origin, d, corner(part->owned_begin), corner(part->owned_end));
                first = b0 > b1 ? steps : std::max(0LL, static_cast<long long>(std::floor((b0 - t0) / h)) - 1);
                end = b0 > b1 ? steps : std::min(steps, static_cast<long long>(std::ceil((b1 - t0) / h)) + 1);
            }
            if (first < end) {
                // The direction towards the camera is -d: the sun's phase value is one per ray, and
                // so are the weights of the lattice's directions.
                const double sun_phase = single ? sun.intensity * phase(-sun_direction.dot(d)) * isotropic : 0.0;
                const std::vector<double> towards_camera = directional ? directional_weights(*volume.angular, -d,
                                                                                             lattice_medium.g)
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
                    const TrilinearStencil at(volume.extents, local);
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

/// The image the camera sees on part `root` of `domain` (the others get an empty one): one ray
/// per pixel centre, marched through the volume, each part's march composed sort-last (the file's
/// header). `volume` holds this part's fields on its local lattice (Block::local()), halos filled,
/// and over several parts its sun transmittance there. The medium's coefficients are taken per
/// voxel length of the volume (Medium::per_voxel).
[[nodiscard]] inline Image render(const Domain& domain, const Camera& camera, const Volume& volume,
                                  const scene::Medium& medium, const scene::Sun& sun, const Sky& sky,
                                  const RenderSettings& settings, int root = 0) {
    sky.validate();
    if (volume.part) throw std::invalid_argument("a volume is rendered as its domain's part, not a part of its own");
    const std::size_t pixels = std::size_t(camera.width) * std::size_t(camera.height);
    const int parts = domain.parts();
    const VolumePart own = VolumePart::of(domain.block());
    Volume mine = volume;
    if (parts > 1) mine.part = &own;
    // With parts in front of this one along a ray, its march starts at their transmittance: a
    // first pass marches each block's transmittance alone, and the blocks are taken in the order
    // each ray meets them.
    std::vector<double> in_front, behind_all;
    if (parts > 1) {
        const RayResults alone = march_rays(camera, mine, medium, sun, settings, nullptr, March::transmittance);
        std::vector<double> each(pixels * std::size_t(parts));
        domain.gather(alone.transmittance, each);
        std::vector<std::array<Eigen::Vector3d, 2>> boxes;
        for (int r = 0; r < parts; ++r) {
            const Block theirs = domain.block_of(r);
            boxes.push_back({Eigen::Vector3d(double(theirs.begin[0]), double(theirs.begin[1]), double(theirs.begin[2])),
                             Eigen::Vector3d(double(theirs.end[0]), double(theirs.end[1]), double(theirs.end[2]))});
        }
        in_front.assign(pixels, 1.0);
        behind_all.assign(pixels, 1.0);
#pragma omp parallel for schedule(static)
        for (int row = 0; row < camera.height; ++row) {
            std::vector<std::pair<double, int>> order;
            for (int column = 0; column < camera.width; ++column) {
                const std::size_t pixel = std::size_t(row) * std::size_t(camera.width) + std::size_t(column);
                const Ray ray = camera.ray(column + 0.5, row + 0.5);
                const Eigen::Vector3d origin = ray.origin / volume.voxel_size;
                order.clear();
                for (int r = 0; r < parts; ++r) {
                    const auto [t0, t1] = box_span(origin, ray.direction, boxes[std::size_t(r)][0],
                                                   boxes[std::size_t(r)][1]);
                    if (t0 <= t1 && t1 >= 0) order.emplace_back(t0, r);
                }
                std::sort(order.begin(), order.end());
                double t = 1.0;
                for (const auto& [entry, r] : order) {
                    if (r == domain.part()) in_front[pixel] = t;
                    t *= each[std::size_t(r) * pixels + pixel];
                }
                behind_all[pixel] = t;
            }
        }
        for (double& t : behind_all)
            if (t < opaque_transmittance) t = 0.0;  // one process ends the ray there
    }
    RayResults part = march_rays(camera, mine, medium, sun, settings, parts > 1 ? in_front.data() : nullptr);
    std::vector<double> scattered;  // summed over the parts on the root; one part's is the image's
    if (parts > 1) {
        scattered.resize(domain.part() == root ? pixels : 0);
        domain.sum_into(root, part.scattered, scattered);
    } else {
        scattered = std::move(part.scattered);
    }
    if (domain.part() != root) return Image{};
    RayResults whole{std::move(scattered), parts > 1 ? std::move(behind_all) : std::move(part.transmittance), {}};
    return compose(camera, sky, whole);
}

/// The image the camera sees of a volume in one process.
[[nodiscard]] inline Image render(const Camera& camera, const Volume& volume, const scene::Medium& medium,
                                  const scene::Sun& sun, const Sky& sky, const RenderSettings& settings) {
    return render(OneProcess(volume.extents), camera, volume, medium, sun, sky, settings);
}

}  // namespace lbl::render
