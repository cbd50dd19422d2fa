#pragma once
// From a volume file's grid to a lattice density: the lattice size for a
// wanted longest edge, resampling onto it, and the checks and scaling that
// make the values a density in [0, 1].
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/extents.hpp"
#include "lbl/io/mitsuba_vol.hpp"

namespace lbl::io {

/// The lattice with the source's aspect ratio whose longest edge is
/// longest_edge; each other edge is n * longest_edge / longest source edge,
/// rounded to nearest (halves up), and at least 1.
inline Extents lattice_extents_for(const Extents& source, long long longest_edge) {
    if (longest_edge <= 0)
        throw std::invalid_argument("lattice longest edge = " + std::to_string(longest_edge) + " must be positive");
    source.validate();
    const long long longest_source = std::max({source.nx, source.ny, source.nz});
    auto scaled = [&](long long n) {
        if (n == longest_source) return longest_edge;
        const double exact = static_cast<double>(n) * static_cast<double>(longest_edge) /
                             static_cast<double>(longest_source);
        return std::max(1LL, static_cast<long long>(std::floor(exact + 0.5)));
    };
    Extents target{scaled(source.nx), scaled(source.ny), scaled(source.nz)};
    target.validate();
    return target;
}

namespace detail {

/// One output sample along an axis: the input cells it reads and their weights (summing to 1).
struct Taps {
    std::vector<long long> index;
    std::vector<double> weight;
};

/// Both grids are cell-centred and cover the same interval: output cell i is
/// [i, i + 1) * n_in / n_out in input cell units. Keeping the size copies;
/// enlarging interpolates linearly between the two nearest input centres, the
/// edge cells held constant outward; shrinking averages the input cells an
/// output cell covers, weighted by overlap, so that a feature thinner than an
/// output cell still adds its share instead of falling between samples.
inline std::vector<Taps> axis_taps(long long n_in, long long n_out) {
    std::vector<Taps> taps(static_cast<std::size_t>(n_out));
    const double ratio = static_cast<double>(n_in) / static_cast<double>(n_out);
    for (long long i = 0; i < n_out; ++i) {
        Taps& t = taps[static_cast<std::size_t>(i)];
        if (n_out == n_in) {  // the same grid: each sample its own cell
            t.index = {i};
            t.weight = {1.0};
        } else if (n_out > n_in) {
            const double u = std::clamp((static_cast<double>(i) + 0.5) * ratio - 0.5, 0.0,
                                        static_cast<double>(n_in - 1));
            const long long i0 = std::min(static_cast<long long>(u), n_in - 1);
            const long long i1 = std::min(i0 + 1, n_in - 1);
            const double f = u - static_cast<double>(i0);
            t.index = {i0, i1};
            t.weight = {1.0 - f, f};
        } else {
            const double lo = static_cast<double>(i) * ratio, hi = static_cast<double>(i + 1) * ratio;
            const long long first = static_cast<long long>(lo);
            const long long last = std::min(static_cast<long long>(std::ceil(hi)), n_in);
            for (long long j = first; j < last; ++j) {
                const double overlap = std::min(hi, static_cast<double>(j + 1)) - std::max(lo, static_cast<double>(j));
                if (overlap <= 0.0) continue;
                t.index.push_back(j);
                t.weight.push_back(overlap / ratio);
            }
        }
    }
    return taps;
}

/// Resamples along one axis: `in` holds the values over the box `from` of a grid of n_in sites
/// along the axis (x fastest), the result those over the same box with the axis's range
/// [out_begin, out_end) of a grid of n_out; the other two axes kept. The box must hold every
/// input site those outputs read (source_box).
inline std::vector<float> resample_axis(const std::vector<float>& in, const Region& from, int axis, long long n_in,
                                        long long n_out, long long out_begin, long long out_end) {
    const auto a = static_cast<std::size_t>(axis);
    Region onto = from;
    onto.begin[a] = out_begin;
    onto.end[a] = out_end;
    const Extents fe = from.extents(), to = onto.extents();
    const std::vector<Taps> taps = axis_taps(n_in, n_out);
    // Distance between neighbours along the axis in the input.
    const std::size_t in_stride = axis == 0   ? 1
                                  : axis == 1 ? static_cast<std::size_t>(fe.nx)
                                              : static_cast<std::size_t>(fe.nx * fe.ny);
    std::vector<float> out(to.sites());
    for (long long z = 0; z < to.nz; ++z)
        for (long long y = 0; y < to.ny; ++y)
            for (long long x = 0; x < to.nx; ++x) {
                const long long along = (axis == 0 ? x : axis == 1 ? y : z) + out_begin;
                // The input site with this output site's coordinates, along the axis at 0.
                const std::size_t base = fe.site(axis == 0 ? 0 : x, axis == 1 ? 0 : y, axis == 2 ? 0 : z);
                const Taps& t = taps[static_cast<std::size_t>(along)];
                double sum = 0.0;
                for (std::size_t k = 0; k < t.index.size(); ++k)
                    sum += t.weight[k] *
                           static_cast<double>(
                               in[base + static_cast<std::size_t>(t.index[k] - from.begin[a]) * in_stride]);
                out[to.site(x, y, z)] = static_cast<float>(sum);
            }
    return out;
}

}  // namespace detail

/// The box of a source grid's sites that resampling it onto the sites `out` of a target grid
/// reads (detail::axis_taps): a rank's part of a volume file, read alone (lbl/mpi/).
inline Region source_box(const Extents& source, const Extents& target, const Region& out) {
    Region box;
    for (int axis = 0; axis < 3; ++axis) {
        const auto a = static_cast<std::size_t>(axis);
        const std::vector<detail::Taps> taps = detail::axis_taps(source[axis], target[axis]);
        box.begin[a] = source[axis];
        box.end[a] = 0;
        for (long long i = out.begin[a]; i < out.end[a]; ++i)
            for (long long j : taps[static_cast<std::size_t>(i)].index) {
                box.begin[a] = std::min(box.begin[a], j);
                box.end[a] = std::max(box.end[a], j + 1);
            }
    }
    return box;
}

/// The values over the sites `out` of a target grid resampled from those over the box `box` of a
/// source grid (single channel, x fastest), as resample gives them there, bit for bit: the box
/// must hold source_box(source, target, out).
inline std::vector<float> resample_part(std::vector<float> values, const Extents& source, Region box,
                                        const Extents& target, const Region& out) {
    if (values.size() != box.extents().sites())
        throw std::invalid_argument("a volume part of " + std::to_string(values.size()) + " values for " +
                                    std::to_string(box.extents().sites()) + " voxels");
    const Region needed = source_box(source, target, out);
    for (std::size_t a = 0; a < 3; ++a)
        if (needed.begin[a] < box.begin[a] || needed.end[a] > box.end[a])
            throw std::invalid_argument("a volume part lacks voxels that resampling it reads");
    // The filter is separable: one axis at a time.
    for (int axis = 0; axis < 3; ++axis) {
        const auto a = static_cast<std::size_t>(axis);
        if (source[axis] == target[axis] && box.begin[a] == out.begin[a] && box.end[a] == out.end[a]) continue;  // kept
        values = detail::resample_axis(values, box, axis, source[axis], target[axis], out.begin[a], out.end[a]);
        box.begin[a] = out.begin[a];
        box.end[a] = out.end[a];
    }
    return values;
}

/// The single-channel volume src on a target x fastest grid over the same
/// box: on each axis, linear interpolation where the target is at least as
/// fine as the source (so trilinear when enlarging) and a box filter where it
/// is coarser (detail::axis_taps). Both keep values within the source's
/// range. Throws std::invalid_argument for more than one channel or a
/// malformed volume.
inline std::vector<float> resample(const GridVolume& src, Extents target) {
    if (src.channels != 1)
        throw std::invalid_argument("resample reads single-channel volumes; this one has " +
                                    std::to_string(src.channels) + " channels");
    src.extents.validate();
    target.validate();
    if (src.values.size() != src.extents.sites())
        throw std::invalid_argument("volume has " + std::to_string(src.values.size()) + " values for " +
                                    std::to_string(src.extents.sites()) + " voxels");
    return resample_part(src.values, src.extents, Region::whole(src.extents), target, Region::whole(target));
}

/// A volume whose up axis is y (Houdini's and Blender's exporters) turned a quarter about x so
/// that its y points up along z: a rotation, not a mirror, so that nothing is seen the wrong way
/// round. Old (x, y, z) lands at new (x, nz - 1 - z, y) of new extents nx x nz x ny; the
/// bounding box turns with it. Throws std::invalid_argument for a malformed volume.
inline GridVolume y_up_to_z_up(const GridVolume& in) {
    const Extents& e = in.extents;
    e.validate();
    if (in.channels < 1 || in.values.size() != e.sites() * std::size_t(in.channels))
        throw std::invalid_argument("volume has " + std::to_string(in.values.size()) + " values for " +
                                    std::to_string(e.sites()) + " voxels of " + std::to_string(in.channels) +
                                    " channels");
    GridVolume out = in;
    out.extents = Extents{e.nx, e.nz, e.ny};
    const auto channels = std::size_t(in.channels);
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const std::size_t from = e.site(x, y, z) * channels;
                const std::size_t to = out.extents.site(x, e.nz - 1 - z, y) * channels;
                for (std::size_t c = 0; c < channels; ++c) out.values[to + c] = in.values[from + c];
            }
    const auto& b = in.bounds;  // xmin ymin zmin xmax ymax zmax
    out.bounds = {b[0], -b[5], b[1], b[3], -b[2], b[4]};
    return out;
}

/// The voxels of a y-up volume of extents `y_up` that y_up_to_z_up turns into the voxels `z_up` of
/// the turned volume.
inline Region y_up_box(const Region& z_up, const Extents& y_up) {
    return {{z_up.begin[0], z_up.begin[2], y_up.nz - z_up.end[1]}, {z_up.end[0], z_up.end[2], y_up.nz - z_up.begin[1]}};
}

/// The values over the voxels `box` of a y-up volume of extents `y_up` (single channel, x fastest),
/// turned as y_up_to_z_up turns the whole: the values over `turned` of the turned volume.
inline std::vector<float> y_up_to_z_up(const std::vector<float>& values, const Extents& y_up, const Region& box,
                                       Region& turned) {
    turned = {{box.begin[0], y_up.nz - box.end[2], box.begin[1]}, {box.end[0], y_up.nz - box.begin[2], box.end[1]}};
    const Extents e = box.extents();
    if (values.size() != e.sites()) throw std::invalid_argument("a volume part of another size than its box");
    std::vector<float> out(values.size());
    for (long long z = box.begin[2]; z < box.end[2]; ++z)
        for (long long y = box.begin[1]; y < box.end[1]; ++y)
            for (long long x = box.begin[0]; x < box.end[0]; ++x)
                out[turned.site(x, y_up.nz - 1 - z, y)] = values[box.site(x, y, z)];
    return out;
}

namespace detail {

/// "cloud: density at voxel (3, 4, 5) = 2.5", a voxel of a volume's part over `box`.
inline std::string density_voxel(const std::string& source_name, const Region& box, std::size_t i, float v) {
    const Extents e = box.extents();
    const long long s = static_cast<long long>(i);
    std::ostringstream text;
    text << source_name << ": density at voxel (" << box.begin[0] + s % e.nx << ", " << box.begin[1] + s / e.nx % e.ny
         << ", " << box.begin[2] + s / e.nx / e.ny << ") = " << v;
    return text.str();
}

}  // namespace detail

/// The largest of the values over the voxels `box` of a volume (x fastest), which must be finite
/// and not negative, and where it is; with normalize unset, values above 1 are refused. Throws
/// std::invalid_argument starting with source_name and naming the first bad voxel and its value.
/// A volume read in parts is checked part by part, each then divided by the largest of all
/// (prepare_density for the whole).
inline float density_maximum(const std::vector<float>& values, const Region& box, bool normalize,
                             const std::string& source_name) {
    const Extents e = box.extents();
    if (values.size() != e.sites())
        throw std::invalid_argument(source_name + ": " + std::to_string(values.size()) + " values for " +
                                    std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz) +
                                    " voxels");
    std::size_t max_at = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
        const float v = values[i];
        if (!std::isfinite(v))
            throw std::invalid_argument(detail::density_voxel(source_name, box, i, v) + " is not a finite number");
        if (v < 0.0f)
            throw std::invalid_argument(detail::density_voxel(source_name, box, i, v) +
                                        " is negative; densities lie in [0, 1]");
        if (v > values[max_at]) max_at = i;
    }
    const float max = values.empty() ? 0.0f : values[max_at];
    if (max > 1.0f && !normalize)
        throw std::invalid_argument(detail::density_voxel(source_name, box, max_at, max) +
                                    ", the maximum, is above 1, the densest medium; "
                                    "--normalize divides every value by it");
    return max;
}

/// Makes values (x fastest over extents) a density in [0, 1]. NaN, infinite
/// and negative values are always refused, as are values above 1 unless
/// normalize is set, in which case every value is divided by the maximum (the
/// maximum becomes exactly 1). An all-zero volume is a valid, empty medium and
/// comes back as it is, normalized or not. Errors are std::invalid_argument
/// starting with source_name and naming the first bad voxel and its value.
inline std::vector<float> prepare_density(std::vector<float> values, const Extents& extents, bool normalize,
                                          const std::string& source_name) {
    const float max = density_maximum(values, Region::whole(extents), normalize, source_name);
    if (normalize && max > 0.0f)
        for (float& v : values) v /= max;
    return values;
}

}  // namespace lbl::io
