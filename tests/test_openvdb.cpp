// OpenVDB volumes: the shared smoke sample, a write-read round trip, and
// files that are missing, broken or hold no usable grid.
#include <catch2/catch.hpp>

#include "require.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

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
