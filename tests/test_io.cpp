// Volume input: the Mitsuba .vol reader on the shared sample and on broken files.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>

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
        WARN("sample volume not found at " << path << "; test skipped");
        return;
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
    const std::string good = header + i32(1) + i32(2) + i32(2) + i32(2) + i32(1) + std::string(24, '\0');
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-short.vol", good + std::string(8, '\0')).string()),
                      Contains("data is truncated"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(write_file("lbl-enc.vol", header + i32(2)).string()),
                      Contains("encoding 2"));
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol(
                          write_file("lbl-neg.vol", header + i32(1) + i32(0) + i32(2) + i32(2) + i32(1)).string()),
                      Contains("not positive"));
    CHECK(lbl::io::read_mitsuba_vol(write_file("lbl-ok.vol", good + std::string(32, '\0')).string()).values.size() ==
          8);
}
