#pragma once
// Mitsuba grid volumes (.vol): bytes 0-2 "VOL", byte 3 version 3, then
// little-endian int32 encoding (1 = float32), int32 xres, yres, zres, int32
// channels, 6 float32 bounding box (xmin ymin zmin xmax ymax zmax), then the
// data, data[((z * yres + y) * xres + x) * channels + c].
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <istream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/extents.hpp"
#include "lbl/io/input_file.hpp"

namespace lbl::io {

struct GridVolume {
    Extents extents;  ///< xres x yres x zres
    int channels = 1;
    std::array<float, 6> bounds{};  ///< xmin ymin zmin xmax ymax zmax
    std::vector<float> values;      ///< x fastest, then y, z; channels innermost
};

namespace detail {

inline float float_of_bits(std::uint32_t bits) {
    float v;
    std::memcpy(&v, &bits, 4);
    return v;
}
/// Little-endian float32 values, as many as `out` holds.
inline void decode_float32(const unsigned char* b, std::span<float> out) {
    for (std::size_t i = 0; i < out.size(); ++i, b += 4)
        out[i] = float_of_bits(std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
                               std::uint32_t(b[3]) << 24);
}
inline constexpr std::uintmax_t vol_header_bytes = 48;

/// The header of a Mitsuba .vol grid of `file_bytes` bytes from `in` (the volume without values),
/// checked against the file's size.
inline GridVolume read_mitsuba_vol_header(std::istream& in, std::uintmax_t file_bytes, const std::string& path) {
    auto fail = [&](const std::string& what) { return std::runtime_error(path + ": " + what); };
    char magic[4] = {};
    if (!in.read(magic, 4) || std::memcmp(magic, "VOL", 3) != 0) throw fail("not a Mitsuba volume (no 'VOL' header)");
    if (magic[3] != 3)
        throw fail("Mitsuba volume version " + std::to_string(int(magic[3])) + "; only version 3 is read");
    auto read_u32 = [&](const char* part) {
        unsigned char b[4];
        if (!in.read(reinterpret_cast<char*>(b), 4)) throw fail(std::string("the ") + part + " is truncated");
        return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24;
    };
    auto read_i32 = [&] { return static_cast<std::int32_t>(read_u32("header")); };
    const std::int32_t encoding = read_i32();
    if (encoding != 1) throw fail("data encoding " + std::to_string(encoding) + "; only 1 (float32) is read");
    GridVolume volume;
    const std::int32_t nx = read_i32(), ny = read_i32(), nz = read_i32();
    volume.channels = read_i32();
    const std::string resolution = std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz) +
                                   " with " + std::to_string(volume.channels) + " channel(s)";
    if (nx <= 0 || ny <= 0 || nz <= 0 || volume.channels <= 0) throw fail("resolution " + resolution + " is not positive");
    for (float& b : volume.bounds) b = float_of_bits(read_u32("header"));
    for (int a = 0; a < 3; ++a) {
        const float lo = volume.bounds[std::size_t(a)], hi = volume.bounds[std::size_t(a + 3)];
        if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
            throw fail("bounding box " + std::string("xyz").substr(std::size_t(a), 1) + " from " + std::to_string(lo) +
                       " to " + std::to_string(hi) + " is not a finite, increasing range");
    }
    // Each factor is below 2^31: the product is checked for overflow before it is compared.
    bool too_large = false;
    const auto times = [&](std::uint64_t a, std::uint64_t b) {
        if (b != 0 && a > UINT64_MAX / b) too_large = true;
        return a * b;
    };
    const std::uint64_t values = times(times(times(std::uint64_t(nx), std::uint64_t(ny)), std::uint64_t(nz)),
                                       std::uint64_t(volume.channels));
    const std::uint64_t needed = times(values, 4);
    const std::uintmax_t data_bytes = file_bytes >= vol_header_bytes ? file_bytes - vol_header_bytes : 0;
    if (too_large || needed != data_bytes)
        throw fail("resolution " + resolution + " needs " + (too_large ? std::string("more than 2^64") : std::to_string(needed)) +
                   " bytes of data; the file has " + std::to_string(data_bytes) +
                   (too_large || needed > data_bytes ? " (truncated)" : " (trailing bytes)"));
    volume.extents = Extents{nx, ny, nz};
    return volume;
}

}  // namespace detail

/// Reads a Mitsuba .vol grid of `file_bytes` bytes from `in`; throws std::runtime_error starting
/// with `path` (the name the messages give it) and saying what is wrong. Nothing is allocated before
/// the header's sizes are checked against `file_bytes`: the data must be exactly resolution x
/// channels float32 values, and the bounding box finite with min < max.
inline GridVolume read_mitsuba_vol(std::istream& in, std::uintmax_t file_bytes, const std::string& path) {
    GridVolume volume = detail::read_mitsuba_vol_header(in, file_bytes, path);
    volume.values.resize(volume.extents.sites() * std::size_t(volume.channels));
    std::vector<unsigned char> bytes(volume.values.size() * 4);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size())))
        throw std::runtime_error(path + ": the data is truncated");
    detail::decode_float32(bytes.data(), volume.values);
    return volume;
}

/// Reads the Mitsuba .vol file at `path`, which must be a regular file (see the stream overload).
inline GridVolume read_mitsuba_vol(const std::string& path) {
    const std::uintmax_t file_bytes = regular_file_size(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the file");
    return read_mitsuba_vol(in, file_bytes, path);
}

/// The header of the Mitsuba .vol file at `path`: its extents, channels and bounds, no values.
inline GridVolume read_mitsuba_vol_header(const std::string& path) {
    const std::uintmax_t file_bytes = regular_file_size(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the file");
    return detail::read_mitsuba_vol_header(in, file_bytes, path);
}

/// The values over the voxels `box` of the Mitsuba .vol file at `path` (every channel, x fastest
/// over the box), read row by row and nothing else: a rank's part of a volume (lbl/mpi/). The
/// header is checked as the whole file's read checks it; a box outside the volume is refused.
inline std::vector<float> read_mitsuba_vol_part(const std::string& path, const Region& box) {
    const std::uintmax_t file_bytes = regular_file_size(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the file");
    const GridVolume header = detail::read_mitsuba_vol_header(in, file_bytes, path);
    const Extents& e = header.extents;
    require_part_of(path, box, e);
    const auto channels = std::size_t(header.channels);
    const Extents be = box.extents();
    std::vector<float> values(be.sites() * channels);
    std::vector<unsigned char> row(std::size_t(be.nx) * channels * 4);
    for (long long z = box.begin[2]; z < box.end[2]; ++z)
        for (long long y = box.begin[1]; y < box.end[1]; ++y) {
            const std::uintmax_t at = detail::vol_header_bytes + 4 * e.site(box.begin[0], y, z) * channels;
            if (!in.seekg(static_cast<std::streamoff>(at)) ||
                !in.read(reinterpret_cast<char*>(row.data()), static_cast<std::streamsize>(row.size())))
                throw std::runtime_error(path + ": the data is truncated");
            detail::decode_float32(
                row.data(), std::span<float>(values).subspan(box.site(box.begin[0], y, z) * channels, row.size() / 4));
        }
    return values;
}

}  // namespace lbl::io
