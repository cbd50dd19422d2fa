// OpenVDB volumes: the shared smoke sample, a write-read round trip, files
// that are missing, broken, damaged or hold no usable grid, tiles and
// backgrounds, transforms, and the child process OpenVDB reads in.
#include <catch2/catch.hpp>

#include "require.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include <lbl/io/openvdb.hpp>

#include "temp_files.hpp"

using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {
const fs::path data_dir = LBL_SHARED_DATA;

using lbl::test::read_all;
using lbl::test::TempDir;

void write_bytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

/// Writes grids straight through OpenVDB, for files write_vdb would not make.
void write_with_openvdb(const fs::path& p, const openvdb::GridPtrVec& grids) {
    openvdb::initialize();
    openvdb::io::File file(p.string());
    file.write(grids);
    file.close();
}

/// Random values in (0, 1], about half of them 0, none at the eight corners
/// so that the active box is the whole grid.
std::vector<float> sparse_random(const lbl::Extents& e, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> values(e.sites());
    for (float& v : values) v = u(rng) < 0.5f ? 0.0f : u(rng) + 1e-3f;
    for (long long z : {0LL, e.nz - 1})
        for (long long y : {0LL, e.ny - 1})
            for (long long x : {0LL, e.nx - 1}) values[e.site(x, y, z)] = 0.75f;
    return values;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}
}  // namespace

TEST_CASE("the shared smoke.vdb reads as its 128 x 64 x 64 double density grid", "[io][vdb]") {
    const auto path = data_dir / "smoke.vdb";
    if (!fs::exists(path)) {
        LBL_SKIP_SAMPLE(path.string(), "sample volume not found at " << path);
    }
    const auto v = lbl::io::read_vdb(path.string());
    CHECK(v.extents.nx == 128);
    CHECK(v.extents.ny == 64);
    CHECK(v.extents.nz == 64);
    CHECK(v.channels == 1);
    REQUIRE(v.values.size() == 128u * 64u * 64u);
    const auto [lo, hi] = std::minmax_element(v.values.begin(), v.values.end());
    CHECK(*lo == 0.0f);
    CHECK(*hi == 1.0f);
    // Unit voxels, index (0, 0, 0) at world (-64, -32, 0), box faces half a voxel out.
    CHECK(v.bounds == std::array<float, 6>{-64.5f, -32.5f, -0.5f, 63.5f, 31.5f, 63.5f});

    // Voxel for voxel what OpenVDB itself reads, x fastest.
    openvdb::initialize();
    openvdb::io::File file(path.string());
    file.open(false);
    const auto grid = openvdb::gridPtrCast<openvdb::DoubleGrid>(file.readGrid("density"));
    REQUIRE(grid);
    const auto voxels = grid->getConstAccessor();
    std::size_t differing = 0;
    for (int z = 0; z < 64; ++z)
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 128; ++x)
                if (v.values[v.extents.site(x, y, z)] != static_cast<float>(voxels.getValue(openvdb::Coord(x, y, z))))
                    ++differing;
    CHECK(differing == 0);
    CHECK(lbl::io::read_vdb(path.string(), "density").values == v.values);
}

TEST_CASE("grids written and read back keep their non-zero voxels bit for bit", "[io][vdb]") {
    const TempDir dir("roundtrip");
    const auto path = (dir.path / "two.vdb").string();
    const lbl::Extents a_extents{7, 5, 6}, b_extents{4, 9, 3};
    const auto a = sparse_random(a_extents, 1), b = sparse_random(b_extents, 2);
    lbl::io::write_vdb(path, {{"density", a_extents, 0.25, a}, {"temperature", b_extents, 2.0, b}});
    CHECK(dir.entries() == 1);

    const auto density = lbl::io::read_vdb(path);
    CHECK((density.extents.nx == 7 && density.extents.ny == 5 && density.extents.nz == 6));
    CHECK(same_bits(density.values, a));
    CHECK(density.bounds == std::array<float, 6>{0.0f, 0.0f, 0.0f, 1.75f, 1.25f, 1.5f});

    const auto temperature = lbl::io::read_vdb(path, "temperature");
    CHECK((temperature.extents.nx == 4 && temperature.extents.ny == 9 && temperature.extents.nz == 3));
    CHECK(same_bits(temperature.values, b));
    CHECK(temperature.bounds == std::array<float, 6>{0.0f, 0.0f, 0.0f, 8.0f, 18.0f, 6.0f});

    // Zero voxels are inactive: the box read back is that of the non-zero ones.
    std::vector<float> one(4 * 4 * 4, 0.0f);
    one[lbl::Extents{4, 4, 4}.site(2, 1, 3)] = 0.5f;
    lbl::io::write_vdb(path, {{"speck", {4, 4, 4}, 1.0, one}});
    const auto speck = lbl::io::read_vdb(path);
    CHECK((speck.extents.nx == 1 && speck.extents.ny == 1 && speck.extents.nz == 1));
    CHECK(speck.values == std::vector<float>{0.5f});
    CHECK(speck.bounds == std::array<float, 6>{2.0f, 1.0f, 3.0f, 3.0f, 2.0f, 4.0f});
}

TEST_CASE("without a name the grid named density is read, else the first float grid in the file", "[io][vdb]") {
    const TempDir dir("choice");
    const auto path = dir.path / "mixed.vdb";
    auto velocity = openvdb::Vec3SGrid::create();
    velocity->setName("velocity");
    velocity->tree().setValueOn(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    auto heat = openvdb::FloatGrid::create();
    heat->setName("heat");
    heat->tree().setValueOn(openvdb::Coord(0, 0, 0), 0.25f);
    auto density = openvdb::DoubleGrid::create();
    density->setName("density");
    density->tree().setValueOn(openvdb::Coord(1, 2, 3), 0.5);
    write_with_openvdb(path, {velocity, heat, density});
    CHECK(lbl::io::read_vdb(path.string()).values == std::vector<float>{0.5f});
    write_with_openvdb(path, {velocity, heat});
    CHECK(lbl::io::read_vdb(path.string()).values == std::vector<float>{0.25f});
    // First in the file, not first by name (OpenVDB's own listing is by name).
    auto alpha = heat->deepCopy();
    alpha->setName("alpha");
    alpha->tree().setValueOn(openvdb::Coord(0, 0, 0), 0.125f);
    write_with_openvdb(path, {velocity, heat, alpha});
    CHECK(lbl::io::read_vdb(path.string()).values == std::vector<float>{0.25f});
    CHECK(lbl::io::read_vdb(path.string(), "alpha").values == std::vector<float>{0.125f});
    // Repeated names: the first of them.
    auto second_heat = alpha->deepCopy();
    second_heat->setName("heat");
    write_with_openvdb(path, {velocity, heat, second_heat});
    CHECK(lbl::io::read_vdb(path.string(), "heat").values == std::vector<float>{0.25f});
}

TEST_CASE("files that are missing, broken or without a usable grid are refused", "[io][vdb]") {
    using lbl::io::read_vdb;
    const TempDir dir("errors");
    const auto missing = (dir.path / "nothing.vdb").string();
    CHECK_THROWS_WITH(read_vdb(missing), StartsWith(missing) && Contains("does not exist"));
    CHECK_THROWS_WITH(read_vdb(dir.path.string()), Contains("is a directory"));

    const auto garbage = dir.path / "garbage.vdb";
    std::mt19937 rng(5);
    std::string bytes(4096, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    write_bytes(garbage, bytes);
    CHECK_THROWS_WITH(read_vdb(garbage.string()), StartsWith(garbage.string()) && Contains("not a VDB file"));
    write_bytes(garbage, "");
    CHECK_THROWS_WITH(read_vdb(garbage.string()), Contains("not a VDB file"));

    // A file of ours cut in half, and a copy of the first half of the shared sample.
    const auto whole = dir.path / "whole.vdb";
    const lbl::Extents e{16, 16, 16};
    lbl::io::write_vdb(whole.string(), {{"density", e, 1.0, sparse_random(e, 9)}});
    const auto cut = dir.path / "cut.vdb";
    const std::string full = read_all(whole);
    write_bytes(cut, full.substr(0, full.size() / 2));
    CHECK_THROWS_WITH(read_vdb(cut.string()), StartsWith(cut.string()) && Contains("is truncated"));
    const auto smoke = data_dir / "smoke.vdb";
    if (fs::exists(smoke)) {
        const std::string sample = read_all(smoke);
        write_bytes(cut, sample.substr(0, sample.size() / 2));
        CHECK_THROWS_WITH(read_vdb(cut.string()), Contains("is truncated"));
        for (std::size_t size : {std::size_t{12}, std::size_t{100}, std::size_t{300}, sample.size() - 1}) {
            write_bytes(cut, sample.substr(0, size));
            CHECK_THROWS_WITH(read_vdb(cut.string()), Contains("is truncated"));
        }
    } else {
        if (lbl::test::sample_required(smoke.string())) FAIL("sample volume not found at " << smoke << " (LBL_TESTS_REQUIRE=all)");
        WARN("sample volume not found at " << smoke << "; its truncated copy is not tried");
    }

    const auto vectors = dir.path / "vectors.vdb";
    auto velocity = openvdb::Vec3SGrid::create();
    velocity->setName("velocity");
    velocity->tree().setValueOn(openvdb::Coord(0, 0, 0), openvdb::Vec3s(1, 0, 0));
    write_with_openvdb(vectors, {velocity});
    CHECK_THROWS_WITH(read_vdb(vectors.string()),
                      Contains("no scalar (float or double) grid") && Contains("'velocity' (vec3s)"));
    CHECK_THROWS_WITH(read_vdb(vectors.string(), "velocity"), Contains("grid 'velocity' holds vec3s values"));
    CHECK_THROWS_WITH(read_vdb(whole.string(), "smoke"),
                      Contains("no grid named 'smoke'; the file has 'density' (float)"));

    const auto empty = dir.path / "empty.vdb";
    auto nothing = openvdb::FloatGrid::create();
    nothing->setName("density");
    write_with_openvdb(empty, {nothing});
    CHECK_THROWS_WITH(read_vdb(empty.string()), Contains("grid 'density' has no active voxels"));
}

TEST_CASE("writing refuses bad grids and leaves no file behind", "[io][vdb]") {
    using lbl::io::write_vdb;
    const TempDir dir("write-errors");
    const auto path = (dir.path / "out.vdb").string();
    const lbl::Extents e{2, 2, 2};
    const std::vector<float> values(8, 0.5f);
    CHECK_THROWS_WITH(write_vdb(path, {}), Contains("no grids to write"));
    CHECK_THROWS_WITH(write_vdb(path, {{"", e, 1.0, values}}), Contains("grid 0 has an empty name"));
    CHECK_THROWS_WITH(write_vdb(path, {{"a", e, 1.0, values}, {"a", e, 1.0, values}}),
                      Contains("two grids are named 'a'"));
    CHECK_THROWS_WITH(write_vdb(path, {{"a", e, 1.0, std::span<const float>(values).first(7)}}),
                      Contains("grid 'a' has 7 values for 2 x 2 x 2 = 8 voxels"));
    CHECK_THROWS_WITH(write_vdb(path, {{"a", e, 0.0, values}}), Contains("voxel size 0 is not a positive number"));
    CHECK_THROWS_AS(write_vdb(path, {{"a", {0, 2, 2}, 1.0, values}}), std::invalid_argument);
    CHECK(dir.entries() == 0);
    const auto nested = (dir.path / "missing" / "out.vdb").string();
    CHECK_THROWS_WITH(write_vdb(nested, {{"a", e, 1.0, values}}), Contains("does not exist"));
    CHECK(dir.entries() == 0);
}

namespace {
/// Where the fields of a .vdb file of one float or double grid lie, found
/// by walking it as OpenVDB writes it: what a hostile file would alter.
struct VdbFields {
    std::vector<std::pair<std::string, std::size_t>> counts;  ///< 32-bit counts and lengths
    std::vector<std::pair<std::string, std::size_t>> offsets;  ///< the descriptor's 64-bit positions
    std::vector<std::size_t> transform_values;                 ///< the map's first six doubles
    std::size_t tile_count = 0;                                ///< the root's tile count
    std::vector<std::size_t> leaf_chunk_sizes;                 ///< each leaf buffer's 64-bit chunk size
    int value_bytes = 4;
};

VdbFields find_fields(const std::string& file) {
    VdbFields f;
    std::size_t at = 0;
    auto u32 = [&](const std::string& name) {
        std::uint32_t v;
        std::memcpy(&v, file.data() + at, 4);
        if (!name.empty()) f.counts.emplace_back(name, at);
        at += 4;
        return v;
    };
    auto i64_at = [&](std::size_t p) {
        std::int64_t v;
        std::memcpy(&v, file.data() + p, 8);
        return v;
    };
    auto string = [&](const std::string& name) {
        const std::uint32_t n = u32(name);
        at += n;
        return file.substr(at - n, n);
    };
    auto metadata = [&](const std::string& where) {
        const std::uint32_t count = u32(where + " count");
        for (std::uint32_t i = 0; i < count; ++i) {
            const std::string entry = where + " " + std::to_string(i);
            string(entry + " name length");
            const std::string type = string(entry + " type length");
            const std::uint32_t size = u32(entry + " value length");
            const std::size_t end = at + size;
            if (type == "__delayedload" && size >= 12) {
                u32(entry + " leaf count");
                at += u32(entry + " mask chunk length");
                at += u32(entry + " size chunk length");
            }
            at = end;
        }
    };
    at = 8;
    u32("format version");
    at += 8 + 1 + 36;
    metadata("file metadata");
    u32("grid count");
    string("grid name length");
    const std::string type = string("grid type length");
    f.value_bytes = type.find("double") != std::string::npos ? 8 : 4;
    string("instance parent length");
    const std::int64_t grid_pos = i64_at(at), block_pos = i64_at(at + 8), end_pos = i64_at(at + 16);
    f.offsets = {{"grid position", at}, {"block position", at + 8}, {"end position", at + 16}};
    at = static_cast<std::size_t>(grid_pos);
    u32("compression flags");
    metadata("grid metadata");
    const std::string map = string("map type length");
    for (std::size_t i = 0; i < 6; ++i) f.transform_values.push_back(at + 8 * i);
    at += 8 * (map == "AffineMap" ? 16 : map == "TranslationMap" ? 3 : map.find("Translate") != std::string::npos ? 18 : 15);
    u32("tree buffer count");
    at += static_cast<std::size_t>(f.value_bytes);
    f.tile_count = at;
    u32("root tile count");
    u32("root child count");
    // Leaf buffers: value mask, a flag, the inactive values and selection mask it announces, the chunk.
    std::size_t p = static_cast<std::size_t>(block_pos);
    while (p + 64 + 1 + 8 <= static_cast<std::size_t>(end_pos)) {
        p += 64;
        const int flag = file[p++];
        if (flag == 2 || flag == 4) p += static_cast<std::size_t>(f.value_bytes);
        if (flag == 5) p += 2 * static_cast<std::size_t>(f.value_bytes);
        if (flag >= 3 && flag <= 5) p += 64;
        const std::int64_t size = i64_at(p);
        f.leaf_chunk_sizes.push_back(p);
        p += 8 + static_cast<std::size_t>(size > 0 ? size : -size);
    }
    return f;
}

template <class T>
std::string with_value(std::string file, std::size_t at, T value) {
    std::memcpy(file.data() + at, &value, sizeof value);
    return file;
}

/// The damaged copies: every count and length set to 0, -1, huge and one
/// more; the positions off; the transform 0, NaN, Inf and negated; the root
/// given tiles it does not have; leaf chunk sizes of every kind; truncations.
std::vector<std::pair<std::string, std::string>> mutants_of(const std::string& file) {
    const VdbFields f = find_fields(file);
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& [name, at] : f.counts) {
        std::uint32_t old;
        std::memcpy(&old, file.data() + at, 4);
        for (const std::uint32_t v : {0u, 0xffffffffu, 0x7fffffffu, old + 1, old + 1000})
            out.emplace_back(name + " = " + std::to_string(v), with_value(file, at, v));
    }
    for (const auto& [name, at] : f.offsets)
        for (const std::int64_t v : {std::int64_t{0}, std::int64_t{-1}, std::int64_t{1} << 62, std::int64_t{100}})
            out.emplace_back(name + " = " + std::to_string(v), with_value(file, at, v));
    for (const std::size_t at : f.transform_values)
        for (const double v : {0.0, std::nan(""), HUGE_VAL, -1.0, 1e300})
            out.emplace_back("transform value at " + std::to_string(at) + " = " + std::to_string(v),
                             with_value(file, at, v));
    for (const std::uint32_t tiles : {1u, 2u, 1000u})
        out.emplace_back("root tile count " + std::to_string(tiles), with_value(file, f.tile_count, tiles));
    const std::int64_t raw = 512LL * f.value_bytes;
    for (std::size_t i = 0; i < f.leaf_chunk_sizes.size(); i += std::max<std::size_t>(1, f.leaf_chunk_sizes.size() / 4)) {
        const std::size_t at = f.leaf_chunk_sizes[i];
        std::int64_t old;
        std::memcpy(&old, file.data() + at, 8);
        for (const std::int64_t v : {std::int64_t{0}, std::int64_t{-1}, std::int64_t{1} << 62, -(std::int64_t{1} << 40),
                                     old + 1, old / 2, -(raw + 1), -8 * raw, -raw + 1})
            out.emplace_back("leaf chunk " + std::to_string(i) + " size = " + std::to_string(v), with_value(file, at, v));
    }
    for (std::size_t cut = 9; cut < file.size(); cut += std::max<std::size_t>(1, file.size() / 23))
        out.emplace_back("cut to " + std::to_string(cut) + " bytes", file.substr(0, cut));
    return out;
}
}  // namespace

TEST_CASE("damaged files are refused by name, and neither crash, hang nor exhaust the reader", "[io][vdb]") {
    const TempDir dir("mutants");
    // A small file of OpenVDB's making, a few leaves; and the shared sample where present.
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    for (int i = 0; i < 40; ++i) grid->tree().setValueOn(openvdb::Coord(i * 3, (i * 7) % 19, (i * 5) % 23), 0.5f + 0.01f * i);
    const auto small = dir.path / "small.vdb";
    write_with_openvdb(small, {grid});
    std::vector<fs::path> samples{small};
    const auto smoke = data_dir / "smoke.vdb";
    if (fs::exists(smoke))
        samples.push_back(smoke);
    else if (lbl::test::sample_required(smoke.string()))
        FAIL("sample volume not found at " << smoke << " (LBL_TESTS_REQUIRE=all)");

    for (const auto& sample : samples) {
        const std::string file = read_all(sample);
        REQUIRE_NOTHROW(lbl::io::read_vdb(sample.string()));
        const auto mutants = mutants_of(file);
        INFO(sample << ": " << mutants.size() << " mutants");
        CHECK(mutants.size() > 100);
        std::size_t refused = 0;
        double slowest = 0.0;
        const auto path = (dir.path / "mutant.vdb").string();
        for (const auto& [what, bytes] : mutants) {
            INFO(what);
            write_bytes(path, bytes);
            const auto start = std::chrono::steady_clock::now();
            try {
                const auto v = lbl::io::read_vdb(path);
                CHECK(v.values.size() == v.extents.sites());
            } catch (const std::runtime_error& e) {
                CHECK_THAT(e.what(), StartsWith(path + ": "));
                ++refused;
            }
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            slowest = std::max(slowest, seconds);
            CHECK(seconds < 10.0);
        }
        CHECK(refused > mutants.size() / 2);
        WARN(sample.filename() << ": " << mutants.size() << " mutants, " << refused << " refused, the slowest read "
                               << slowest << " s");
    }
}

TEST_CASE("active tiles and a non-zero background read voxel by voxel as OpenVDB holds them", "[io][vdb]") {
    const TempDir dir("tiles");
    const auto path = dir.path / "tiles.vdb";
    auto grid = openvdb::FloatGrid::create(0.25f);
    grid->setName("density");
    grid->tree().addTile(1, openvdb::Coord(8, 0, 0), 0.75f, true);  // an active 8^3 block
    grid->tree().setValueOn(openvdb::Coord(0, 0, 0), 1.0f);
    grid->tree().setValueOn(openvdb::Coord(3, 2, 1), 0.5f);
    grid->tree().setValueOff(openvdb::Coord(5, 5, 5), 0.9f);  // inactive: reads as the background
    write_with_openvdb(path, {grid});
    const auto v = lbl::io::read_vdb(path.string());
    REQUIRE((v.extents.nx == 16 && v.extents.ny == 8 && v.extents.nz == 8));
    CHECK(v.bounds == std::array<float, 6>{-0.5f, -0.5f, -0.5f, 15.5f, 7.5f, 7.5f});
    std::size_t differing = 0;
    for (int z = 0; z < 8; ++z)
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 16; ++x) {
                float expected = x >= 8 ? 0.75f : 0.25f;
                if (x == 0 && y == 0 && z == 0) expected = 1.0f;
                if (x == 3 && y == 2 && z == 1) expected = 0.5f;
                if (v.values[v.extents.site(x, y, z)] != expected) ++differing;
            }
    CHECK(differing == 0);
    CHECK(v.values[v.extents.site(5, 5, 5)] == 0.25f);
}

TEST_CASE("a few voxels whose box is larger than the machine's memory are refused before the dense volume is allocated",
          "[io][vdb]") {
    const TempDir dir("vast");
    const auto path = dir.path / "vast.vdb";
    // Two voxels 8192 apart on each axis: a box of 2^39 voxels, 2 TiB as floats, under the 2^40-site limit.
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->tree().setValueOn(openvdb::Coord(0, 0, 0), 1.0f);
    grid->tree().setValueOn(openvdb::Coord(8191, 8191, 8191), 1.0f);
    write_with_openvdb(path, {grid});
    CHECK_THROWS_WITH(lbl::io::read_vdb(path.string()),
                      Catch::Contains("spans 8192 x 8192 x 8192 voxels, 2048.0 GiB densely, more than the") &&
                          Catch::Contains("GiB of memory this machine has"));
}

namespace {
/// A float grid with three voxels, (0, 0, 0) = 1, (1, 0, 0) = 2 and (2, 0, 1) = 3, under `transform`.
openvdb::FloatGrid::Ptr three_voxels(const openvdb::math::Transform::Ptr& transform) {
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->setTransform(transform);
    grid->tree().setValueOn(openvdb::Coord(0, 0, 0), 1.0f);
    grid->tree().setValueOn(openvdb::Coord(1, 0, 0), 2.0f);
    grid->tree().setValueOn(openvdb::Coord(2, 0, 1), 3.0f);
    return grid;
}

openvdb::math::Transform::Ptr affine(const openvdb::Mat4d& m) {
    return std::make_shared<openvdb::math::Transform>(std::make_shared<openvdb::math::AffineMap>(m));
}
}  // namespace

TEST_CASE("a negative scale keeps the volume's world orientation; other transforms lbl cannot take are refused by name",
          "[io][vdb]") {
    using lbl::io::read_vdb;
    const TempDir dir("transforms");
    const auto path = dir.path / "t.vdb";
    // x scale -2, translated by 10: index x = 0, 1, 2 lies at world x = 10, 8, 6, so the
    // volume runs index 2, 1, 0 in increasing world x.
    openvdb::Mat4d flip_x(openvdb::Mat4d::identity());
    flip_x.setToScale(openvdb::Vec3d(-2, 2, 2));
    flip_x.setTranslation(openvdb::Vec3d(10, 0, 0));
    for (const auto& transform : {openvdb::math::Transform::createLinearTransform(flip_x), affine(flip_x)}) {
        INFO(transform->mapType());
        write_with_openvdb(path, {three_voxels(transform)});
        const auto v = read_vdb(path.string());
        REQUIRE((v.extents.nx == 3 && v.extents.ny == 1 && v.extents.nz == 2));
        CHECK(v.values == std::vector<float>{0, 2, 1, 3, 0, 0});
        CHECK(v.bounds == std::array<float, 6>{5, -1, -1, 11, 1, 3});
    }
    // All three axes reversed, scale -1: rows and layers in reverse order, the box mirrored through the origin.
    write_with_openvdb(path, {three_voxels(openvdb::math::Transform::createLinearTransform(
                                 openvdb::Mat4d(-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1)))});
    const auto mirrored = read_vdb(path.string());
    CHECK(mirrored.values == std::vector<float>{3, 0, 0, 0, 2, 1});
    CHECK(mirrored.bounds == std::array<float, 6>{-2.5f, -0.5f, -1.5f, 0.5f, 0.5f, 0.5f});
    // A translation alone.
    auto moved = openvdb::math::Transform::createLinearTransform(1.0);
    moved->postTranslate(openvdb::Vec3d(1, 2, 3));
    write_with_openvdb(path, {three_voxels(moved)});
    CHECK(read_vdb(path.string()).bounds == std::array<float, 6>{0.5f, 1.5f, 2.5f, 3.5f, 2.5f, 4.5f});

    openvdb::Mat4d stretched(openvdb::Mat4d::identity());
    stretched.setToScale(openvdb::Vec3d(1, 1, 2));
    write_with_openvdb(path, {three_voxels(openvdb::math::Transform::createLinearTransform(stretched))});
    CHECK_THROWS_WITH(read_vdb(path.string()),
                      StartsWith(path.string()) && Contains("grid 'density' has a transform (ScaleMap)") &&
                          Contains("voxels are 1 x 1 x 2, not cubes"));
    auto rotated = openvdb::math::Transform::createLinearTransform(1.0);
    rotated->preRotate(0.3, openvdb::math::X_AXIS);
    write_with_openvdb(path, {three_voxels(rotated)});
    CHECK_THROWS_WITH(read_vdb(path.string()), Contains("(AffineMap) that rotates or shears the grid"));
    write_with_openvdb(path, {three_voxels(openvdb::math::Transform::createFrustumTransform(
                                 openvdb::BBoxd(openvdb::Vec3d(0), openvdb::Vec3d(4)), 0.5, 2.0))});
    CHECK_THROWS_WITH(read_vdb(path.string()), Contains("a frustum transform (NonlinearFrustumMap), which is not affine"));

    // Values OpenVDB itself would not make: written into the map's numbers.
    write_with_openvdb(path, {three_voxels(openvdb::math::Transform::createLinearTransform(2.0))});
    const std::string file = read_all(path);
    const std::size_t scale_x = find_fields(file).transform_values[0];
    write_bytes(path, with_value(file, scale_x, 0.0));
    CHECK_THROWS_WITH(read_vdb(path.string()), Contains("(UniformScaleMap) with a zero scale along index axis x"));
    for (const double bad : {std::nan(""), HUGE_VAL}) {
        write_bytes(path, with_value(file, scale_x, bad));
        CHECK_THROWS_WITH(read_vdb(path.string()), Contains("(UniformScaleMap) with a value that is not finite"));
    }
    std::string far = file;
    for (std::size_t a = 0; a < 3; ++a) far = with_value(far, scale_x + 8 * a, 1e300);
    write_bytes(path, far);
    CHECK_THROWS_WITH(read_vdb(path.string()), Contains("beyond what a float holds apart"));
}

TEST_CASE("work in a child process: a crash, an overrun and a huge allocation become errors, no child is left",
          "[io][vdb][child]") {
    using namespace lbl::io::detail;
    auto answer = [](ChildReader& in) { return in.read_value<char>(); };
    CHECK(run_in_child({}, [](ChildWriter& out) { out.write_value('y'); }, answer) == 'y');
    CHECK_THROWS_WITH(run_in_child({}, [](ChildWriter&) { std::abort(); }, answer), Contains("it crashed (signal 6"));
    CHECK_THROWS_WITH(run_in_child({}, [](ChildWriter&) { ::_exit(3); }, answer), Contains("it ended with status 3"));
    CHECK_THROWS_WITH(run_in_child({}, [](ChildWriter&) {}, answer), Contains("it ended before its answer was complete"));
    ChildLimits brief;
    brief.seconds = 0.3;
    const auto start = std::chrono::steady_clock::now();
    CHECK_THROWS_WITH(run_in_child(brief, [](ChildWriter&) { ::pause(); }, answer), Contains("took longer than 0.3 s"));
    CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(5));
    if (!sanitized_build) {
        ChildLimits small;
        small.memory_bytes = std::uint64_t{1} << 30;
        const char allocated = run_in_child(
            small,
            [](ChildWriter& out) {
                try {
                    std::vector<char> huge(std::size_t{8} << 30, 1);
                    out.write_value(huge[12345]);
                } catch (const std::bad_alloc&) {
                    out.write_value('n');
                }
            },
            answer);
        CHECK(allocated == 'n');
    }
    // Every child reaped.
    errno = 0;
    CHECK(::waitpid(-1, nullptr, WNOHANG) == -1);
    CHECK(errno == ECHILD);
}

TEST_CASE("reads in a process that already runs TBB and OpenMP threads, from several threads at once", "[io][vdb]") {
    const TempDir dir("threads");
    const auto path = (dir.path / "grid.vdb").string();
    const lbl::Extents e{24, 20, 16};
    const auto values = sparse_random(e, 3);
    lbl::io::write_vdb(path, {{"density", e, 0.5, values}});
    // Start the thread pools: TBB through OpenVDB, OpenMP directly.
    auto grid = openvdb::FloatGrid::create(0.0f);
    for (int i = 0; i < 5000; ++i) grid->tree().setValueOn(openvdb::Coord(i % 97, i % 89, i % 83), 1.0f);
    CHECK(grid->tree().activeVoxelCount() > 0);
    double sum = 0.0;
#pragma omp parallel for reduction(+ : sum)
    for (int i = 0; i < 100000; ++i) sum += 1.0;
    CHECK(sum == 100000.0);
    std::vector<std::thread> readers;
    std::atomic<int> same{0};
    for (int t = 0; t < 4; ++t)
        readers.emplace_back([&] {
            for (int i = 0; i < 5; ++i)
                if (same_bits(lbl::io::read_vdb(path).values, values)) ++same;
        });
    for (auto& r : readers) r.join();
    CHECK(same == 20);
}

namespace {
/// Voxels of a part that differ from the whole volume's.
long long differing_voxels(const std::vector<float>& part_values, const lbl::Region& part,
                           const lbl::io::GridVolume& whole) {
    long long differing = 0;
    for (long long z = part.begin[2]; z < part.end[2]; ++z)
        for (long long y = part.begin[1]; y < part.end[1]; ++y)
            for (long long x = part.begin[0]; x < part.end[0]; ++x)
                differing += part_values[part.site(x, y, z)] != whole.values[whole.extents.site(x, y, z)];
    return differing;
}
}  // namespace

TEST_CASE("a part of a grid reads the whole grid's values there, bit for bit, whatever its axes", "[io][vdb]") {
    const TempDir dir("parts");
    const auto path = dir.path / "p.vdb";
    const lbl::Extents e{11, 8, 9};
    const std::vector<float> values = sparse_random(e, 5);
    // Offset index boxes, scale 0.5, with none, one and all axes reversed.
    const std::vector<openvdb::Vec3d> scales{{0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}, {-0.5, -0.5, -0.5}};
    for (const auto& scale : scales) {
        openvdb::Mat4d m(openvdb::Mat4d::identity());
        m.setToScale(scale);
        m.setTranslation(openvdb::Vec3d(3, -1, 2));
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
        auto voxels = grid->getAccessor();
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x)
                    if (const float v = values[e.site(x, y, z)]; v != 0.0f)
                        voxels.setValueOn(openvdb::Coord(int(x) - 4, int(y) + 7, int(z) - 2), v);
        write_with_openvdb(path, {grid});
        const auto whole = lbl::io::read_vdb(path.string());
        const lbl::io::VdbActiveBox box = lbl::io::read_vdb_box(path.string());
        REQUIRE((box.extents.nx == whole.extents.nx && box.extents.ny == whole.extents.ny &&
                 box.extents.nz == whole.extents.nz));
        CHECK(box.index == std::array<std::int32_t, 6>{-4, 7, -2, 6, 14, 6});
        for (const lbl::Region part : {lbl::Region{{0, 0, 0}, {11, 8, 9}}, lbl::Region{{3, 1, 4}, {9, 8, 6}},
                                       lbl::Region{{10, 0, 0}, {11, 1, 9}}}) {
            const std::vector<float> read = lbl::io::read_vdb_part(path.string(), "", box, part);
            INFO("scale " << scale << ", part from " << part.begin[0] << ", " << part.begin[1] << ", "
                          << part.begin[2]);
            CHECK(differing_voxels(read, part, whole) == 0);
        }
        CHECK_THROWS_WITH(lbl::io::read_vdb_part(path.string(), "", box, lbl::Region{{0, 0, 0}, {12, 1, 1}}),
                          Catch::Contains("a part from 0 to 12 along x of a volume of 11"));
    }
    const fs::path smoke = data_dir / "smoke.vdb";
    if (!fs::exists(smoke)) return;
    const auto whole = lbl::io::read_vdb(smoke.string());
    const lbl::io::VdbActiveBox box = lbl::io::read_vdb_box(smoke.string());
    const lbl::Region part{{40, 10, 20}, {90, 50, 41}};
    CHECK(differing_voxels(lbl::io::read_vdb_part(smoke.string(), "density", box, part), part, whole) == 0);
}
