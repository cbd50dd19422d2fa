#pragma once
// OpenVDB volumes (.vdb): a float or double grid read into a dense
// GridVolume over its active voxels, and dense float grids written as sparse
// fog volumes. Needs the OpenVDB library (link lbl::openvdb) and POSIX.
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>

#include "lbl/core/extents.hpp"
#include "lbl/core/system_memory.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/io/atomic_file.hpp"
#include "lbl/io/child_process.hpp"
#include "lbl/io/input_file.hpp"
#include "lbl/io/mitsuba_vol.hpp"
#include "lbl/io/vdb_layout.hpp"

namespace lbl::io {

/// One grid to write: values x fastest over extents, voxel i at world
/// [i, i + 1) * voxel_size on each axis.
struct VdbGrid {
    std::string name;
    Extents extents;
    double voxel_size = 1.0;
    std::span<const float> values;
    /// The index coordinates of its first voxel: a part of a larger lattice is placed where it lies
    /// in it (each rank's block, mpi/).
    std::array<long long, 3> origin{0, 0, 0};
};

namespace detail {

/// OpenVDB's grid and transform types must be registered before any file is read or written.
inline void initialize_openvdb() {
    static const bool initialized = [] {
        openvdb::initialize();
        return true;
    }();
    (void)initialized;
}

/// The value type a grid type holds ("float", "vec3s"), or the type's own name where OpenVDB does not know it.
inline std::string vdb_value_type(const VdbGridLayout& grid) {
    if (!openvdb::GridBase::isRegistered(grid.type)) return grid.type;
    return openvdb::GridBase::createGrid(grid.type)->valueType();
}

inline bool is_scalar_entry(const VdbGridLayout& grid) {
    return grid.type == "Tree_float_5_4_3" || grid.type == "Tree_double_5_4_3";
}

/// "'density' (double), 'vel' (vec3s)", for errors that tell what a file holds.
inline std::string describe_grids(const std::vector<VdbGridLayout>& grids) {
    if (grids.empty()) return "no grids";
    std::string text;
    for (const auto& grid : grids) {
        if (!text.empty()) text += ", ";
        text += "'" + grid.name + "' (" + vdb_value_type(grid) + ")";
    }
    return text;
}

/// The grid's index axes as lbl takes them: each index axis along one world
/// axis (no rotation or shear), all voxels cubes; flipped[a] where index a
/// runs against its world axis. Anything else is refused naming the transform.
struct VdbAxes {
    std::array<bool, 3> flipped{};
};

inline VdbAxes check_vdb_axes(const VdbTransform& t, const std::string& path, const std::string& which) {
    auto fail = [&](const std::string& what) {
        return std::runtime_error(path + ": " + which + " has a transform (" + t.map_type + ") " + what);
    };
    auto m = [&](int row, int column) { return t.matrix[static_cast<std::size_t>(row * 4 + column)]; };
    if (m(0, 3) != 0.0 || m(1, 3) != 0.0 || m(2, 3) != 0.0 || m(3, 3) != 1.0) throw fail("that is not affine");
    const std::array<double, 3> diagonal{m(0, 0), m(1, 1), m(2, 2)};
    for (int a = 0; a < 3; ++a)
        if (diagonal[static_cast<std::size_t>(a)] == 0.0)
            throw fail("with a zero scale along index axis " + std::string(1, "xyz"[a]));
    const double largest = std::max({std::abs(diagonal[0]), std::abs(diagonal[1]), std::abs(diagonal[2])});
    for (int row = 0; row < 3; ++row)
        for (int column = 0; column < 3; ++column)
            if (row != column && std::abs(m(row, column)) > 1e-9 * largest)
                throw fail("that rotates or shears the grid; only grids along the world axes are read");
    const double smallest = std::min({std::abs(diagonal[0]), std::abs(diagonal[1]), std::abs(diagonal[2])});
    if (largest - smallest > 1e-6 * largest)
        throw fail("whose voxels are " + format_value(std::abs(diagonal[0])) + " x " +
                   format_value(std::abs(diagonal[1])) + " x " + format_value(std::abs(diagonal[2])) +
                   ", not cubes; lbl's lattice sites are cubes, so resample the grid to cubic voxels first");
    VdbAxes axes;
    for (std::size_t a = 0; a < 3; ++a) axes.flipped[a] = diagonal[a] < 0.0;
    return axes;
}

/// What the reading process sends: a tag, then a message or the active box and its values.
enum class VdbAnswer : char { corrupt = 'C', grid_problem = 'G', volume = 'V' };

inline void send_message(ChildWriter& out, VdbAnswer tag, const std::string& text) {
    const auto length = static_cast<std::uint32_t>(std::min<std::size_t>(text.size(), 4096));
    (void)(out.write_value(tag) && out.write_value(length) && out.write(text.data(), length));
}

/// In the reading process: the grid's values over its active voxel box,
/// index order x fastest, inactive voxels as the background, as OpenVDB's own
/// tools take them. Serial throughout: no TBB work in a forked process.
template <class GridT>
void send_active_box(const GridT& grid, ChildWriter& out) {
    openvdb::CoordBBox box;
    bool any = false;
    for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
        openvdb::CoordBBox item;
        it.getBoundingBox(item);  // a voxel, or an active tile's block
        box.expand(item);
        any = true;
    }
    if (!any) return send_message(out, VdbAnswer::grid_problem, "has no active voxels");
    const std::array<std::int32_t, 6> header{box.min().x(), box.min().y(), box.min().z(),
                                             box.max().x(), box.max().y(), box.max().z()};
    if (!out.write_value(VdbAnswer::volume) || !out.write_value(header)) return;
    const float background = static_cast<float>(grid.background());
    const auto voxels = grid.getConstAccessor();
    std::array<float, 4096> chunk;
    std::size_t filled = 0;
    for (int z = box.min().z(); z <= box.max().z(); ++z)
        for (int y = box.min().y(); y <= box.max().y(); ++y)
            for (int x = box.min().x(); x <= box.max().x(); ++x) {
                typename GridT::ValueType v;
                chunk[filled++] = voxels.probeValue(openvdb::Coord(x, y, z), v) ? static_cast<float>(v) : background;
                if (filled == chunk.size()) {
                    if (!out.write(chunk.data(), sizeof(float) * filled)) return;
                    filled = 0;
                }
            }
    (void)out.write(chunk.data(), sizeof(float) * filled);
}

/// In the reading process: OpenVDB reads the grid, and its values or its failure go to the parent.
inline void read_grid_in_child(const std::string& path, const VdbGridLayout& entry, ChildWriter& out) {
    openvdb::GridBase::Ptr grid;
    try {
        openvdb::io::File file(path);
        // Read whole rather than mapped, so that a damaged file is an
        // exception here and not a fault when a voxel is touched.
        file.open(false);
        grid = file.readGrid(openvdb::io::GridDescriptor::nameAsString(entry.unique_name));
        file.close();
    } catch (const std::bad_alloc&) {
        return send_message(out, VdbAnswer::corrupt, "it asks for more memory than the file's size allows");
    } catch (const std::exception& e) {
        return send_message(out, VdbAnswer::corrupt, e.what());
    }
    if (const auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) return send_active_box(*g, out);
    if (const auto g = openvdb::gridPtrCast<openvdb::DoubleGrid>(grid)) return send_active_box(*g, out);
    send_message(out, VdbAnswer::grid_problem, "changed type between its metadata and its data");
}

/// Limits on the reading process: OpenVDB's tree of a sound file needs a
/// small multiple of the file's size (a leaf holds at most 4 kB for its 64
/// bytes of mask in the file); more is a file that lies about its sizes.
inline ChildLimits vdb_read_limits(std::int64_t file_bytes) {
    ChildLimits limits;
    const double bytes = static_cast<double>(file_bytes);
    limits.seconds = 60.0 + bytes / 4e6;
    limits.memory_bytes = (std::uint64_t{2} << 30) + 128 * static_cast<std::uint64_t>(std::max<std::int64_t>(0, file_bytes));
    return limits;
}

}  // namespace detail

/// Reads one float or double grid of a .vdb file: the one named grid_name,
/// or, when grid_name is empty, the one named "density", else the first
/// float or double grid in the file (the first of repeated names). The result
/// covers the grid's active voxel bounding box (extents = its size, values as
/// float, x fastest from its lowest world corner, inactive voxels = the grid's
/// background) and bounds is that box in world space. The grid's transform
/// must keep its index axes along the world axes with cubic voxels; an axis of
/// negative scale is read in increasing world order, so the volume keeps its
/// orientation. Throws std::runtime_error starting with path and saying what is
/// wrong: a missing or unreadable file, one that is not VDB, truncated or
/// corrupt, that has no such grid (listing the grids it has), a grid with no
/// active voxels, or a transform that is not one of those.
///
/// Every count and length that lbl can parse (header, metadata, grid list,
/// the grid's metadata, transform and root) is checked against the file
/// first; OpenVDB then reads the grid in a child process under a memory and a
/// time limit, so that a file which still crashes or exhausts it is reported
/// as corrupt instead of ending the caller (POSIX only).
inline GridVolume read_vdb(const std::string& path, const std::string& grid_name = "") {
    auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
    const detail::VdbLayout layout = detail::read_vdb_layout(path);
    const std::vector<detail::VdbGridLayout>& listed = layout.grids;
    detail::initialize_openvdb();

    const detail::VdbGridLayout* chosen = nullptr;
    if (!grid_name.empty()) {
        for (const auto& entry : listed)
            if (!chosen && entry.name == grid_name) chosen = &entry;
        if (!chosen) throw fail("no grid named '" + grid_name + "'; the file has " + detail::describe_grids(listed));
        if (!detail::is_scalar_entry(*chosen))
            throw fail("grid '" + grid_name + "' holds " + detail::vdb_value_type(*chosen) +
                       " values; only float and double grids are read");
    } else {
        for (const auto& entry : listed) {
            if (!detail::is_scalar_entry(entry)) continue;
            if (!chosen) chosen = &entry;
            if (entry.name == "density") {
                chosen = &entry;
                break;
            }
        }
        if (!chosen) throw fail("no scalar (float or double) grid; the file has " + detail::describe_grids(listed));
    }
    const std::string which = "grid '" + chosen->name + "'";
    const detail::VdbTransform transform = detail::check_vdb_grid(path, layout, *chosen);
    const detail::VdbAxes axes = detail::check_vdb_axes(transform, path, which);
    const std::string corrupt = "the VDB file is corrupt: " + which + " does not read (";

    const std::int64_t file_bytes = static_cast<std::int64_t>(regular_file_size(path));
    GridVolume volume;
    std::array<std::int32_t, 6> box{};
    try {
        detail::run_in_child(
            detail::vdb_read_limits(file_bytes),
            [&](detail::ChildWriter& out) { detail::read_grid_in_child(path, *chosen, out); },
            [&](detail::ChildReader& in) {
                const auto tag = in.read_value<detail::VdbAnswer>();
                if (tag != detail::VdbAnswer::volume) {
                    const auto length = in.read_value<std::uint32_t>();
                    std::string text(std::min<std::uint32_t>(length, 4096), '\0');
                    in.read(text.data(), text.size());
                    if (tag == detail::VdbAnswer::grid_problem) throw fail(which + " " + text);
                    throw fail(corrupt + text + ")");
                }
                box = in.read_value<std::array<std::int32_t, 6>>();
                const long long nx = 1LL + box[3] - box[0], ny = 1LL + box[4] - box[1], nz = 1LL + box[5] - box[2];
                volume.extents = Extents{nx, ny, nz};
                try {
                    volume.extents.validate();
                    // A few bytes of file can claim a box of terabytes: refused before allocating.
                    const double bytes = static_cast<double>(volume.extents.sites()) * sizeof(float);
                    if (const double memory = physical_memory_bytes(); memory > 0 && bytes > memory) {
                        char text[160];
                        std::snprintf(text, sizeof text, "%lld x %lld x %lld voxels, %.1f GiB densely, more than the %.1f GiB",
                                      nx, ny, nz, bytes / 1073741824.0, memory / 1073741824.0);
                        throw fail(which + " spans " + text + " of memory this machine has");
                    }
                    volume.values.assign(volume.extents.sites(), 0.0f);
                } catch (const std::invalid_argument& e) {
                    throw fail(which + " spans too many voxels to hold densely: " + std::string(e.what()));
                } catch (const std::bad_alloc&) {
                    throw fail(which + " spans " + std::to_string(nx) + " x " + std::to_string(ny) + " x " +
                               std::to_string(nz) + " voxels, too many to hold densely");
                }
                // Index order x fastest; an axis of negative scale lands reversed.
                std::vector<float> row(static_cast<std::size_t>(nx));
                for (long long z = 0; z < nz; ++z)
                    for (long long y = 0; y < ny; ++y) {
                        in.read(row.data(), row.size() * sizeof(float));
                        const long long wy = axes.flipped[1] ? ny - 1 - y : y, wz = axes.flipped[2] ? nz - 1 - z : z;
                        float* out = volume.values.data() + volume.extents.site(0, wy, wz);
                        if (axes.flipped[0])
                            std::reverse_copy(row.begin(), row.end(), out);
                        else
                            std::copy(row.begin(), row.end(), out);
                    }
                in.finish();
                return 0;
            });
    } catch (const detail::ChildFailure& e) {
        throw fail(corrupt + "OpenVDB's reading process failed: " + e.what() + ")");
    }

    // OpenVDB puts voxel centres on integer index coordinates, so the box's
    // faces lie half a voxel out; the world box bounds its eight transformed corners.
    std::array<double, 3> world_lo, world_hi;
    world_lo.fill(std::numeric_limits<double>::infinity());
    world_hi.fill(-std::numeric_limits<double>::infinity());
    for (int corner = 0; corner < 8; ++corner) {
        const std::array<double, 3> index{(corner & 1 ? box[3] + 0.5 : box[0] - 0.5),
                                          (corner & 2 ? box[4] + 0.5 : box[1] - 0.5),
                                          (corner & 4 ? box[5] + 0.5 : box[2] - 0.5)};
        for (std::size_t a = 0; a < 3; ++a) {
            double world = transform.matrix[12 + a];
            for (std::size_t i = 0; i < 3; ++i) world += index[i] * transform.matrix[i * 4 + a];
            world_lo[a] = std::min(world_lo[a], world);
            world_hi[a] = std::max(world_hi[a], world);
        }
    }
    for (std::size_t a = 0; a < 3; ++a) {
        volume.bounds[a] = static_cast<float>(world_lo[a]);
        volume.bounds[a + 3] = static_cast<float>(world_hi[a]);
        if (!std::isfinite(volume.bounds[a]) || !std::isfinite(volume.bounds[a + 3]) ||
            !(volume.bounds[a] < volume.bounds[a + 3]))
            throw fail(which + " has a transform (" + transform.map_type + ") that puts its box at world " +
                       format_value(world_lo[a]) + " to " + format_value(world_hi[a]) + " along " +
                       std::string(1, "xyz"[a]) + ", beyond what a float holds apart");
    }
    return volume;
}

/// Writes grids to one .vdb file as float fog volumes, background 0, the
/// voxels of value 0 left inactive (so reading a grid back gives the box of
/// its non-zero voxels); the file appears whole or not at all
/// (write_atomically). Throws std::invalid_argument starting with path for
/// an empty list, an empty or repeated name, a bad voxel size or a values
/// count that is not the extents' site count, and std::runtime_error when
/// the file cannot be written.
inline void write_vdb(const std::string& path, const std::vector<VdbGrid>& grids) {
    auto invalid = [&](const std::string& what) { return std::invalid_argument(path + ": " + what); };
    if (grids.empty()) throw invalid("no grids to write");
    std::set<std::string> names;
    for (std::size_t i = 0; i < grids.size(); ++i) {
        const VdbGrid& g = grids[i];
        const std::string which = g.name.empty() ? "grid " + std::to_string(i) : "grid '" + g.name + "'";
        if (g.name.empty()) throw invalid(which + " has an empty name");
        if (!names.insert(g.name).second) throw invalid("two grids are named '" + g.name + "'");
        try {
            g.extents.validate();
        } catch (const std::invalid_argument& e) {
            throw invalid(which + ": " + e.what());
        }
        if (std::max({g.extents.nx + g.origin[0], g.extents.ny + g.origin[1], g.extents.nz + g.origin[2]}) > INT_MAX ||
            std::min({g.origin[0], g.origin[1], g.origin[2]}) < 0)
            throw invalid(which + " is wider than OpenVDB's 32-bit voxel coordinates reach");
        if (!(g.voxel_size > 0.0) || !std::isfinite(g.voxel_size))
            throw invalid(which + ": voxel size " + format_value(g.voxel_size) + " is not a positive number");
        if (g.values.size() != g.extents.sites())
            throw invalid(which + " has " + std::to_string(g.values.size()) + " values for " +
                          std::to_string(g.extents.nx) + " x " + std::to_string(g.extents.ny) + " x " +
                          std::to_string(g.extents.nz) + " = " + std::to_string(g.extents.sites()) + " voxels");
    }

    detail::initialize_openvdb();
    openvdb::GridPtrVec out;
    for (const VdbGrid& g : grids) {
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName(g.name);
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        // Voxel centres sit at integer index coordinates: half a voxel on, the
        // grid's box starts at the world origin.
        auto transform = openvdb::math::Transform::createLinearTransform(g.voxel_size);
        transform->postTranslate(openvdb::Vec3d(0.5 * g.voxel_size));
        grid->setTransform(transform);
        auto voxels = grid->getAccessor();
        for (long long z = 0; z < g.extents.nz; ++z)
            for (long long y = 0; y < g.extents.ny; ++y)
                for (long long x = 0; x < g.extents.nx; ++x) {
                    const float v = g.values[g.extents.site(x, y, z)];
                    if (v == 0.0f) continue;
                    voxels.setValueOn(
                        openvdb::Coord(static_cast<int>(x + g.origin[0]), static_cast<int>(y + g.origin[1]),
                                       static_cast<int>(z + g.origin[2])),
                        v);
                }
        out.push_back(grid);
    }
    write_atomically(path, [&](const std::string& temp) {
        try {
            openvdb::io::File file(temp);
            file.write(out);
            file.close();
        } catch (const std::exception& e) {
            throw std::runtime_error(path + ": cannot write the VDB file (" + e.what() + ")");
        }
        // OpenVDB does not check its writes: a full disk leaves a short file,
        // caught here before it replaces anything.
        try {
            (void)detail::read_vdb_layout(temp);
        } catch (const std::exception& e) {
            throw std::runtime_error(path + ": the VDB file did not write whole (" + std::string(e.what()) + ")");
        }
    });
}

}  // namespace lbl::io
