#pragma once
// The parts of a .vdb file that lbl reads itself before OpenVDB sees the
// file: the header, the file's metadata, the grid descriptors and, for the
// grid to be read, its compression flags, metadata, transform and its tree
// node by node. OpenVDB trusts every count and length it reads (a
// string length of 2^32 - 1 is allocated before the read finds the file
// short); here each one is compared with the bytes left first, so nothing is
// allocated that the file cannot fill. Needs no OpenVDB.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/io/input_file.hpp"

namespace lbl::io::detail {

inline constexpr std::int64_t vdb_magic = 0x56444220;  // " BDV"
/// The range of file format versions read: 219 is the first with today's
/// transforms, 224 the newest OpenVDB writes.
inline constexpr std::uint32_t vdb_oldest_version = 219, vdb_newest_version = 224;
inline constexpr std::uint32_t vdb_compress_zip = 1, vdb_compress_active_mask = 2, vdb_compress_blosc = 4;

/// One grid as the file lists it.
struct VdbGridLayout {
    std::string name;         ///< as the file names it
    std::string unique_name;  ///< as stored, "name" then a separator and N for the N-th repeat
    std::string type;         ///< "Tree_float_5_4_3", without the half-float suffix
    bool half = false;        ///< float values stored as 16-bit halves
    std::string instance_parent;
    std::int64_t grid_pos = 0, block_pos = 0, end_pos = 0;
};

struct VdbLayout {
    std::uint32_t format_version = 0;
    std::vector<VdbGridLayout> grids;
};

/// A grid's index-to-world map as a row-vector affine matrix, world = (i, j, k, 1) * matrix.
struct VdbTransform {
    std::string map_type;
    std::array<double, 16> matrix{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

/// Reads little-endian fields from a file, each after checking that the file holds them.
class VdbCursor {
public:
    explicit VdbCursor(const std::string& path) : path_(path) {
        size_ = static_cast<std::int64_t>(regular_file_size(path));
        in_.open(path, std::ios::binary);
        if (!in_) throw fail("cannot open the file");
    }

    std::runtime_error fail(const std::string& what) const { return std::runtime_error(path_ + ": " + what); }
    std::runtime_error truncated(const std::string& where) const {
        return fail("the VDB file is truncated: its " + std::to_string(size_) + " bytes end inside " + where);
    }
    std::runtime_error corrupt(const std::string& where, const std::string& what) const {
        return fail("the VDB file is corrupt in " + where + ": " + what);
    }

    std::int64_t size() const { return size_; }
    std::int64_t position() const { return position_; }
    std::int64_t left() const { return size_ - position_; }

    void seek(std::int64_t position, const std::string& where) {
        if (position < 0 || position > size_) throw truncated(where);
        in_.clear();
        in_.seekg(position);
        if (!in_) throw fail("cannot read the file");
        position_ = position;
    }
    void skip(std::uint64_t bytes, const std::string& where) {
        if (bytes > static_cast<std::uint64_t>(left())) throw truncated(where);
        seek(position_ + static_cast<std::int64_t>(bytes), where);
    }
    std::string bytes(std::uint64_t count, const std::string& where) {
        if (count > static_cast<std::uint64_t>(left())) throw truncated(where);
        std::string out(static_cast<std::size_t>(count), '\0');
        if (count > 0 && !in_.read(out.data(), static_cast<std::streamsize>(count))) throw truncated(where);
        position_ += static_cast<std::int64_t>(count);
        return out;
    }
    std::uint64_t unsigned_field(int width, const std::string& where) {
        const std::string b = bytes(static_cast<std::uint64_t>(width), where);
        std::uint64_t v = 0;
        for (int i = width - 1; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(b[static_cast<std::size_t>(i)]);
        return v;
    }
    std::uint32_t u32(const std::string& where) { return static_cast<std::uint32_t>(unsigned_field(4, where)); }
    std::int32_t i32(const std::string& where) { return static_cast<std::int32_t>(u32(where)); }
    std::int64_t i64(const std::string& where) { return static_cast<std::int64_t>(unsigned_field(8, where)); }
    double f64(const std::string& where) {
        const std::uint64_t bits = unsigned_field(8, where);
        double v;
        std::memcpy(&v, &bits, sizeof v);
        return v;
    }
    /// A 32-bit length, then that many bytes.
    std::string string(const std::string& where) { return bytes(u32(where), where); }

private:
    std::string path_;
    std::ifstream in_;
    std::int64_t size_ = 0;
    std::int64_t position_ = 0;
};

/// Bytes of a metadata value of each fixed-size type OpenVDB registers; it
/// reads that many whatever the file's own count says, so the two must agree.
inline std::int64_t vdb_metadata_value_bytes(const std::string& type) {
    static const std::array<std::pair<const char*, int>, 17> sizes{{
        {"bool", 1}, {"int32", 4}, {"int64", 8}, {"float", 4}, {"double", 8}, {"half", 2},
        {"vec2i", 8}, {"vec2s", 8}, {"vec2d", 16}, {"vec3i", 12}, {"vec3s", 12}, {"vec3d", 24},
        {"vec4i", 16}, {"vec4s", 16}, {"vec4d", 32}, {"mat4s", 64}, {"mat4d", 128},
    }};
    for (const auto& [name, bytes] : sizes)
        if (type == name) return bytes;
    return -1;  // a string or a type of any length
}

/// A blosc chunk of `chunk` bytes must say, in its 16-byte header, that it
/// holds `chunk` bytes and decompresses to `expected` bytes or a little more
/// (short arrays are padded before compression); OpenVDB's decoder trusts both.
inline bool blosc_header_matches(const std::string& chunk, std::uint64_t expected) {
    if (chunk.size() < 16) return false;
    auto u32_at = [&](std::size_t at) {
        std::uint32_t v = 0;
        for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(chunk[at + static_cast<std::size_t>(i)]);
        return v;
    };
    const std::uint64_t decompressed = u32_at(4);
    return expected <= decompressed && decompressed <= expected + 256 && u32_at(12) == chunk.size();
}

/// OpenVDB's per-leaf record for delayed loading: leaf count, then a mask
/// chunk and a size chunk, each a length and that many blosc-compressed
/// bytes, a length 0 and the raw values, or a length 2^32 - 1 and nothing. OpenVDB sizes its
/// buffers by the counts and the blosc headers, so all must agree.
inline void check_delayed_load_metadata(VdbCursor& in, std::uint32_t value_bytes, const std::string& where) {
    if (value_bytes == 0) return;
    const std::int64_t end = in.position() + value_bytes;
    auto corrupt = [&](const std::string& what) { return in.corrupt(where, what); };
    if (value_bytes < 12) throw corrupt("its " + std::to_string(value_bytes) + " bytes cannot hold its counts");
    const std::uint64_t leaves = in.u32(where);
    // Every leaf takes at least its 64-byte value mask in the file.
    if (leaves > static_cast<std::uint64_t>(in.size() / 64))
        throw corrupt("it lists " + std::to_string(leaves) + " leaves, more than the file's " +
                      std::to_string(in.size()) + " bytes can hold");
    for (const std::uint64_t element_bytes : {std::uint64_t{1}, std::uint64_t{8}}) {
        if (end - in.position() < 4) throw corrupt("its record ends inside its counts");
        const std::uint32_t chunk_bytes = in.u32(where);
        if (chunk_bytes == 0xffffffffu) continue;  // not stored
        if (chunk_bytes > end - in.position())
            throw corrupt("a chunk of " + std::to_string(chunk_bytes) + " bytes is longer than its record");
        if (chunk_bytes == 0) {  // stored raw: compression would not have saved space
            if (leaves * element_bytes > static_cast<std::uint64_t>(end - in.position()))
                throw corrupt("its " + std::to_string(leaves) + " leaves do not fit in its record");
            in.skip(leaves * element_bytes, where);
            continue;
        }
        const std::string chunk = in.bytes(chunk_bytes, where);
        if (!blosc_header_matches(chunk, leaves * element_bytes))
            throw corrupt("a chunk's sizes do not match its " + std::to_string(leaves) + " leaves");
    }
    if (in.position() != end) throw corrupt("its record does not end where its size says");
}

/// A metadata table: a count, then name, type name and sized value for each
/// entry, every length checked against the bytes left.
inline void check_vdb_metadata(VdbCursor& in, const std::string& where) {
    const std::uint32_t count = in.u32(where);
    // The smallest entry is three 32-bit lengths.
    if (count > static_cast<std::uint64_t>(in.left()) / 12)
        throw in.truncated(where + " (it lists " + std::to_string(count) + " entries)");
    for (std::uint32_t i = 0; i < count; ++i) {
        const std::string entry = where + ", entry " + std::to_string(i + 1) + " of " + std::to_string(count);
        const std::string name = in.string(entry);
        const std::string type = in.string(entry + " ('" + name + "')");
        const std::string value_where = entry + " ('" + name + "', " + type + ")";
        const std::uint32_t value_bytes = in.u32(value_where);
        if (value_bytes > in.left()) throw in.truncated(value_where);
        const std::int64_t fixed = vdb_metadata_value_bytes(type);
        if (fixed >= 0 && value_bytes != fixed)
            throw in.corrupt(value_where, "a " + type + " value of " + std::to_string(value_bytes) + " bytes");
        if (type == "__delayedload")
            check_delayed_load_metadata(in, value_bytes, value_where);
        else
            in.skip(value_bytes, value_where);
    }
}

/// The header, the file's metadata and the list of grids.
inline VdbLayout read_vdb_layout(const std::string& path) {
    VdbCursor in(path);
    VdbLayout layout;
    if (in.size() < 8 || in.i64("its magic number") != vdb_magic)
        throw in.fail("not a VDB file (it does not start with the VDB magic number)");
    const std::string header = "its header";
    layout.format_version = in.u32(header);
    const std::uint32_t version = layout.format_version;
    if (version > vdb_newest_version)
        throw in.fail("VDB file format version " + std::to_string(version) + " is newer than the newest read (" +
                      std::to_string(vdb_newest_version) + ")");
    if (version < vdb_oldest_version)
        throw in.fail("VDB file format version " + std::to_string(version) + " is older than the oldest read (" +
                      std::to_string(vdb_oldest_version) + ")");
    in.skip(8, header);  // the library's major and minor version
    const bool has_grid_offsets = in.bytes(1, header)[0] != 0;
    if (version >= 220 && version < 222) in.skip(1, header);  // a file-wide compression flag
    in.skip(36, header);                                        // the file's UUID, as text
    check_vdb_metadata(in, "its metadata");
    // A stream-format file has no grid list: OpenVDB reads it whole, with
    // nothing lbl could check first.
    if (!has_grid_offsets) throw in.fail("a VDB stream without grid offsets; only VDB files with them are read");
    const std::int32_t count = in.i32("its grid count");
    // The smallest descriptor is three string lengths and three offsets.
    if (count < 0) throw in.corrupt("its grid count", std::to_string(count) + " grids");
    if (count > in.left() / 36) throw in.truncated("its grid list (it lists " + std::to_string(count) + " grids)");
    for (std::int32_t i = 0; i < count; ++i) {
        const std::string where = "the description of grid " + std::to_string(i + 1) + " of " + std::to_string(count);
        VdbGridLayout grid;
        grid.unique_name = in.string(where);
        grid.name = grid.unique_name.substr(0, grid.unique_name.find('\x1e'));
        grid.type = in.string(where);
        const std::string half_suffix = "_HalfFloat";
        if (grid.type.size() > half_suffix.size() && grid.type.ends_with(half_suffix)) {
            grid.half = true;
            grid.type.resize(grid.type.size() - half_suffix.size());
        }
        grid.instance_parent = in.string(where);
        grid.grid_pos = in.i64(where);
        grid.block_pos = in.i64(where);
        grid.end_pos = in.i64(where);
        const std::string which = "grid '" + grid.name + "'";
        if (grid.end_pos > in.size())
            throw in.fail("the VDB file is truncated: " + which + " ends at byte " + std::to_string(grid.end_pos) +
                          ", but the file has " + std::to_string(in.size()) + " bytes");
        // An instance has no tree of its own, and no block position.
        const bool ordered = in.position() <= grid.grid_pos && grid.grid_pos <= grid.end_pos &&
                             (!grid.instance_parent.empty() ||
                              (grid.grid_pos <= grid.block_pos && grid.block_pos <= grid.end_pos));
        if (!ordered)
            throw in.corrupt(where, which + " has its parts at bytes " + std::to_string(grid.grid_pos) + ", " +
                                        std::to_string(grid.block_pos) + " and " + std::to_string(grid.end_pos) +
                                        ", out of order");
        layout.grids.push_back(std::move(grid));
        in.seek(layout.grids.back().end_pos, where);
    }
    return layout;
}

/// The transform: a map type name, then that map's numbers; refused unless
/// every number is finite. Frustum maps (not affine) and unknown ones are refused by name.
inline VdbTransform read_vdb_transform(VdbCursor& in, const std::string& which) {
    const std::string where = "the transform of " + which;
    VdbTransform t;
    t.map_type = in.string(where);
    auto vec3 = [&] {
        std::array<double, 3> v{};
        for (double& x : v) x = in.f64(where);
        return v;
    };
    std::array<double, 3> scale{1, 1, 1}, translation{0, 0, 0};
    if (t.map_type == "ScaleMap" || t.map_type == "UniformScaleMap") {
        scale = vec3();
        in.skip(4 * 24, where);  // its voxel size and inverses, derived from the scale
    } else if (t.map_type == "ScaleTranslateMap" || t.map_type == "UniformScaleTranslateMap") {
        translation = vec3();
        scale = vec3();
        in.skip(4 * 24, where);
    } else if (t.map_type == "TranslationMap") {
        translation = vec3();
    } else if (t.map_type == "AffineMap" || t.map_type == "UnitaryMap") {
        for (double& m : t.matrix) m = in.f64(where);
    } else if (t.map_type == "NonlinearFrustumMap") {
        throw in.fail(which + " has a frustum transform (NonlinearFrustumMap), which is not affine; only affine "
                              "transforms are read");
    } else {
        throw in.corrupt(where, "an unknown map type '" + t.map_type + "'");
    }
    if (t.map_type != "AffineMap" && t.map_type != "UnitaryMap") {
        t.matrix = {scale[0], 0, 0, 0, 0, scale[1], 0, 0, 0, 0, scale[2], 0, translation[0], translation[1],
                    translation[2], 1};
    }
    for (const double m : t.matrix)
        if (!std::isfinite(m))
            throw in.fail(which + " has a transform (" + t.map_type + ") with a value that is not finite");
    return t;
}

/// Set bits in a node mask.
inline std::uint64_t count_bits(const std::string& mask) {
    std::uint64_t n = 0;
    for (const char byte : mask) n += static_cast<std::uint64_t>(__builtin_popcount(static_cast<unsigned char>(byte)));
    return n;
}

/// Walks a float or double tree of the standard 5-4-3 layout as OpenVDB
/// reads it, topology then leaf buffers, checking each node's masks and each
/// chunk of values against the bytes left and against the size its masks
/// call for: OpenVDB's decoders trust the chunk sizes the file gives.
class VdbTreeWalk {
public:
    VdbTreeWalk(VdbCursor& in, int value_bytes, int chunk_value_bytes, std::uint32_t compression, std::string where)
        : in_(in), value_bytes_(value_bytes), chunk_value_bytes_(chunk_value_bytes), compression_(compression),
          where_(std::move(where)) {}

    void walk(std::uint64_t tiles, std::uint64_t children, std::int64_t block_pos, std::int64_t end_pos) {
        for (std::uint64_t i = 0; i < tiles; ++i) in_.skip(12 + static_cast<std::uint64_t>(value_bytes_) + 1, where_);
        for (std::uint64_t i = 0; i < children; ++i) {
            for (int a = 0; a < 3; ++a)
                if (in_.i32(where_) % 4096 != 0) throw in_.corrupt(where_, "a child of its root is not on the 4096-voxel grid");
            internal_topology(2);
        }
        if (in_.position() > block_pos) throw in_.corrupt(where_, "its topology runs past the start of its values");
        in_.seek(block_pos, where_);
        for (std::uint64_t i = 0; i < leaves_; ++i) {
            const std::string mask = in_.bytes(64, where_);
            values(512, count_bits(mask));
        }
        if (in_.position() > end_pos) throw in_.corrupt(where_, "its values run past its end");
    }

private:
    void internal_topology(int level) {
        const std::uint64_t count = level == 2 ? 32768 : 4096;
        const std::string child_mask = in_.bytes(count / 8, where_);
        const std::string value_mask = in_.bytes(count / 8, where_);
        values(count, count_bits(value_mask));
        for (const char byte : child_mask)
            for (int bit = 0; bit < 8; ++bit) {
                if ((static_cast<unsigned char>(byte) >> bit & 1) == 0) continue;
                if (level == 2) {
                    internal_topology(1);
                } else {
                    in_.skip(64, where_);  // a leaf's value mask
                    ++leaves_;
                }
            }
    }

    /// One node's values: a flag saying what is stored, the inactive values
    /// and selection mask it announces, then the values, raw or in a chunk.
    void values(std::uint64_t count, std::uint64_t active) {
        const int flag = static_cast<unsigned char>(in_.bytes(1, where_)[0]);
        if (flag > 6) throw in_.corrupt(where_, "a node's value flag " + std::to_string(flag));
        if (flag == 2 || flag == 4 || flag == 5)
            in_.skip(static_cast<std::uint64_t>(chunk_value_bytes_) * (flag == 5 ? 2 : 1), where_);
        if (flag >= 3 && flag <= 5) in_.skip(count / 8, where_);
        const bool only_active = (compression_ & vdb_compress_active_mask) != 0 && flag != 6;
        const std::uint64_t expected = (only_active ? active : count) * static_cast<std::uint64_t>(chunk_value_bytes_);
        if ((compression_ & (vdb_compress_zip | vdb_compress_blosc)) == 0) return in_.skip(expected, where_);
        const std::int64_t size = in_.i64(where_);
        if (size <= 0) {
            // Stored raw, the size negated.
            if (size == std::numeric_limits<std::int64_t>::min() || static_cast<std::uint64_t>(-size) != expected)
                throw in_.corrupt(where_, "a chunk of " + std::to_string(size) + " bytes where " +
                                              std::to_string(expected) + " raw bytes belong");
            return in_.skip(expected, where_);
        }
        if (size > in_.left()) throw in_.truncated(where_);
        if ((compression_ & vdb_compress_blosc) != 0) {
            const std::string header = in_.bytes(std::min<std::uint64_t>(static_cast<std::uint64_t>(size), 16), where_);
            auto u32_at = [&](std::size_t at) {
                std::uint32_t v = 0;
                for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(header[at + static_cast<std::size_t>(i)]);
                return v;
            };
            if (header.size() < 16 || u32_at(4) != expected || u32_at(12) != static_cast<std::uint64_t>(size))
                throw in_.corrupt(where_, "a compressed chunk of " + std::to_string(size) +
                                              " bytes whose header does not match it or its " +
                                              std::to_string(expected) + " bytes of values");
            return in_.skip(static_cast<std::uint64_t>(size) - 16, where_);
        }
        in_.skip(static_cast<std::uint64_t>(size), where_);  // zlib bounds its output itself
    }

    VdbCursor& in_;
    int value_bytes_, chunk_value_bytes_;
    std::uint32_t compression_;
    std::string where_;
    std::uint64_t leaves_ = 0;
};

/// What lbl checks of the grid it is about to read: its compression flags,
/// its metadata, its transform and, for a float or double tree, that the
/// tiles and children its root lists fit in its topology's bytes, and every
/// node and chunk of values (VdbTreeWalk).
inline VdbTransform check_vdb_grid(const std::string& path, const VdbLayout& layout, const VdbGridLayout& grid) {
    VdbCursor in(path);
    const std::string which = "grid '" + grid.name + "'";
    in.seek(grid.grid_pos, which);
    std::uint32_t compression = 0;
    if (layout.format_version >= 222) {
        compression = in.u32("the compression flags of " + which);
        const std::uint32_t known = vdb_compress_zip | vdb_compress_active_mask | vdb_compress_blosc;
        if ((compression & ~known) != 0 ||
            ((compression & vdb_compress_zip) != 0 && (compression & vdb_compress_blosc) != 0))
            throw in.corrupt("the compression flags of " + which, "unknown flags " + std::to_string(compression));
    }
    check_vdb_metadata(in, "the metadata of " + which);
    const VdbTransform transform = read_vdb_transform(in, which);
    if (!grid.instance_parent.empty()) return transform;  // its tree is its parent's
    int value_bytes = 0;
    if (grid.type == "Tree_float_5_4_3") value_bytes = 4;
    if (grid.type == "Tree_double_5_4_3") value_bytes = 8;
    if (value_bytes == 0) return transform;
    const std::string where = "the tree of " + which;
    if (in.position() > grid.block_pos) throw in.corrupt(where, "its metadata runs past the start of its tree");
    (void)in.i32(where);  // the buffer count
    in.skip(static_cast<std::uint64_t>(value_bytes), where);  // the background
    const std::uint64_t tiles = in.u32(where), children = in.u32(where);
    // A tile is an origin, a value and an active flag; a child at least an
    // origin and its two masks of 32^3 bits.
    const std::uint64_t tile_bytes = 12 + static_cast<std::uint64_t>(value_bytes) + 1, child_bytes = 12 + 2 * 4096;
    const std::uint64_t topology_left = static_cast<std::uint64_t>(std::max<std::int64_t>(0, grid.block_pos - in.position()));
    if (tiles * tile_bytes + children * child_bytes > topology_left)
        throw in.corrupt(where, "its root lists " + std::to_string(tiles) + " tiles and " + std::to_string(children) +
                                    " children, more than its " + std::to_string(topology_left) + " bytes hold");
    // Older files carry their compression elsewhere, and half-float grids
    // store their chunks otherwise: OpenVDB's reading process answers for them.
    if (layout.format_version >= 222 && !grid.half) {
        VdbTreeWalk(in, value_bytes, value_bytes, compression, where)
            .walk(tiles, children, grid.block_pos, grid.end_pos);
    }
    return transform;
}

}  // namespace lbl::io::detail
