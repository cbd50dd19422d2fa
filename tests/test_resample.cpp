// From a volume file to a lattice density: lattice sizes, resampling filters,
// the density checks, and whole-or-nothing output files.
#include <catch2/catch.hpp>

#include "require.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include <unistd.h>

#include <lbl/io/atomic_file.hpp>
#include <lbl/io/mitsuba_vol.hpp>
#include <lbl/io/resample.hpp>

#include "temp_files.hpp"

using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {
const fs::path data_dir = LBL_SHARED_DATA;

lbl::io::GridVolume volume(lbl::Extents e, std::vector<float> values) {
    lbl::io::GridVolume v;
    v.extents = e;
    v.values = std::move(values);
    return v;
}

using lbl::test::read_all;
using lbl::test::TempDir;
}  // namespace

TEST_CASE("resample lattice extents keep the aspect ratio with the longest edge given", "[resample]") {
    using lbl::Extents;
    const Extents e = lbl::io::lattice_extents_for(Extents{44, 45, 53}, 64);
    // 44 * 64 / 53 = 53.13, 45 * 64 / 53 = 54.34.
    CHECK(e.nx == 53);
    CHECK(e.ny == 54);
    CHECK(e.nz == 64);
    const Extents half = lbl::io::lattice_extents_for(Extents{20, 10, 5}, 10);
    CHECK((half.nx == 10 && half.ny == 5 && half.nz == 3));  // 2.5 rounds up
    const Extents flat = lbl::io::lattice_extents_for(Extents{1000, 1, 3}, 10);
    CHECK((flat.nx == 10 && flat.ny == 1 && flat.nz == 1));  // never below 1
    CHECK_THROWS_WITH(lbl::io::lattice_extents_for(Extents{4, 4, 4}, 0),
                      Contains("lattice longest edge = 0 must be positive"));
    CHECK_THROWS_AS(lbl::io::lattice_extents_for(Extents{4, 4, 4}, -3), std::invalid_argument);
}

TEST_CASE("resample to the same size is the identity", "[resample]") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> values(5 * 4 * 3);
    for (float& v : values) v = u(rng);
    CHECK(lbl::io::resample(volume({5, 4, 3}, values), {5, 4, 3}) == values);
}

TEST_CASE("resample enlarging interpolates linearly between cell centres", "[resample]") {
    // Output centres at input coordinates -0.25, 0.25, 0.75, 1.25, the ends held.
    CHECK(lbl::io::resample(volume({2, 1, 1}, {0.0f, 1.0f}), {4, 1, 1}) ==
          std::vector<float>{0.0f, 0.25f, 0.75f, 1.0f});
    CHECK(lbl::io::resample(volume({1, 2, 1}, {0.0f, 1.0f}), {1, 4, 1}) ==
          std::vector<float>{0.0f, 0.25f, 0.75f, 1.0f});
    CHECK(lbl::io::resample(volume({1, 1, 2}, {0.0f, 1.0f}), {1, 1, 4}) ==
          std::vector<float>{0.0f, 0.25f, 0.75f, 1.0f});
    // Enlarged values stay within the input's range.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.2f, 0.6f);
    std::vector<float> values(3 * 4 * 5);
    for (float& v : values) v = u(rng);
    const auto big = lbl::io::resample(volume({3, 4, 5}, values), {7, 9, 11});
    REQUIRE(big.size() == 7u * 9u * 11u);
    const auto [lo, hi] = std::minmax_element(big.begin(), big.end());
    CHECK(*lo >= *std::min_element(values.begin(), values.end()));
    CHECK(*hi <= *std::max_element(values.begin(), values.end()));
}

TEST_CASE("resample shrinking averages the cells covered, keeping thin features", "[resample]") {
    CHECK(lbl::io::resample(volume({4, 1, 1}, {0.0f, 0.0f, 0.0f, 1.0f}), {2, 1, 1}) == std::vector<float>{0.0f, 0.5f});
    // A one-cell sheet in nine cells: point sampling at output centres 1.5,
    // 4.5, 7.5 could miss it; the box keeps a third of it.
    std::vector<float> sheet(9, 0.0f);
    sheet[4] = 1.0f;
    const auto thin = lbl::io::resample(volume({1, 9, 1}, sheet), {1, 3, 1});
    CHECK(thin[0] == 0.0f);
    CHECK(thin[1] == Approx(1.0 / 3.0));
    CHECK(thin[2] == 0.0f);
    // A ratio of 1.5: the middle cell is split between the two outputs.
    const auto split = lbl::io::resample(volume({1, 1, 3}, {3.0f, 6.0f, 9.0f}), {1, 1, 2});
    CHECK(split[0] == Approx((2 * 3.0 + 6.0) / 3));
    CHECK(split[1] == Approx((6.0 + 2 * 9.0) / 3));
    // The box filter keeps the mean.
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> values(20 * 17 * 13);
    for (float& v : values) v = u(rng);
    const auto small = lbl::io::resample(volume({20, 17, 13}, values), {7, 5, 4});
    REQUIRE(small.size() == 7u * 5u * 4u);
    const double mean_in = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
    const double mean_out = std::accumulate(small.begin(), small.end(), 0.0) / static_cast<double>(small.size());
    CHECK(mean_out == Approx(mean_in).epsilon(1e-5));
}

TEST_CASE("resample refuses multi-channel volumes", "[resample]") {
    auto v = volume({2, 2, 2}, std::vector<float>(24, 0.0f));
    v.channels = 3;
    CHECK_THROWS_WITH(lbl::io::resample(v, {4, 4, 4}), Contains("this one has 3 channels"));
}

TEST_CASE("resampled density: bad values are named by voxel, above 1 needs --normalize", "[resample]") {
    using lbl::io::prepare_density;
    const lbl::Extents e{2, 3, 4};
    const std::vector<float> zeros(e.sites(), 0.0f);
    auto with = [&](long long x, long long y, long long z, float v) {
        auto values = zeros;
        values[e.site(x, y, z)] = v;
        return values;
    };
    CHECK_THROWS_WITH(prepare_density(with(1, 2, 3, std::numeric_limits<float>::quiet_NaN()), e, false, "cloud"),
                      Contains("cloud: density at voxel (1, 2, 3) = nan is not a finite number"));
    CHECK_THROWS_WITH(prepare_density(with(0, 1, 0, std::numeric_limits<float>::infinity()), e, true, "cloud"),
                      Contains("voxel (0, 1, 0) = inf is not a finite number"));
    CHECK_THROWS_WITH(prepare_density(with(1, 0, 2, -0.5f), e, true, "cloud"),
                      Contains("voxel (1, 0, 2) = -0.5 is negative"));
    // The first bad voxel is the one named.
    auto two = with(1, 1, 1, -1.0f);
    two[e.site(0, 2, 3)] = -2.0f;
    CHECK_THROWS_WITH(prepare_density(two, e, false, "cloud"), Contains("(1, 1, 1) = -1"));
    CHECK_THROWS_WITH(prepare_density(with(0, 0, 1, 2.5f), e, false, "cloud"),
                      Contains("voxel (0, 0, 1) = 2.5, the maximum, is above 1") && Contains("--normalize"));
    CHECK_THROWS_AS(prepare_density(std::vector<float>(5), e, false, "cloud"), std::invalid_argument);

    auto scaled = prepare_density(with(0, 0, 1, 2.5f), e, true, "cloud");
    CHECK(scaled[e.site(0, 0, 1)] == 1.0f);
    // Normalize scales up too: the maximum is 1 either way.
    auto dim = with(1, 2, 0, 0.25f);
    dim[0] = 0.125f;
    scaled = prepare_density(dim, e, true, "cloud");
    CHECK(scaled[e.site(1, 2, 0)] == 1.0f);
    CHECK(scaled[0] == 0.5f);
    CHECK(prepare_density(dim, e, false, "cloud") == dim);
    // An empty medium is valid and stays empty.
    CHECK(prepare_density(zeros, e, true, "cloud") == zeros);
    CHECK(prepare_density(zeros, e, false, "cloud") == zeros);
}

TEST_CASE("resample the shared Mitsuba volume to a 64-site longest edge", "[resample]") {
    const auto path = data_dir / "volume.vol";
    if (!fs::exists(path)) {
        LBL_SKIP_SAMPLE(path.string(), "sample volume not found at " << path);
    }
    const auto source = lbl::io::read_mitsuba_vol(path.string());
    const lbl::Extents e = lbl::io::lattice_extents_for(source.extents, 64);
    CHECK(e.nx == 53);
    CHECK(e.ny == 54);
    CHECK(e.nz == 64);
    auto values = lbl::io::resample(source, e);
    REQUIRE(values.size() == e.sites());
    // Its densities reach 1.85: refused as they are, scaled to a maximum of exactly 1 on request.
    CHECK_THROWS_WITH(lbl::io::prepare_density(values, e, false, path.string()),
                      Contains("is above 1") && Contains("--normalize"));
    const auto density = lbl::io::prepare_density(values, e, true, path.string());
    const auto [lo, hi] = std::minmax_element(density.begin(), density.end());
    CHECK(*lo >= 0.0f);
    CHECK(*hi == 1.0f);
    // Linear interpolation does not overshoot: the largest resampled value is at most the source's.
    CHECK(*std::max_element(values.begin(), values.end()) <=
          *std::max_element(source.values.begin(), source.values.end()));
}

TEST_CASE("atomic write puts the finished file in place and no temporary", "[atomic]") {
    const TempDir dir("atomic-ok");
    const auto target = dir.path / "out.txt";
    std::ofstream(target) << "old";
    std::string used;
    lbl::io::write_atomically(target.string(), [&](const std::string& temp) {
        used = temp;
        CHECK(fs::path(temp).parent_path() == dir.path);
        std::ofstream(temp) << "new";
    });
    CHECK(used != target.string());
    CHECK(read_all(target) == "new");
    CHECK(dir.entries() == 1);
}

TEST_CASE("atomic write leaves no file when the writer throws, and keeps an old one", "[atomic]") {
    const TempDir dir("atomic-fail");
    const auto target = dir.path / "out.txt";
    auto failing = [](const std::string& temp) {
        std::ofstream(temp) << "half";
        throw std::logic_error("disk on fire");
    };
    CHECK_THROWS_WITH(lbl::io::write_atomically(target.string(), failing), "disk on fire");
    CHECK(dir.entries() == 0);

    std::ofstream(target) << "old";
    CHECK_THROWS_AS(lbl::io::write_atomically(target.string(), failing), std::logic_error);
    CHECK(read_all(target) == "old");
    CHECK(dir.entries() == 1);

    CHECK_THROWS_WITH(lbl::io::write_atomically(target.string(), [](const std::string&) {}),
                      Contains("the writer produced no file"));
    CHECK(read_all(target) == "old");
}

TEST_CASE("atomic write into a missing directory names it", "[atomic]") {
    const TempDir dir("atomic-nodir");
    const auto target = dir.path / "missing" / "out.txt";
    bool called = false;
    CHECK_THROWS_WITH(lbl::io::write_atomically(target.string(), [&](const std::string&) { called = true; }),
                      Contains("the directory " + (dir.path / "missing").string() + " does not exist"));
    CHECK_FALSE(called);
    CHECK_FALSE(fs::exists(dir.path / "missing"));
}

TEST_CASE("a y-up volume turns a quarter about x: each voxel lands where the rotation puts it", "[resample]") {
    // 2 x 3 x 4, one marked voxel at (1, 2, 0): the top of y, the bottom of z.
    lbl::io::GridVolume in = volume({2, 3, 4}, std::vector<float>(24, 0.0f));
    in.values[in.extents.site(1, 2, 0)] = 1.0f;
    in.values[in.extents.site(0, 0, 3)] = 2.0f;
    in.bounds = {0, 1, 2, 10, 20, 30};
    const lbl::io::GridVolume out = lbl::io::y_up_to_z_up(in);
    CHECK(out.extents.nx == 2);
    CHECK(out.extents.ny == 4);
    CHECK(out.extents.nz == 3);
    REQUIRE(out.values.size() == 24);
    // y was up, so it is now z: the marked voxel is at the top; z pointed towards the viewer
    // and now points along -y (a rotation, so x keeps its sense).
    CHECK(out.values[out.extents.site(1, 3, 2)] == 1.0f);
    CHECK(out.values[out.extents.site(0, 0, 0)] == 2.0f);
    CHECK(std::count(out.values.begin(), out.values.end(), 0.0f) == 22);
    CHECK(out.bounds == std::array<float, 6>{0, -30, 1, 10, -2, 20});
    // Two channels move together: 1 x 1 x 2, (0, 0, z) -> (0, 1 - z, 0).
    lbl::io::GridVolume two = volume({1, 1, 2}, {1, 2, 3, 4});
    two.channels = 2;
    const lbl::io::GridVolume turned = lbl::io::y_up_to_z_up(two);
    CHECK(turned.extents.ny == 2);
    CHECK(turned.values == std::vector<float>{3, 4, 1, 2});
    // A volume whose values do not fill its extents is refused, not read past its end.
    CHECK_THROWS_WITH(lbl::io::y_up_to_z_up(volume({4, 4, 4}, {})), Contains("0 values for 64 voxels"));
}

TEST_CASE("an output set moves all its files into place together, or none", "[atomic]") {
    const TempDir dir("output-set");
    const auto a = dir.path / "a.txt", b = dir.path / "b.txt";
    std::ofstream(a) << "old a";
    {
        lbl::io::OutputSet set;
        set.add(a.string());
        set.add(b.string());
        set.write(a.string(), [](const std::string& temp) { std::ofstream(temp) << "new a"; });
        set.write(b.string(), [](const std::string& temp) { std::ofstream(temp) << "new b"; });
        CHECK(read_all(a) == "old a");  // nothing in place before the commit
        CHECK_FALSE(fs::exists(b));
        set.commit();
    }
    CHECK(read_all(a) == "new a");
    CHECK(read_all(b) == "new b");
    CHECK(dir.entries() == 2);  // no temporary, no kept copy

    // A writer that fails: the file written before it is not moved, and no temporary stays.
    {
        lbl::io::OutputSet set;
        set.add(a.string());
        set.add(b.string());
        set.write(a.string(), [](const std::string& temp) { std::ofstream(temp) << "newer a"; });
        CHECK_THROWS_WITH(set.write(b.string(),
                                    [](const std::string& temp) {
                                        std::ofstream(temp) << "half";
                                        throw std::runtime_error("disk full");
                                    }),
                          "disk full");
    }
    CHECK(read_all(a) == "new a");
    CHECK(read_all(b) == "new b");
    CHECK(dir.entries() == 2);

    // A set never committed leaves nothing either.
    {
        lbl::io::OutputSet set;
        set.add(a.string());
        set.write(a.string(), [](const std::string& temp) { std::ofstream(temp) << "abandoned"; });
    }
    CHECK(read_all(a) == "new a");
    CHECK(dir.entries() == 2);
}

TEST_CASE("an output set whose last move fails puts back the files moved before it", "[atomic]") {
    const TempDir dir("output-set-undo");
    const auto a = dir.path / "a.txt", fresh = dir.path / "fresh.txt", last = dir.path / "last.txt";
    std::ofstream(a) << "old a";
    std::ofstream(last) << "old last";
    {
        lbl::io::OutputSet set;
        std::string last_temporary;
        for (const auto& p : {a, fresh, last}) {
            set.add(p.string());
            set.write(p.string(), [&](const std::string& temp) {
                std::ofstream(temp) << "new";
                last_temporary = temp;
            });
        }
        // The last file's temporary vanishes after it was written: its move fails.
        fs::remove(last_temporary);
        CHECK_THROWS_WITH(set.commit(), Contains(last.string() + ": cannot replace the file"));
    }
    CHECK(read_all(a) == "old a");   // replaced, then put back
    CHECK_FALSE(fs::exists(fresh));  // new, then removed
    CHECK(read_all(last) == "old last");
    CHECK(dir.entries() == 2);  // no temporary, no kept copy

    // A target that has become a folder cannot be kept: nothing is moved.
    {
        lbl::io::OutputSet set;
        for (const auto& p : {a, fresh}) {
            set.add(p.string());
            set.write(p.string(), [](const std::string& temp) { std::ofstream(temp) << "new"; });
        }
        fs::create_directory(fresh);
        std::ofstream(fresh / "inside") << "x";
        CHECK_THROWS_WITH(set.commit(), Contains(fresh.string() + ": cannot keep the file being replaced"));
    }
    CHECK(read_all(a) == "old a");
    CHECK(dir.entries() == 3);
}

TEST_CASE("an output set refuses what it must not replace before anything is written", "[atomic]") {
    const TempDir dir("output-set-checks");
    const auto a = dir.path / "a.txt";
    std::ofstream(a) << "old a";
    {
        lbl::io::OutputSet set;
        set.add(a.string());
        CHECK_THROWS_WITH(set.add((dir.path / "." / "a.txt").string()), Contains("given for two outputs"));
        fs::create_symlink("a.txt", dir.path / "link.txt");
        CHECK_THROWS_WITH(set.add((dir.path / "link.txt").string()), Contains("given for two outputs"));
        CHECK_THROWS_WITH(set.add(dir.path.string()), Contains("it is a directory"));
        CHECK_THROWS_AS(set.add(""), std::invalid_argument);
        CHECK_THROWS_WITH(set.add((dir.path / "missing" / "b.txt").string()), Contains("does not exist"));
    }
    // Write-protected by its mode bits: refused even where this process could write it (root).
    const auto locked = dir.path / "locked.txt";
    std::ofstream(locked) << "keep";
    fs::permissions(locked, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
    {
        lbl::io::OutputSet set;
        CHECK_THROWS_WITH(set.add(locked.string()), Contains("locked.txt: cannot write: the file is write-protected"));
        CHECK_THROWS_WITH(lbl::io::write_atomically(locked.string(), [](const std::string&) {}),
                          Contains("write-protected"));
    }
    CHECK(read_all(locked) == "keep");
    fs::permissions(locked, fs::perms::owner_write, fs::perm_options::add);
    // Not a regular file: never renamed over.
    if (fs::exists("/dev/null")) {
        lbl::io::OutputSet set;
        CHECK_THROWS_WITH(set.add("/dev/null"), Contains("not a regular file"));
    }
}

TEST_CASE("an output set writes through a symbolic link and keeps it; it removes the folders it made", "[atomic]") {
    const TempDir dir("output-set-links");
    fs::create_directory(dir.path / "real");
    const auto real = dir.path / "real" / "a.txt", link = dir.path / "link.txt";
    std::ofstream(real) << "old";
    fs::create_symlink(fs::path("real") / "a.txt", link);
    lbl::io::write_atomically(link.string(), [](const std::string& temp) { std::ofstream(temp) << "new"; });
    CHECK(fs::is_symlink(link));
    CHECK(read_all(real) == "new");
    CHECK(std::distance(fs::directory_iterator(dir.path / "real"), fs::directory_iterator()) == 1);

    const auto deep = dir.path / "made" / "deeper" / "b.txt";
    {
        lbl::io::OutputSet set(lbl::io::OutputSet::Folders::create);
        set.add(deep.string());
        CHECK(fs::is_directory(deep.parent_path()));
    }  // not committed
    CHECK_FALSE(fs::exists(dir.path / "made"));
    {
        lbl::io::OutputSet set(lbl::io::OutputSet::Folders::create);
        set.add(deep.string());
        set.write(deep.string(), [](const std::string& temp) { std::ofstream(temp) << "b"; });
        set.commit();
    }
    CHECK(read_all(deep) == "b");
}

TEST_CASE("a part of a volume resamples to the whole's values there, bit for bit", "[resample]") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    using lbl::Extents;
    using lbl::Region;
    // Shrinking, enlarging and keeping, mixed over the axes; odd sizes.
    const std::vector<std::pair<Extents, Extents>> cases{{{23, 17, 29}, {9, 13, 29}},
                                                         {{7, 9, 5}, {19, 9, 12}},
                                                         {{40, 3, 11}, {13, 7, 11}},
                                                         {{12, 12, 12}, {12, 12, 12}}};
    for (const auto& [source, target] : cases) {
        std::vector<float> values(source.sites());
        for (float& v : values) v = u(rng);
        const std::vector<float> whole = lbl::io::resample(volume(source, values), target);
        for (int trial = 0; trial < 20; ++trial) {
            Region sites;
            for (std::size_t a = 0; a < 3; ++a) {
                std::uniform_int_distribution<long long> at(0, target[int(a)] - 1);
                long long lo = at(rng), hi = at(rng);
                if (lo > hi) std::swap(lo, hi);
                sites.begin[a] = lo;
                sites.end[a] = hi + 1;
            }
            const Region box = lbl::io::source_box(source, target, sites);
            std::vector<float> part(box.extents().sites());
            for (long long z = box.begin[2]; z < box.end[2]; ++z)
                for (long long y = box.begin[1]; y < box.end[1]; ++y)
                    for (long long x = box.begin[0]; x < box.end[0]; ++x)
                        part[box.site(x, y, z)] = values[source.site(x, y, z)];
            const std::vector<float> resampled = lbl::io::resample_part(part, source, box, target, sites);
            long long differing = 0;
            for (long long z = sites.begin[2]; z < sites.end[2]; ++z)
                for (long long y = sites.begin[1]; y < sites.end[1]; ++y)
                    for (long long x = sites.begin[0]; x < sites.end[0]; ++x)
                        differing += resampled[sites.site(x, y, z)] != whole[target.site(x, y, z)];
            CHECK(differing == 0);
            // The box is what the part needs: a voxel less is refused.
            Region less = box;
            if (less.extents().nx > 1) {
                ++less.begin[0];
                std::vector<float> short_part(less.extents().sites());
                CHECK_THROWS_WITH(lbl::io::resample_part(short_part, source, less, target, sites),
                                  Contains("lacks voxels"));
            }
        }
    }
}

TEST_CASE("a part of a y-up volume turns as the whole does", "[resample]") {
    using lbl::Region;
    const lbl::Extents e{4, 5, 6};
    lbl::io::GridVolume in = volume(e, std::vector<float>(e.sites()));
    std::iota(in.values.begin(), in.values.end(), 0.0f);
    const lbl::io::GridVolume whole = lbl::io::y_up_to_z_up(in);
    const Region z_up{{1, 2, 0}, {3, 6, 4}};  // a box of the turned volume (4 x 6 x 5)
    const Region box = lbl::io::y_up_box(z_up, e);
    std::vector<float> part(box.extents().sites());
    for (long long z = box.begin[2]; z < box.end[2]; ++z)
        for (long long y = box.begin[1]; y < box.end[1]; ++y)
            for (long long x = box.begin[0]; x < box.end[0]; ++x) part[box.site(x, y, z)] = in.values[e.site(x, y, z)];
    Region turned;
    const std::vector<float> out = lbl::io::y_up_to_z_up(part, e, box, turned);
    CHECK(turned.begin == z_up.begin);
    CHECK(turned.end == z_up.end);
    for (long long z = turned.begin[2]; z < turned.end[2]; ++z)
        for (long long y = turned.begin[1]; y < turned.end[1]; ++y)
            for (long long x = turned.begin[0]; x < turned.end[0]; ++x)
                CHECK(out[turned.site(x, y, z)] == whole.values[whole.extents.site(x, y, z)]);
}

TEST_CASE("a part of a .vol file reads the whole file's values there", "[resample][io]") {
    const TempDir dir("vol-part");
    const fs::path path = dir.path / "part.vol";
    const lbl::Extents e{7, 5, 6};
    {
        std::ofstream out(path, std::ios::binary);
        out.write("VOL\x03", 4);
        auto i32 = [&](std::int32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
        auto f32 = [&](float v) { out.write(reinterpret_cast<const char*>(&v), 4); };
        for (std::int32_t v : {1, int(e.nx), int(e.ny), int(e.nz), 1}) i32(v);
        for (float b : {0.f, 0.f, 0.f, 1.f, 1.f, 1.f}) f32(b);
        for (std::size_t i = 0; i < e.sites(); ++i) f32(0.25f * float(i));
    }
    const lbl::io::GridVolume whole = lbl::io::read_mitsuba_vol(path.string());
    const lbl::Region box{{2, 1, 3}, {7, 4, 5}};
    const std::vector<float> part = lbl::io::read_mitsuba_vol_part(path.string(), box);
    REQUIRE(part.size() == box.extents().sites());
    for (long long z = box.begin[2]; z < box.end[2]; ++z)
        for (long long y = box.begin[1]; y < box.end[1]; ++y)
            for (long long x = box.begin[0]; x < box.end[0]; ++x)
                CHECK(part[box.site(x, y, z)] == whole.values[e.site(x, y, z)]);
    CHECK(lbl::io::read_mitsuba_vol_header(path.string()).extents.nx == 7);
    CHECK_THROWS_WITH(lbl::io::read_mitsuba_vol_part(path.string(), lbl::Region{{0, 0, 0}, {8, 1, 1}}),
                      Contains("a part from 0 to 8 along x of a volume of 7"));
    // A part's bad voxel is named in the whole volume's coordinates.
    std::vector<float> bad(part);
    bad[box.extents().site(1, 2, 0)] = -1.0f;
    CHECK_THROWS_WITH(lbl::io::density_maximum(bad, box, true, "cloud"), Contains("voxel (3, 3, 3) = -1"));
}
