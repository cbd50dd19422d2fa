#pragma once
// OpenVDB volumes (.vdb): a float or double grid read into a dense
// GridVolume over its active voxels, and dense float grids written as sparse
// fog volumes. Needs the OpenVDB library (link lbl::openvdb) and POSIX.
#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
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

/// What the reading process is asked for: the active voxel box and the values over it (a whole
/// volume), the box alone, or the values over a given index box (a part of the volume).
enum class VdbRequest { box_and_values, box, values };

/// The grid's active voxel box (a voxel, or an active tile's block, each); false where none is active.
template <class GridT>
bool active_box(const GridT& grid, openvdb::CoordBBox& box) {
    bool any = false;
    for (auto it = grid.tree().cbeginValueOn(); it; ++it) {
        openvdb::CoordBBox item;
        it.getBoundingBox(item);
        box.expand(item);
        any = true;
    }
    return any;
}

/// The values over an index box, x fastest, inactive voxels as the background, as OpenVDB's own
/// tools take them.
template <class GridT>
void send_values(const GridT& grid, const std::array<std::int32_t, 6>& box, ChildWriter& out) {
    const float background = static_cast<float>(grid.background());
    const auto voxels = grid.getConstAccessor();
    std::array<float, 4096> chunk;
    std::size_t filled = 0;
    for (int z = box[2]; z <= box[5]; ++z)
        for (int y = box[1]; y <= box[4]; ++y)
            for (int x = box[0]; x <= box[3]; ++x) {
                typename GridT::ValueType v;
                chunk[filled++] = voxels.probeValue(openvdb::Coord(x, y, z), v) ? static_cast<float>(v) : background;
                if (filled == chunk.size()) {
                    if (!out.write(chunk.data(), sizeof(float) * filled)) return;
                    filled = 0;
                }
            }
    (void)out.write(chunk.data(), sizeof(float) * filled);
}

/// In the reading process: the answer to a request of a read grid. Serial throughout: no TBB work
/// in a forked process.
template <class GridT>
void answer(const GridT& grid, VdbRequest request, const std::array<std::int32_t, 6>& part, ChildWriter& out) {
    if (request == VdbRequest::values) {
        if (out.write_value(VdbAnswer::volume)) send_values(grid, part, out);
        return;
    }
    openvdb::CoordBBox box;
    if (!active_box(grid, box)) return send_message(out, VdbAnswer::grid_problem, "has no active voxels");
    const std::array<std::int32_t, 6> header{box.min().x(), box.min().y(), box.min().z(),
                                             box.max().x(), box.max().y(), box.max().z()};
    if (!out.write_value(VdbAnswer::volume) || !out.write_value(header)) return;
    if (request == VdbRequest::box_and_values) send_values(grid, header, out);
}

/// The world box over an index box's voxels, `pad` voxels wider on every side: OpenVDB puts voxel
/// centres on integer index coordinates, so the box's faces lie half a voxel out; the world box
/// bounds its eight transformed corners.
inline std::pair<std::array<double, 3>, std::array<double, 3>> world_box(const VdbTransform& transform,
                                                                         const std::array<std::int32_t, 6>& box,
                                                                         double pad = 0.0) {
    std::array<double, 3> lo, hi;
    lo.fill(std::numeric_limits<double>::infinity());
    hi.fill(-std::numeric_limits<double>::infinity());
    for (int corner = 0; corner < 8; ++corner) {
        const std::array<double, 3> index{(corner & 1 ? box[3] + 0.5 + pad : box[0] - 0.5 - pad),
                                          (corner & 2 ? box[4] + 0.5 + pad : box[1] - 0.5 - pad),
                                          (corner & 4 ? box[5] + 0.5 + pad : box[2] - 0.5 - pad)};
        for (std::size_t a = 0; a < 3; ++a) {
            double world = transform.matrix[12 + a];
            for (std::size_t i = 0; i < 3; ++i) world += index[i] * transform.matrix[i * 4 + a];
            lo[a] = std::min(lo[a], world);
            hi[a] = std::max(hi[a], world);
        }
    }
    return {lo, hi};
}

/// In the reading process: OpenVDB reads the grid (for a part, only the leaves near its box), and
/// the answer or its failure goes to the parent.
inline void read_grid_in_child(const std::string& path, const VdbGridLayout& entry, const VdbTransform& transform,
                               VdbRequest request, const std::array<std::int32_t, 6>& part, ChildWriter& out) {
    openvdb::GridBase::Ptr grid;
    try {
        openvdb::io::File file(path);
        // Read whole rather than mapped, so that a damaged file is an
        // exception here and not a fault when a voxel is touched.
        file.open(false);
        const std::string name = openvdb::io::GridDescriptor::nameAsString(entry.unique_name);
        if (request == VdbRequest::values) {
            // A voxel wider than the part, so that the clip keeps every voxel of it as it is.
            const auto [lo, hi] = world_box(transform, part, 1.0);
            grid = file.readGrid(
                name, openvdb::BBoxd(openvdb::Vec3d(lo[0], lo[1], lo[2]), openvdb::Vec3d(hi[0], hi[1], hi[2])));
        } else {
            grid = file.readGrid(name);
        }
        file.close();
    } catch (const std::bad_alloc&) {
        return send_message(out, VdbAnswer::corrupt, "it asks for more memory than the file's size allows");
    } catch (const std::exception& e) {
        return send_message(out, VdbAnswer::corrupt, e.what());
    }
    if (const auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) return answer(*g, request, part, out);
    if (const auto g = openvdb::gridPtrCast<openvdb::DoubleGrid>(grid)) return answer(*g, request, part, out);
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

/// OpenVDB's grid and transform types must be registered before any file is read or written.
inline void initialize_openvdb() {
    static const bool initialized = [] {
        openvdb::initialize();
        return true;
    }();
    (void)initialized;
}

namespace detail {

/// The grid read_vdb reads from a file, checked: its entry, transform and axes.
struct VdbChoice {
    VdbLayout layout;
    VdbGridLayout entry;
    VdbTransform transform;
    VdbAxes axes;
    std::string which;  ///< "grid 'density'"
};

inline VdbChoice choose_vdb_grid(const std::string& path, const std::string& grid_name) {
    auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
    VdbChoice choice;
    choice.layout = read_vdb_layout(path);
    const std::vector<VdbGridLayout>& listed = choice.layout.grids;
    initialize_openvdb();
    const VdbGridLayout* chosen = nullptr;
    if (!grid_name.empty()) {
        for (const auto& entry : listed)
            if (!chosen && entry.name == grid_name) chosen = &entry;
        if (!chosen) throw fail("no grid named '" + grid_name + "'; the file has " + describe_grids(listed));
        if (!is_scalar_entry(*chosen))
            throw fail("grid '" + grid_name + "' holds " + vdb_value_type(*chosen) +
                       " values; only float and double grids are read");
    } else {
        for (const auto& entry : listed) {
            if (!is_scalar_entry(entry)) continue;
            if (!chosen) chosen = &entry;
            if (entry.name == "density") {
                chosen = &entry;
                break;
            }
        }
        if (!chosen) throw fail("no scalar (float or double) grid; the file has " + describe_grids(listed));
    }
    choice.entry = *chosen;
    choice.which = "grid '" + chosen->name + "'";
    choice.transform = check_vdb_grid(path, choice.layout, choice.entry);
    choice.axes = check_vdb_axes(choice.transform, path, choice.which);
    return choice;
}

/// OpenVDB reads the chosen grid in a child process, under limits; `parent` reads its answer
/// after the tag, which carries a message where the grid could not be read.
template <class Parent>
void read_in_child(const std::string& path, const VdbChoice& choice, VdbRequest request,
                   const std::array<std::int32_t, 6>& part, Parent&& parent) {
    auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
    const std::string corrupt = "the VDB file is corrupt: " + choice.which + " does not read (";
    const std::int64_t file_bytes = static_cast<std::int64_t>(regular_file_size(path));
    try {
        run_in_child(
            vdb_read_limits(file_bytes),
            [&](ChildWriter& out) { read_grid_in_child(path, choice.entry, choice.transform, request, part, out); },
            [&](ChildReader& in) {
                const auto tag = in.read_value<VdbAnswer>();
                if (tag != VdbAnswer::volume) {
                    const auto length = in.read_value<std::uint32_t>();
                    std::string text(std::min<std::uint32_t>(length, 4096), '\0');
                    in.read(text.data(), text.size());
                    if (tag == VdbAnswer::grid_problem) throw fail(choice.which + " " + text);
                    throw fail(corrupt + text + ")");
                }
                parent(in);
                in.finish();
                return 0;
            });
    } catch (const ChildFailure& e) {
        throw fail(corrupt + "OpenVDB's reading process failed: " + e.what() + ")");
    }
}

/// The volume's extents of an active index box, refused where it cannot be held densely.
inline Extents active_extents(const std::string& path, const std::string& which,
                              const std::array<std::int32_t, 6>& box) {
    auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
    const long long nx = 1LL + box[3] - box[0], ny = 1LL + box[4] - box[1], nz = 1LL + box[5] - box[2];
    const Extents extents{nx, ny, nz};
    try {
        extents.validate();
    } catch (const std::invalid_argument& e) {
        throw fail(which + " spans too many voxels to hold densely: " + std::string(e.what()));
    }
    return extents;
}

/// Reads the values over the volume's voxels `part` (x fastest, world order) from the index box
/// they come from, rows in index order; an axis of negative scale lands reversed.
inline void receive_part(ChildReader& in, const VdbAxes& axes, const Extents& part, std::vector<float>& values) {
    std::vector<float> row(static_cast<std::size_t>(part.nx));
    for (long long z = 0; z < part.nz; ++z)
        for (long long y = 0; y < part.ny; ++y) {
            in.read(row.data(), row.size() * sizeof(float));
            const long long wy = axes.flipped[1] ? part.ny - 1 - y : y, wz = axes.flipped[2] ? part.nz - 1 - z : z;
            float* out = values.data() + part.site(0, wy, wz);
            if (axes.flipped[0]) std::reverse_copy(row.begin(), row.end(), out);
            else std::copy(row.begin(), row.end(), out);
        }
}

/// The world box of the grid's active voxels, as a volume's bounds (xmin ymin zmin xmax ymax zmax).
inline std::array<float, 6> volume_bounds(const std::string& path, const VdbChoice& choice,
                                          const std::array<std::int32_t, 6>& box) {
    const auto [world_lo, world_hi] = world_box(choice.transform, box);
    std::array<float, 6> bounds{};
    for (std::size_t a = 0; a < 3; ++a) {
        bounds[a] = static_cast<float>(world_lo[a]);
        bounds[a + 3] = static_cast<float>(world_hi[a]);
        if (!std::isfinite(bounds[a]) || !std::isfinite(bounds[a + 3]) || !(bounds[a] < bounds[a + 3]))
            throw std::runtime_error(path + ": " + choice.which + " has a transform (" + choice.transform.map_type +
                                     ") that puts its box at world " + format_value(world_lo[a]) + " to " +
                                     format_value(world_hi[a]) + " along " + std::string(1, "xyz"[a]) +
                                     ", beyond what a float holds apart");
    }
    return bounds;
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
    const detail::VdbChoice choice = detail::choose_vdb_grid(path, grid_name);
    GridVolume volume;
    std::array<std::int32_t, 6> box{};
    detail::read_in_child(path, choice, detail::VdbRequest::box_and_values, box, [&](detail::ChildReader& in) {
        box = in.read_value<std::array<std::int32_t, 6>>();
        volume.extents = detail::active_extents(path, choice.which, box);
        const Extents& e = volume.extents;
        try {
            // A few bytes of file can claim a box of terabytes: refused before allocating.
            const double bytes = static_cast<double>(e.sites()) * sizeof(float);
            if (const double memory = physical_memory_bytes(); memory > 0 && bytes > memory) {
                char text[160];
                std::snprintf(text, sizeof text, "%lld x %lld x %lld voxels, %.1f GiB densely, more than the %.1f GiB",
                              e.nx, e.ny, e.nz, bytes / 1073741824.0, memory / 1073741824.0);
                throw fail(choice.which + " spans " + text + " of memory this machine has");
            }
            volume.values.assign(e.sites(), 0.0f);
        } catch (const std::bad_alloc&) {
            throw fail(choice.which + " spans " + std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " +
                       std::to_string(e.nz) + " voxels, too many to hold densely");
        }
        detail::receive_part(in, choice.axes, e, volume.values);
    });
    volume.bounds = detail::volume_bounds(path, choice, box);
    return volume;
}

/// The active voxel box of the grid read_vdb reads (index coordinates, min and max inclusive) and
/// the volume's extents over it; what read_vdb_part needs to read a part of that volume.
struct VdbActiveBox {
    std::array<std::int32_t, 6> index{};
    Extents extents;
};

/// The grid's active voxel box alone (OpenVDB reads the grid in a child process, as read_vdb).
inline VdbActiveBox read_vdb_box(const std::string& path, const std::string& grid_name = "") {
    const detail::VdbChoice choice = detail::choose_vdb_grid(path, grid_name);
    VdbActiveBox box;
    detail::read_in_child(path, choice, detail::VdbRequest::box, box.index, [&](detail::ChildReader& in) {
        box.index = in.read_value<std::array<std::int32_t, 6>>();
        box.extents = detail::active_extents(path, choice.which, box.index);
    });
    (void)detail::volume_bounds(path, choice, box.index);  // refused as read_vdb refuses it
    return box;
}

/// The values over the voxels `part` of the volume read_vdb gives (its coordinates: world order
/// from the box's lowest world corner, x fastest), bit for bit; OpenVDB reads only the leaves near
/// the part (File::readGrid clipped to its world box). `box` is the grid's read_vdb_box.
inline std::vector<float> read_vdb_part(const std::string& path, const std::string& grid_name, const VdbActiveBox& box,
                                        const Region& part) {
    const detail::VdbChoice choice = detail::choose_vdb_grid(path, grid_name);
    require_part_of(path, part, box.extents);
    // The index box the part comes from: an axis of negative scale runs from the box's high end.
    std::array<std::int32_t, 6> index{};
    for (std::size_t a = 0; a < 3; ++a) {
        const auto lo = std::int32_t(part.begin[a]), hi = std::int32_t(part.end[a] - 1);
        index[a] = choice.axes.flipped[a] ? box.index[a + 3] - hi : box.index[a] + lo;
        index[a + 3] = choice.axes.flipped[a] ? box.index[a + 3] - lo : box.index[a] + hi;
    }
    std::vector<float> values(part.extents().sites());
    detail::read_in_child(path, choice, detail::VdbRequest::values, index, [&](detail::ChildReader& in) {
        detail::receive_part(in, choice.axes, part.extents(), values);
    });
    return values;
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

    initialize_openvdb();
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
        errno = 0;
        try {
            openvdb::io::File file(temp);
            file.write(out);
            file.close();
        } catch (const std::exception& e) {
            throw std::runtime_error(path + ": cannot write the VDB file (" + e.what() + ")");
        }
        // OpenVDB does not check its writes: a full disk leaves a short file, caught here before
        // it replaces anything, named by the reason the failed write left in errno (its stream
        // writes nothing more once a write fails).
        const int written = errno;
        try {
            (void)detail::read_vdb_layout(temp);
        } catch (const std::exception& e) {
            if (written == ENOSPC || written == EFBIG || written == EDQUOT || written == EIO || written == EROFS)
                throw std::runtime_error(path + ": cannot write the VDB file (" + std::strerror(written) + ")");
            throw std::runtime_error(path + ": the VDB file did not write whole (" + std::string(e.what()) + ")");
        }
    });
}

}  // namespace lbl::io
