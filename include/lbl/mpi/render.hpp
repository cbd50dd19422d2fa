#pragma once
// The image of a scene lit over ranks, rendered sort-last: each rank marches
// every pixel's ray through its block only and the ranks' parts are composited
// in depth order per pixel.
//
// A ray's samples are one rank's sequence over the whole box (the renderer's
// steps from where the ray enters the box); each rank takes those over its own
// sites (render::VolumePart), reading its fields and their one-site halos.
// Radiance along the ray is sum_k T_k L_k, T_k the view transmittance in front
// of block k and L_k what block k scatters towards the camera from its entry,
// so the parts compose exactly. One rank ends a ray where its transmittance
// falls below render::opaque_transmittance; to end it at the same sample, a
// first pass marches the transmittance alone, and every rank starts its march
// at the product of the blocks in front of it along the ray.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "lbl/mpi/distributed_lattice.hpp"
#include "lbl/render/renderer.hpp"

namespace lbl::mpi {

/// The renderer's part of a rank: its local lattice's fields within the whole lattice.
inline render::VolumePart volume_part(const Block& b) {
    render::VolumePart part;
    part.whole = b.global;
    for (std::size_t a = 0; a < 3; ++a) {
        part.region_begin[a] = b.origin(int(a));
        part.owned_begin[a] = b.begin[a];
        part.owned_end[a] = b.end[a];
    }
    return part;
}

/// The most render() holds a pixel on a rank (the root's, which composes the image): both passes'
/// rays, every rank's transmittance, the transmittance in front and behind, the summed light, and
/// the image; then, on the root, what writing it holds (render::rendering_bytes_per_pixel).
inline double rendering_bytes_per_pixel(int ranks) {
    const double marching = 2.0 * render::RayResults::bytes_per_pixel + sizeof(double) * (double(ranks) + 3.0) +
                            3.0 * sizeof(float);
    return std::max(marching, render::rendering_bytes_per_pixel);
}

/// Refuses an image over ranks of more pixels than MPI's counts (int) hold.
inline void require_pixels_over_ranks(long long width, long long height) {
    if (double(width) * double(height) > double(std::numeric_limits<int>::max()))
        throw std::invalid_argument("a " + std::to_string(width) + " x " + std::to_string(height) +
                                    " image: over MPI ranks an image has at most 2147483647 (2^31 - 1) pixels");
}

/// The image on rank `root` (the others get an empty one), of `volume`: this rank's fields on its
/// local lattice, halos filled, with its part (volume_part) and its sun transmittance there.
inline render::Image render(const CartesianGrid& grid, const render::Camera& camera, const render::Volume& volume,
                            const scene::Medium& medium, const scene::Sun& sun, const render::Sky& sky,
                            const render::RenderSettings& settings, int root = 0) {
    if (!volume.part) throw std::invalid_argument("a rank renders its part of the volume (render::Volume::part)");
    sky.validate();
    require_pixels_over_ranks(camera.width, camera.height);
    const std::size_t pixels = std::size_t(camera.width) * std::size_t(camera.height);
    const int ranks = grid.ranks();
    // Pass 1: each block's transmittance along every ray.
    const render::RayResults mine =
        render::march_rays(camera, volume, medium, sun, settings, nullptr, render::March::transmittance);
    std::vector<double> each(pixels * std::size_t(ranks));
    require_success(MPI_Allgather(mine.transmittance.data(), int(pixels), MPI_DOUBLE, each.data(), int(pixels),
                                  MPI_DOUBLE, grid.comm()),
                    "MPI_Allgather");
    // The blocks along each ray in the order it meets them.
    std::vector<std::array<Eigen::Vector3d, 2>> boxes;
    for (int r = 0; r < ranks; ++r) {
        const Block theirs = grid.block_of(r);
        boxes.push_back({Eigen::Vector3d(double(theirs.begin[0]), double(theirs.begin[1]), double(theirs.begin[2])),
                         Eigen::Vector3d(double(theirs.end[0]), double(theirs.end[1]), double(theirs.end[2]))});
    }
    std::vector<double> in_front(pixels, 1.0), behind_all(pixels, 1.0);
#pragma omp parallel for schedule(static)
    for (int row = 0; row < camera.height; ++row) {
        std::vector<std::pair<double, int>> order;
        for (int column = 0; column < camera.width; ++column) {
            const std::size_t pixel = std::size_t(row) * std::size_t(camera.width) + std::size_t(column);
            const render::Ray ray = camera.ray(column + 0.5, row + 0.5);
            const Eigen::Vector3d origin = ray.origin / volume.voxel_size;
            order.clear();
            for (int r = 0; r < ranks; ++r) {
                const auto [t0, t1] = render::detail::box_span(origin, ray.direction, boxes[std::size_t(r)][0],
                                                               boxes[std::size_t(r)][1]);
                if (t0 <= t1 && t1 >= 0) order.emplace_back(t0, r);
            }
            std::sort(order.begin(), order.end());
            double t = 1.0;
            for (const auto& [entry, r] : order) {
                if (r == grid.rank()) in_front[pixel] = t;
                t *= each[std::size_t(r) * pixels + pixel];
            }
            behind_all[pixel] = t;
        }
    }
    // Pass 2: the light, each block's march starting at the transmittance in front of it.
    render::RayResults part = render::march_rays(camera, volume, medium, sun, settings, in_front.data());
    std::vector<double> scattered(grid.rank() == root ? pixels : 0);
    require_success(MPI_Reduce(part.scattered.data(), grid.rank() == root ? scattered.data() : nullptr, int(pixels),
                               MPI_DOUBLE, MPI_SUM, root, grid.comm()),
                    "MPI_Reduce");
    if (grid.rank() != root) return render::Image{};
    render::RayResults whole{std::move(scattered), std::move(behind_all), {}};
    for (double& t : whole.transmittance)
        if (t < render::opaque_transmittance) t = 0.0;  // one rank ends the ray there
    return render::compose(camera, sky, whole);
}

}  // namespace lbl::mpi
