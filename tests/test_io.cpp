// Volume input: the Mitsuba .vol reader on the shared sample and on broken files.
#include <catch2/catch.hpp>

#include "require.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include <lbl/io/mitsuba_vol.hpp>

using Catch::Matchers::Contains;

namespace {
const std::filesystem::path data_dir = LBL_SHARED_DATA;

std::filesystem::path write_file(const std::string& name, const std::string& bytes) {
    const auto path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}
}  // namespace

TEST_CASE("the shared Mitsuba volume reads with its documented header", "[io]") {
    const auto path = data_dir / "volume.vol";
    if (!std::filesystem::exists(path)) {
        LBL_SKIP_SAMPLE(path.string(), "sample volume not found at " << path);
    }
    const auto v = lbl::io::read_mitsuba_vol(path.string());
    CHECK(v.extents.nx == 44);
    CHECK(v.extents.ny == 45);
    CHECK(v.extents.nz == 53);
    CHECK(v.channels == 1);
    CHECK(v.values.size() == 44u * 45u * 53u);
    const auto [lo, hi] = std::minmax_element(v.values.begin(), v.values.end());
    CHECK(*lo >= 0.0f);
    CHECK(*hi == Approx(1.85).margin(0.01));
    CHECK(v.bounds[3] > v.bounds[0]);
}

TEST_CASE("broken volume files are refused with the file and the problem", "[io]") {
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol("/nonexistent/cloud.vol"), Contains("cannot open"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-not.vol", "PNG!....").string()),
                      Contains("no 'VOL' header"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-v2.vol", std::string("VOL\x02", 4)).string()),
                      Contains("version 2"));
    std::string header("VOL\x03", 4);
    auto i32 = [](int v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    auto f32 = [](float v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    auto box = [&](float x0, float y0, float z0, float x1, float y1, float z1) {
        return f32(x0) + f32(y0) + f32(z0) + f32(x1) + f32(y1) + f32(z1);
    };
    auto grid = [&](int nx, int ny, int nz, int channels) {
        return header + i32(1) + i32(nx) + i32(ny) + i32(nz) + i32(channels);
    };
    const std::string good = grid(2, 2, 2, 1) + box(0, 0, 0, 1, 1, 1);
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-short.vol", good + std::string(8, '\0')).string()),
                      Contains("needs 32 bytes of data; the file has 8 (truncated)"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-enc.vol", header + i32(2)).string()),
                      Contains("encoding 2"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-neg.vol", grid(0, 2, 2, 1)).string()),
                      Contains("not positive"));
    CHECK(lbl::io::read_mitsuba_vol(write_file("lbl-ok.vol", good + std::string(32, '\0')).string()).values.size() ==
          8);
    // Data past what the header says would be read sheared; a resolution whose size passes 2^64
    // would wrap: both are compared with the file before anything is allocated.
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-trailing.vol", good + std::string(36, '\0')).string()),
                      Contains("the file has 36 (trailing bytes)"));
    CHECK_THROWS_WITH(
        lbl::io::read_mitsuba_vol(
            write_file("lbl-huge.vol", grid(2147483647, 2147483647, 2147483647, 4) + box(0, 0, 0, 1, 1, 1)).string()),
        Contains("needs more than 2^64 bytes"));
    CHECK_THROWS_WITH(
        lbl::io::read_mitsuba_vol(write_file("lbl-big.vol", grid(65536, 65536, 1024, 1) + box(0, 0, 0, 1, 1, 1)).string()),
        Contains("needs 17592186044416 bytes"));
    // A bounding box must be finite and increasing on every axis.
    const float nan = std::numeric_limits<float>::quiet_NaN();
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(
                          write_file("lbl-nanbox.vol", grid(2, 2, 2, 1) + box(0, nan, 0, 1, 1, 1) + std::string(32, '\0'))
                              .string()),
                      Contains("bounding box y from nan"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(
                          write_file("lbl-reversed.vol", grid(2, 2, 2, 1) + box(0, 0, 2, 1, 1, 1) + std::string(32, '\0'))
                              .string()),
                      Contains("bounding box z from 2.000000 to 1.000000"));
    // A pipe passes an open and then blocks: it is refused by its type first.
    const auto fifo = std::filesystem::temp_directory_path() / ("lbl-fifo-" + std::to_string(::getpid()) + ".vol");
    std::filesystem::remove(fifo);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(fifo.string()), Contains("not a regular file"));
    std::filesystem::remove(fifo);
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(std::filesystem::temp_directory_path().string()),
                      Contains("is a directory"));
}

TEST_CASE("a Mitsuba volume reads from a stream as from its file, the stream's size checked alike", "[io]") {
    std::string bytes("VOL\x03", 4);
    auto i32 = [](int v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    auto f32 = [](float v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    bytes += i32(1) + i32(3) + i32(1) + i32(1) + i32(1);
    for (float b : {0.0f, 0.0f, 0.0f, 3.0f, 1.0f, 1.0f}) bytes += f32(b);
    for (float v : {0.25f, 0.5f, 1.0f}) bytes += f32(v);
    std::istringstream in(bytes);
    const auto v = lbl::io::read_mitsuba_vol(in, bytes.size(), "memory.vol");
    CHECK(v.extents.nx == 3);
    CHECK(v.values == std::vector<float>{0.25f, 0.5f, 1.0f});
    CHECK(v.bounds[3] == 3.0f);
    CHECK(lbl::io::read_mitsuba_vol(write_file("lbl-stream.vol", bytes).string()).values == v.values);
    // The header is checked against the size given, before anything is read: a size 4 bytes over
    // is data the header does not describe; a stream that ends before that size, a truncated one.
    std::istringstream long_in(bytes);
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(long_in, bytes.size() + 4, "memory.vol"),
                      Contains("memory.vol: resolution 3 x 1 x 1 with 1 channel(s) needs 12 bytes of data; "
                               "the file has 16 (trailing bytes)"));
    std::istringstream cut(bytes.substr(0, bytes.size() - 4));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(cut, bytes.size(), "memory.vol"),
                      Contains("memory.vol: the data is truncated"));
}
