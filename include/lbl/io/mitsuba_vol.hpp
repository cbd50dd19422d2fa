#pragma once
// Mitsuba grid volumes (.vol): bytes 0-2 "VOL", byte 3 version 3, then
// little-endian int32 encoding (1 = float32), int32 xres, yres, zres, int32
// channels, 6 float32 bounding box (xmin ymin zmin xmax ymax zmax), then the
// data, data[((z * yres + y) * xres + x) * channels + c].
#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/extents.hpp"

namespace lbl::io {

struct GridVolume {
    Extents extents;  ///< xres x yres x zres
    int channels = 1;
    std::array<float, 6> bounds{};  ///< xmin ymin zmin xmax ymax zmax
    std::vector<float> values;      ///< x fastest, then y, z; channels innermost
};

/// Reads a Mitsuba .vol grid; throws std::runtime_error naming the file and what is wrong with it.
inline GridVolume read_mitsuba_vol(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the file");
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
    auto as_float = [](std::uint32_t bits) {
        float v;
        std::memcpy(&v, &bits, 4);
        return v;
    };
    auto read_i32 = [&] { return static_cast<std::int32_t>(read_u32("header")); };
    const std::int32_t encoding = read_i32();
    if (encoding != 1) throw fail("data encoding " + std::to_string(encoding) + "; only 1 (float32) is read");
    GridVolume volume;
    const std::int32_t nx = read_i32(), ny = read_i32(), nz = read_i32();
    volume.channels = read_i32();
    if (nx <= 0 || ny <= 0 || nz <= 0 || volume.channels <= 0)
        throw fail("resolution " + std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz) +
                   " with " + std::to_string(volume.channels) + " channel(s) is not positive");
    volume.extents = Extents{nx, ny, nz};
    for (float& b : volume.bounds) b = as_float(read_u32("header"));
    const std::size_t count = volume.extents.sites() * static_cast<std::size_t>(volume.channels);
    volume.values.resize(count);
    for (float& v : volume.values) v = as_float(read_u32("data"));
    return volume;
}

}  // namespace lbl::io
