#pragma once
// OpenVDB volumes (.vdb): a float or double grid read into a dense
// GridVolume over its active voxels, and dense float grids written as sparse
// fog volumes. Needs the OpenVDB library: link lbl::openvdb.
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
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
#include "lbl/core/validate.hpp"
#include "lbl/io/atomic_file.hpp"
#include "lbl/io/input_file.hpp"
#include "lbl/io/mitsuba_vol.hpp"

namespace lbl::io {

/// One grid to write: values x fastest over extents, voxel i at world
/// [i, i + 1) * voxel_size on each axis.
struct VdbGrid {
    std::string name;
    Extents extents;
    double voxel_size = 1.0;
    std::span<const float> values;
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

inline bool is_scalar_grid(const openvdb::GridBase& grid) {
    return grid.isType<openvdb::FloatGrid>() || grid.isType<openvdb::DoubleGrid>();
}

/// One grid as a .vdb file lists it, in file order.
struct VdbEntry {
    std::string name;              ///< as the file names it
    std::string unique_name;       ///< what io::File::readGrid takes, "name[N]" for the N-th repeat
    openvdb::GridBase::Ptr empty;  ///< an empty grid of the entry's type
};

/// The file's list of grids, read the way io::File reads it, with the
/// checks it leaves out: io::File reads past the end of a truncated file
/// as zeros, so a short file can read without an error. Here the stream
/// must not run out, and every grid must end within the file.
class VdbTableOfContents : public openvdb::io::Archive {
public:
    std::vector<VdbEntry> read(const std::string& path) {
        auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
        std::error_code ec;
        const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path, ec));
        std::ifstream in(path, std::ios::binary);
        if (ec || !in) throw fail("cannot open the file");
        auto truncated = [&](const std::string& where) {
            return fail("the VDB file is truncated: its " + std::to_string(size) + " bytes end inside " + where);
        };
        // Each step reads with OpenVDB, then checks that the file did not run out.
        auto step = [&](const std::string& where, auto&& read) {
            try {
                read();
            } catch (const std::exception& e) {
                if (!in) throw truncated(where);
                throw fail("the VDB file is corrupt in " + where + " (" + e.what() + ")");
            }
            if (!in) throw truncated(where);
        };
        std::vector<VdbEntry> entries;
        step("its header", [&] { (void)readHeader(in); });
        if (!inputHasGridOffsets()) return entries;  // a stream-format file: io::File reads it all anyway
        std::int32_t count = 0;
        step("its metadata", [&] {
            // The stream carries the format version that the reads below depend on.
            stream_metadata_ = std::make_shared<openvdb::io::StreamMetadata>();
            stream_metadata_->setSeekable(true);
            openvdb::io::setStreamMetadataPtr(in, stream_metadata_, /*transfer=*/false);
            setFormatVersion(in);
            setLibraryVersion(in);
            setDataCompression(in);
            openvdb::MetaMap().readMeta(in);
            count = readGridCount(in);
        });
        for (std::int32_t i = 0; i < count; ++i) {
            openvdb::io::GridDescriptor descriptor;
            VdbEntry entry;
            step("the description of grid " + std::to_string(i + 1) + " of " + std::to_string(count),
                 [&] { entry.empty = descriptor.read(in); });
            entry.name = descriptor.gridName();
            entry.unique_name = openvdb::io::GridDescriptor::nameAsString(descriptor.uniqueName());
            if (descriptor.getEndPos() > size)
                throw fail("the VDB file is truncated: grid '" + entry.name + "' ends at byte " +
                           std::to_string(descriptor.getEndPos()) + ", but the file has " + std::to_string(size) +
                           " bytes");
            entries.push_back(std::move(entry));
            descriptor.seekToEnd(in);
        }
        return entries;
    }

private:
    openvdb::io::StreamMetadata::Ptr stream_metadata_;
};

inline bool is_scalar_entry(const VdbEntry& entry) { return entry.empty && is_scalar_grid(*entry.empty); }

/// "'density' (double), 'vel' (vec3s)", for errors that tell what a file holds.
inline std::string describe_grids(const std::vector<VdbEntry>& entries) {
    if (entries.empty()) return "no grids";
    std::string text;
    for (const auto& entry : entries) {
        if (!text.empty()) text += ", ";
        text += "'" + entry.name + "' (" + (entry.empty ? entry.empty->valueType() : "unknown type") + ")";
    }
    return text;
}

/// The grid's values over its active voxel box, x fastest; inactive voxels,
/// whatever value they store, read as the background, as OpenVDB's own tools take them.
template <class GridT>
GridVolume dense_active_box(const GridT& grid, const std::string& path) {
    auto fail = [&](const std::string& what) {
        return std::runtime_error(path + ": grid '" + grid.getName() + "' " + what);
    };
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    if (grid.activeVoxelCount() == 0 || box.empty()) throw fail("has no active voxels");
    const openvdb::Coord lo = box.min(), size = box.dim();
    GridVolume volume;
    volume.extents = Extents{size.x(), size.y(), size.z()};
    try {
        volume.extents.validate();
        volume.values.assign(volume.extents.sites(), static_cast<float>(grid.background()));
    } catch (const std::invalid_argument& e) {
        throw fail("spans too many voxels to hold densely: " + std::string(e.what()));
    } catch (const std::bad_alloc&) {
        throw fail("spans " + std::to_string(size.x()) + " x " + std::to_string(size.y()) + " x " +
                   std::to_string(size.z()) + " voxels, too many to hold densely");
    }
    auto set = [&](const openvdb::Coord& c, float v) {
        volume.values[volume.extents.site(c.x() - lo.x(), c.y() - lo.y(), c.z() - lo.z())] = v;
    };
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        const float v = static_cast<float>(*it);
        if (it.isVoxelValue()) {
            set(it.getCoord(), v);
            continue;
        }
        // An active tile: a constant block, inside the active box by definition.
        openvdb::CoordBBox tile;
        it.getBoundingBox(tile);
        tile.intersect(box);
        for (int z = tile.min().z(); z <= tile.max().z(); ++z)
            for (int y = tile.min().y(); y <= tile.max().y(); ++y)
                for (int x = tile.min().x(); x <= tile.max().x(); ++x) set(openvdb::Coord(x, y, z), v);
    }
    // OpenVDB puts voxel centres on integer index coordinates, so the box's
    // faces lie half a voxel out; the world box bounds its eight transformed corners.
    std::array<double, 3> world_lo, world_hi;
    world_lo.fill(std::numeric_limits<double>::infinity());
    world_hi.fill(-std::numeric_limits<double>::infinity());
    for (int corner = 0; corner < 8; ++corner) {
        const openvdb::Vec3d index((corner & 1 ? box.max().x() + 0.5 : lo.x() - 0.5),
                                   (corner & 2 ? box.max().y() + 0.5 : lo.y() - 0.5),
                                   (corner & 4 ? box.max().z() + 0.5 : lo.z() - 0.5));
        const openvdb::Vec3d world = grid.transform().indexToWorld(index);
        for (int a = 0; a < 3; ++a) {
            world_lo[static_cast<std::size_t>(a)] = std::min(world_lo[static_cast<std::size_t>(a)], world[a]);
            world_hi[static_cast<std::size_t>(a)] = std::max(world_hi[static_cast<std::size_t>(a)], world[a]);
        }
    }
    for (std::size_t a = 0; a < 3; ++a) {
        volume.bounds[a] = static_cast<float>(world_lo[a]);
        volume.bounds[a + 3] = static_cast<float>(world_hi[a]);
    }
    return volume;
}

}  // namespace detail

/// Reads one float or double grid of a .vdb file: the one named grid_name,
/// or, when grid_name is empty, the one named "density", else the first
/// float or double grid in the file (the first of repeated names). The result covers the grid's active voxel bounding
/// box (extents = its size, values as float, x fastest from its minimum
/// corner, inactive voxels = the grid's background) and bounds is that box
/// in world space. Throws std::runtime_error starting with path and saying
/// what is wrong: a missing or unreadable file, one that is not VDB,
/// truncated or corrupt, that has no such grid (listing the grids it has),
/// or a grid with no active voxels.
inline GridVolume read_vdb(const std::string& path, const std::string& grid_name = "") {
    auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
    (void)regular_file_size(path);  // exists, and not a pipe or device OpenVDB would block on
    {
        // OpenVDB's own check throws a bare "not a VDB file"; this one says why.
        std::ifstream in(path, std::ios::binary);
        if (!in) throw fail("cannot open the file");
        unsigned char head[8] = {};
        in.read(reinterpret_cast<char*>(head), sizeof head);
        std::int64_t magic = 0;
        for (int i = 7; i >= 0; --i) magic = magic << 8 | head[i];
        if (in.gcount() != 8 || magic != openvdb::OPENVDB_MAGIC)
            throw fail("not a VDB file (it does not start with the VDB magic number)");
    }
    detail::initialize_openvdb();
    const std::vector<detail::VdbEntry> listed = detail::VdbTableOfContents().read(path);

    const detail::VdbEntry* chosen = nullptr;
    if (!grid_name.empty()) {
        for (const auto& entry : listed)
            if (!chosen && entry.name == grid_name) chosen = &entry;
        if (!chosen) throw fail("no grid named '" + grid_name + "'; the file has " + detail::describe_grids(listed));
        if (!detail::is_scalar_entry(*chosen))
            throw fail("grid '" + grid_name + "' holds " + chosen->empty->valueType() +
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

    openvdb::GridBase::Ptr grid;
    try {
        openvdb::io::File file(path);
        // Read whole rather than mapped, so that a damaged file is an
        // exception here and not a fault when a voxel is touched.
        file.open(false);
        grid = file.readGrid(chosen->unique_name);
        file.close();
    } catch (const std::exception& e) {
        throw fail(std::string("the VDB file is corrupt: grid '") + chosen->name + "' does not read (" + e.what() +
                   ")");
    }
    if (const auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(grid)) return detail::dense_active_box(*g, path);
    if (const auto g = openvdb::gridPtrCast<openvdb::DoubleGrid>(grid)) return detail::dense_active_box(*g, path);
    throw fail("grid '" + grid->getName() + "' changed type between its metadata and its data");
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
        if (std::max({g.extents.nx, g.extents.ny, g.extents.nz}) > INT_MAX)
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
                    voxels.setValueOn(openvdb::Coord(static_cast<int>(x), static_cast<int>(y), static_cast<int>(z)), v);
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
            (void)detail::VdbTableOfContents().read(temp);
        } catch (const std::exception& e) {
            throw std::runtime_error(path + ": the VDB file did not write whole (" + std::string(e.what()) + ")");
        }
    });
}

}  // namespace lbl::io
