// lbl-cloud end to end: it writes what it is asked for, and bad input ends with
// a clear message, exit status 2 and no output file.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <lbl/io/openvdb.hpp>
#include <lbl/render/image.hpp>

// stb_image decodes the PNG files, to check their pixels.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wpedantic"
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

#include "require.hpp"
#include "temp_files.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
    int status;
    std::string out, err;
};

using lbl::test::read_all;

fs::path work_dir() {
    const fs::path d = fs::temp_directory_path() / ("lbl-cloud-tool-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
}

/// Runs lbl-cloud with args; shell_prefix runs first in the same shell (e.g. a ulimit).
Result run_tool(const std::string& args, const std::string& shell_prefix = "") {
    const fs::path d = work_dir();
    const std::string command = shell_prefix + std::string(LBL_CLOUD_TOOL) + " --progress off " + args + " > " +
                                (d / "stdout").string() + " 2> " + (d / "stderr").string();
    const int raw = std::system(command.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, read_all(d / "stdout"), read_all(d / "stderr")};
}

/// The 8-bit RGB pixels of a PNG file, row 0 at the top; empty when it does not decode.
std::vector<std::uint8_t> png_pixels(const fs::path& p, int& width, int& height) {
    const std::string bytes = read_all(p);
    int channels = 0;
    stbi_uc* pixels = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()), &width,
                                            &height, &channels, 3);
    if (!pixels) return {};
    std::vector<std::uint8_t> out(pixels, pixels + std::size_t(width) * std::size_t(height) * 3);
    stbi_image_free(pixels);
    return out;
}

/// The names in folder d that hold ".tmp": temporaries or kept copies left behind.
std::vector<std::string> temporaries_in(const fs::path& d) {
    std::vector<std::string> found;
    for (const auto& f : fs::recursive_directory_iterator(d))
        if (f.path().filename().string().find(".tmp") != std::string::npos) found.push_back(f.path().string());
    return found;
}

void write_vol(const fs::path& p, int n, float value, int ny = 0, int nz = 0) {
    std::ofstream out(p, std::ios::binary);
    const int nx = n;
    ny = ny ? ny : n;
    nz = nz ? nz : n;
    out.write("VOL\x03", 4);
    auto i32 = [&](std::int32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    auto f32 = [&](float v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    i32(1);
    i32(nx);
    i32(ny);
    i32(nz);
    i32(1);
    for (float b : {0.f, 0.f, 0.f, 1.f, 1.f, 1.f}) f32(b);
    for (int i = 0; i < nx * ny * nz; ++i) f32(i == nx * ny * nz / 2 ? value : 0.5f);
}

}  // namespace

TEST_CASE("lbl-cloud lights a small generated cloud and writes PNG, PFM and VDB", "[tool]") {
    const fs::path d = work_dir() / "ok";
    fs::remove_all(d);
    const auto png = d / "cloud.png", pfm = d / "cloud.pfm", vdb = d / "light.vdb";
    const Result r = run_tool("--size 20 --width 32 --height 24 --output " + png.string() + " --pfm " + pfm.string() +
                              " --vdb " + vdb.string());
    INFO(r.out << r.err);
    REQUIRE(r.status == 0);
    // The default: a water cloud on the physical model, its droplet phase truncated by delta-M.
    CHECK_THAT(r.out,
               Catch::Matchers::Contains("20 x 20 x 20 = 8000 sites, D3Q19 physical Henyey-Greenstein, density field"));
    CHECK_THAT(r.out, Catch::Matchers::Contains("sigma_s = 0.999, sigma_a = 0.001, cloud phase (droplets 20 um)"));
    CHECK_THAT(r.out, Catch::Matchers::Contains("delta-M: 0.691 of the scattering stays in the beam"));
    CHECK_THAT(r.out, Catch::Matchers::Contains("(tolerance 1e-05, converged)"));  // not "NOT converged"
    CHECK_THAT(r.out, Catch::Matchers::Contains("MLUPS"));
    const auto image = lbl::render::read_pfm(pfm);
    CHECK(image.width == 32);
    CHECK(image.height == 24);
    // The PNG is the PFM's radiance through the tone map (exposure 0.5, filmic, sRGB), pixel for
    // pixel, rows in the same order.
    int width = 0, height = 0;
    const std::vector<std::uint8_t> pixels = png_pixels(png, width, height);
    REQUIRE(width == 32);
    REQUIRE(height == 24);
    CHECK(pixels == lbl::render::tone_map(image, {0.5, lbl::render::ToneCurve::filmic}));
    // Not a picture that reads the same upside down, so that the rows' order is checked too.
    lbl::render::Image flipped = image;
    for (int row = 0; row < image.height; ++row)
        for (int column = 0; column < image.width; ++column)
            for (int c = 0; c < 3; ++c) flipped.at(row, column, c) = image.at(image.height - 1 - row, column, c);
    CHECK(pixels != lbl::render::tone_map(flipped, {0.5, lbl::render::ToneCurve::filmic}));
    const auto light = lbl::io::read_vdb(vdb.string(), "light");
    const auto scattered = lbl::io::read_vdb(vdb.string(), "light_scattered");
    const auto density = lbl::io::read_vdb(vdb.string(), "density");
    CHECK(density.extents.nz <= 20);
    CHECK(light.values.size() > 0);
    CHECK(scattered.values.size() > 0);
    // The default's lattice phase is anisotropic: the scattered light's net flux comes with it.
    for (const char* axis : {"x", "y", "z"})
        CHECK(lbl::io::read_vdb(vdb.string(), std::string("light_scattered_flux_") + axis).values.size() > 0);
    for (const auto& f : fs::directory_iterator(d))
        CHECK(f.path().filename().string().find(".tmp") == std::string::npos);
}

TEST_CASE("lbl-cloud refuses bad input with status 2 and writes nothing", "[tool][validation]") {
    const fs::path d = work_dir() / "bad";
    fs::remove_all(d);
    fs::create_directories(d);
    const fs::path png = d / "never.png";
    auto refuses = [&](const std::string& args, const std::string& message) {
        const Result r = run_tool(args + " --size 12 --output " + png.string());
        INFO("args: " << args << "\nstderr: " << r.err);
        CHECK(r.status == 2);
        CHECK_THAT(r.err, Catch::Matchers::Contains(message));
        CHECK_FALSE(fs::exists(png));
    };
    refuses("--input " + (d / "missing.vdb").string(), "missing.vdb");
    refuses("--march-step 1e-9", "march step (voxels) = 1e-09 is outside the valid range [0.001");
    // Outputs are checked before the lighting: a directory, or one path given twice, leaves nothing.
    fs::create_directories(d / "a-dir.vdb");
    refuses("--vdb " + (d / "a-dir.vdb").string(), "a-dir.vdb: cannot write: it is a directory");
    // The same file under two names, each of its own format: a link.
    fs::create_symlink(png.filename(), d / "same.pfm");
    refuses("--pfm " + (d / "same.pfm").string(), "given for two outputs");
    refuses("--seed -1", "a seed is a whole number >= 0, not -1");
    refuses("--coarse-cells 3x", "--coarse-cells: expected auto or a whole number 0 to 1024");
    refuses("--coarse-cells -1", "--coarse-cells: expected auto or a whole number 0 to 1024");
    // An output under a file, a name that is an extension alone, or one too long for the file
    // system (with its temporary's suffix): named before the lighting (once: "the directory does
    // not exist", "give a name ending in .pfm", a failure after the lighting).
    std::ofstream(d / "a-file") << "x";
    refuses("--pfm " + (d / "a-file" / "x.pfm").string(), (d / "a-file").string() + " is a file, not a directory");
    refuses("--pfm " + (d / ".pfm").string(), "the name is the extension alone; give a name before .pfm");
    refuses("--pfm " + (d / (std::string(240, 'n') + ".pfm")).string(),
            "its name is 244 characters; this file system takes");

    const fs::path garbage = d / "garbage.vdb";
    std::ofstream(garbage) << "this is not a VDB file at all, just text";
    refuses("--input " + garbage.string(), "garbage.vdb");

    const std::string smoke = std::string(LBL_SHARED_DATA) + "/smoke.vdb";
    if (fs::exists(smoke)) {
        const std::string bytes = read_all(smoke);
        const fs::path truncated = d / "truncated.vdb";
        std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
        refuses("--input " + truncated.string(), "truncated.vdb");
    } else if (lbl::test::sample_required(smoke)) {
        FAIL("sample volume not found at " << smoke << " (LBL_TESTS_REQUIRE=all)");
    }

    lbl::io::initialize_openvdb();
    const fs::path vectors = d / "vectors.vdb";
    {
        auto grid = openvdb::Vec3SGrid::create();
        grid->setName("velocity");
        grid->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(1, 0, 0));
        openvdb::io::File(vectors.string()).write({grid});
    }
    refuses("--input " + vectors.string(), "no scalar (float or double) grid");

    const fs::path nan_vol = d / "nan.vol", negative_vol = d / "negative.vol", bright_vol = d / "bright.vol";
    write_vol(nan_vol, 6, std::nanf(""));
    write_vol(negative_vol, 6, -0.25f);
    write_vol(bright_vol, 6, 1.5f);
    refuses("--input " + nan_vol.string(), "is not a finite number");
    refuses("--input " + negative_vol.string(), "-0.25");
    refuses("--input " + bright_vol.string(), "--normalize");
    refuses("--input " + d.string() + "/x.txt", "x.txt");
    refuses("--sun 0,0,0", "sun direction is zero");
    refuses("--width 0", "--width = 0 must be positive");
    refuses("--height 0", "--height = 0 must be positive");
    refuses("--model seed --sigma-s 2.5", "sigma_s = 2.5");
    refuses("--model seed --phase cloud", "the cloud phase function needs the physical model");
    refuses("--phase cloud --g 0.5", "leave g at 0");
    refuses("--droplet-diameter 2", "droplet diameter");
    // A setting the medium does not use is refused (once ignored without a word).
    refuses("--phase hg --droplet-diameter 30", "--droplet-diameter applies to the cloud phase");
    refuses("--model seed --droplet-diameter 0", "--droplet-diameter applies to the cloud phase");
    refuses("--model seed --truncation none", "--truncation applies to the physical model");
    refuses("--g 1", "g = 1");
    refuses("--tolerance 0", "tolerance = 0");
    // The voxel size is refused as itself, not later as a camera that cannot be placed.
    refuses("--voxel-size 0", "--voxel-size = 0 is outside the valid range");
    refuses("--voxel-size nan", "--voxel-size = nan is not a number");
    refuses("--voxel-size 1e-320", "--voxel-size = 1e-320 is outside the valid range");
    refuses("--fov 1e-320", "--fov = 1e-320 is outside the valid range [0.01, 179]");
    refuses("--fov 179.5", "--fov = 179.5 is outside the valid range [0.01, 179]");
    // Settings of an input file, given with none, are refused rather than ignored.
    refuses("--grid density", "--grid requires --input");
    refuses("--up y", "--up requires --input");
    refuses("--normalize", "--normalize requires --input");
    refuses("--input " + nan_vol.string() + " --grid density", "is a .vol file, which has no named grids");
    const fs::path scene = d / "needs-input.toml";
    for (const std::string setting : {"grid = \"density\"", "up = \"y\"", "normalize = true"}) {
        std::ofstream(scene) << setting << "\n";
        refuses("--scene " + scene.string(), "requires --input");
    }

    // The same bright volume is accepted when normalised.
    const Result ok = run_tool("--input " + bright_vol.string() +
                               " --normalize --size 12 --width 16 --height 12 --output " + png.string());
    INFO(ok.err);
    CHECK(ok.status == 0);
    CHECK(fs::exists(png));
}

TEST_CASE("lbl-cloud warns when the camera misses the volume", "[tool]") {
    const fs::path png = work_dir() / "away.png";
    const Result r = run_tool(
        "--size 12 --width 16 --height 12 --camera -50,-50,-50 --target -100,-100,-100 --output " + png.string());
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK_THAT(r.err, Catch::Matchers::Contains("warning: the camera's view misses the volume"));
}

TEST_CASE("lbl-cloud warns of stable but oscillating settings, naming the decay factor", "[tool][stability]") {
    const Result calm = run_tool("--size 12 --width 8 --height 8 --model seed --output " +
                                 (work_dir() / "calm.png").string());
    INFO(calm.out << calm.err);
    CHECK_THAT(calm.out, Catch::Matchers::Contains("stability       stable (spectral radius 1"));
    CHECK_THAT(calm.err, !Catch::Matchers::Contains("oscillating"));
    const Result stiff = run_tool("--size 12 --width 8 --height 8 --model seed --sigma-s 1.9 --sigma-a 0.05 --output " +
                                  (work_dir() / "stiff.png").string());
    INFO(stiff.out << stiff.err);
    CHECK(stiff.status == 0);
    CHECK_THAT(stiff.err, Catch::Matchers::Contains("warning: sigma_s = 1.9, sigma_a = 0.05, g = 0: stable but "
                                                    "oscillating") &&
                              Catch::Matchers::Contains("factor 0.95 per step (135 steps to fall to 1e-3)"));
    CHECK_THAT(stiff.out, Catch::Matchers::Contains("stable but oscillating"));
}

TEST_CASE("lbl-cloud --model physical: per-length coefficients, refused when negative, warned when coarse",
          "[tool][physical]") {
    const Result ok = run_tool(
        "--size 12 --width 8 --height 8 --model physical --sigma-s 0.9 --sigma-a 0.1 --g 0 "
        "--phase hg --output " +
        (work_dir() / "physical.png").string());
    INFO(ok.out << ok.err);
    CHECK(ok.status == 0);
    CHECK_THAT(ok.out, Catch::Matchers::Contains("D3Q19 physical isotropic"));  // the default lattice
    const Result bad = run_tool("--size 12 --model physical --sigma-s=-1 --output " +
                                (work_dir() / "never.png").string());
    CHECK(bad.status == 2);
    CHECK_THAT(bad.err, Catch::Matchers::Contains("sigma_s = -1 is outside the valid range [0, inf)"));
    CHECK_FALSE(fs::exists(work_dir() / "never.png"));
    // sigma_t 4 per unit length is valid for the physical model; one voxel of length 1 is 4 mean free paths
    // (isotropic: delta-M would lengthen the lattice's free path).
    const Result coarse = run_tool(
        "--size 12 --width 8 --height 8 --model physical --phase hg --sigma-s 3.5 --sigma-a 0.5 --output " +
        (work_dir() / "coarse.png").string());
    INFO(coarse.err);
    CHECK(coarse.status == 0);
    CHECK_THAT(coarse.err,
               Catch::Matchers::Contains("sigma_t h = 4 > 1") && Catch::Matchers::Contains("use a voxel size <= 0.25"));
}

TEST_CASE("lbl-cloud --lattice: D3Q27 and D3Q19 light the physical cloud alike; the seed's model is D3Q19's",
          "[tool][physical]") {
    const fs::path d = work_dir();
    auto image = [&](const std::string& lattice) {
        const fs::path pfm = d / ("lattice-" + lattice + ".pfm");
        const Result r = run_tool("--size 16 --width 24 --height 18 --model physical --g 0.6 --lattice " + lattice +
                                  " --output \"\" --pfm " + pfm.string());
        INFO(r.out << r.err);
        REQUIRE(r.status == 0);
        CHECK_THAT(r.out, Catch::Matchers::Contains((lattice == "d3q27" ? "D3Q27" : "D3Q19") +
                                                    std::string(" physical Henyey-Greenstein")));
        return lbl::render::read_pfm(pfm);
    };
    const auto q27 = image("d3q27"), q19 = image("d3q19");
    REQUIRE(q27.rgb.size() == q19.rgb.size());
    double diff = 0, sum = 0;
    for (std::size_t i = 0; i < q27.rgb.size(); ++i) {
        diff += std::abs(double(q27.rgb[i]) - q19.rgb[i]);
        sum += std::abs(double(q19.rgb[i]));
    }
    INFO("relative L1 difference of the images: " << diff / sum);
    CHECK(diff / sum > 0.0);   // two lattices
    CHECK(diff / sum < 0.05);  // the same cloud
    const Result seed = run_tool("--size 12 --model seed --lattice d3q27 --output " + (d / "never27.png").string());
    CHECK(seed.status == 2);
    CHECK_THAT(seed.err, Catch::Matchers::Contains("the seed's model is defined on D3Q19"));
    CHECK_FALSE(fs::exists(d / "never27.png"));
    const Result bad = run_tool("--size 12 --lattice d3q15");
    CHECK(bad.status == 2);
    CHECK_THAT(bad.err, Catch::Matchers::Contains("--lattice: d3q15 not in"));
}

TEST_CASE("lbl-cloud reads its settings from a scene file; flags win", "[tool]") {
    const fs::path d = work_dir();
    const fs::path scene = d / "scene.toml", png = d / "scene.png";
    std::ofstream(scene) << "# a small HG scene\nsize = 14\nwidth = 20\nheight = 10\nsun = [1.0, 0.0, -1.0]\ng = 0.5\n";
    const Result r = run_tool("--scene " + scene.string() + " --height 12 --output " + png.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.out, Catch::Matchers::Contains("14 x 14 x 14 = 2744 sites, D3Q19 physical Henyey-Greenstein"));
    CHECK_THAT(r.out, Catch::Matchers::Contains("g = 0.5, physical model"));  // g asks for HG
    const std::string bytes = read_all(png);
    REQUIRE(bytes.size() > 24);
    auto be32 = [&](std::size_t at) {
        return (unsigned(std::uint8_t(bytes[at])) << 24) | (unsigned(std::uint8_t(bytes[at + 1])) << 16) |
               (unsigned(std::uint8_t(bytes[at + 2])) << 8) | unsigned(std::uint8_t(bytes[at + 3]));
    };
    CHECK(be32(16) == 20);  // IHDR width, from the file
    CHECK(be32(20) == 12);  // IHDR height, from the flag
    std::ofstream(scene) << "sizee = 14\n";
    const Result bad = run_tool("--scene " + scene.string() + " --output " + png.string());
    CHECK(bad.status == 2);
    CHECK_THAT(bad.err, Catch::Matchers::Contains("sizee"));
    // A setting with no value is refused by name, not read as 0.
    std::ofstream(scene) << "size = 12\nsigma-s =\n";
    const fs::path never = d / "never-empty.png";
    const Result empty = run_tool("--scene " + scene.string() + " --output " + never.string());
    CHECK(empty.status == 2);
    CHECK_THAT(empty.err, Catch::Matchers::Contains("the scene file sets sigma-s to nothing"));
    CHECK_FALSE(fs::exists(never));
}

TEST_CASE("lbl-cloud makes a sun direction of huge components unit without overflow", "[tool][validation]") {
    const fs::path d = work_dir();
    const fs::path pfm = d / "huge-sun.pfm";
    const Result r = run_tool("--size 12 --width 16 --height 12 --sun 1e308,0,-1e308 --pfm " + pfm.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    const lbl::render::Image image = lbl::render::read_pfm(pfm);
    for (float v : image.rgb) REQUIRE(std::isfinite(v));
}

TEST_CASE("lbl-cloud's picture is finite at the smallest coefficients, by either light and solver",
          "[tool][validation]") {
    // sigma_s 5e-324: the lattice's truncated sigma_s* underflows to 0 while the sun's single
    // scattering still has the scene's sigma_s (once a NaN in most pixels, exit 0).
    const fs::path d = work_dir();
    for (const std::string args : {"--sigma-s 5e-324 --phase cloud --light single+multiple",
                                   "--sigma-s 5e-324 --sigma-a 0 --phase cloud --light single+multiple --solver step",
                                   "--sigma-s 5e-324 --sigma-a 5e-324 --light lattice", "--sigma-s 0 --sigma-a 0"}) {
        const fs::path pfm = d / "tiny-coefficients.pfm";
        const Result r = run_tool("--size 16 --width 24 --height 24 --output \"\" --pfm " + pfm.string() + " " + args);
        INFO(args << ": " << r.err << r.out);
        REQUIRE(r.status == 0);
        CHECK_THAT(r.out, !Catch::Matchers::Contains("nan") && !Catch::Matchers::Contains("inf "));
        const lbl::render::Image image = lbl::render::read_pfm(pfm);
        for (float v : image.rgb) REQUIRE(std::isfinite(v));
    }
}

TEST_CASE("lbl-cloud stopped by --max-steps is not converged (status 3), at odd step counts too", "[tool]") {
    const fs::path d = work_dir();
    for (int steps : {1, 2, 3, 5}) {
        const fs::path png = d / ("max-steps-" + std::to_string(steps) + ".png");
        const Result r = run_tool("--size 12 --width 8 --height 8 --solver step --max-steps " + std::to_string(steps) +
                                  " --output " + png.string());
        INFO("--max-steps " << steps << ": " << r.err);
        CHECK(r.status == 3);
        CHECK_THAT(r.err, Catch::Matchers::Contains("not converged"));
        CHECK(fs::exists(png));
    }
}

// Under AddressSanitizer the resident memory holds its shadow and quarantine: no limit near it holds.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool sanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool sanitized = true;
#else
constexpr bool sanitized = false;
#endif
#else
constexpr bool sanitized = false;
#endif

TEST_CASE("lbl-cloud --solver auto sweeps where sweeps run and fit, and steps elsewhere", "[tool]") {
    const fs::path d = work_dir();
    const std::string png = " --output " + (d / "auto.png").string();
    const Result sweeps = run_tool("--size 12 --width 8 --height 8" + png);
    INFO(sweeps.out << sweeps.err);
    CHECK(sweeps.status == 0);
    CHECK_THAT(sweeps.out, Catch::Matchers::Contains("  sweeps ") && !Catch::Matchers::Contains("  steps "));
    const Result half = run_tool("--size 12 --width 8 --height 8 --storage half" + png);
    INFO(half.out << half.err);
    CHECK(half.status == 0);
    CHECK_THAT(half.out, Catch::Matchers::Contains("  steps ") && !Catch::Matchers::Contains("--solver auto"));
    const Result refused = run_tool("--size 12 --width 8 --height 8 --storage half --solver sweep" + png);
    CHECK(refused.status != 0);
    CHECK_THAT(refused.err, Catch::Matchers::Contains("--solver sweep stores float; --storage half is for time stepping"));

    // Where the sweeps' memory does not fit and stepping's does, auto steps and says why. The limit
    // lies halfway between the two runs' own estimates (what each holds beside what the tool held).
    if (sanitized) return;
    auto held = [&](const std::string& solver) {
        const Result r = run_tool("--size 96 --width 8 --height 8 --solver " + solver + " --max-steps 4 --max-sweeps 1" + png);
        const std::regex line(
            "estimated before the run \\(([0-9.]+) (kB|MB|GB) for the run beside the ([0-9.]+) (kB|MB|GB) held");
        std::smatch m;
        INFO(r.out << r.err);
        REQUIRE(std::regex_search(r.out, m, line));
        auto bytes = [](const std::string& number, const std::string& unit) {
            return std::stod(number) * (unit == "kB" ? 1e3 : unit == "MB" ? 1e6 : 1e9);
        };
        return std::pair{bytes(m[1], m[2]), bytes(m[3], m[4])};
    };
    const auto [step_run, step_held] = held("step");
    const auto [sweep_run, sweep_held] = held("sweep");
    REQUIRE(sweep_run > 1.2 * step_run);
    const double limit = std::max(step_held, sweep_held) + 0.5 * (step_run + sweep_run);
    const std::string env = "LBL_MEMORY_LIMIT=" + std::to_string(static_cast<long long>(limit)) + " ";
    const Result fallback = run_tool("--size 96 --width 8 --height 8 --max-steps 4" + png, env);
    INFO(fallback.out << fallback.err);
    CHECK_THAT(fallback.out, Catch::Matchers::Contains("  steps ") &&
                                 Catch::Matchers::Contains("(--solver auto: time stepping, as the sweeps' memory does "
                                                           "not fit"));
    const Result forced = run_tool("--size 96 --width 8 --height 8 --solver sweep" + png, env);
    CHECK(forced.status != 0);
    CHECK_THAT(forced.err, Catch::Matchers::Contains("needs"));
}

TEST_CASE("lbl-cloud --history writes the residual by iteration, and refuses another extension", "[tool][outputs]") {
    const fs::path d = work_dir();
    for (const std::string solver : {"step", "sweep"}) {
        const fs::path csv = d / ("history-" + solver + ".csv");
        const Result r = run_tool("--size 12 --width 8 --height 8 --solver " + solver + " --output " +
                                  (d / ("history-" + solver + ".png")).string() + " --history " + csv.string());
        INFO(solver << ": " << r.err);
        REQUIRE(r.status == 0);
        std::istringstream lines(read_all(csv));
        std::string line;
        REQUIRE(std::getline(lines, line));
        CHECK(line == "iteration,residual,seconds");
        long long last = 0;
        double residual = 1.0, seconds = 0.0;
        int rows = 0;
        while (std::getline(lines, line)) {
            long long iteration = 0;
            double res = 0.0, sec = 0.0;
            REQUIRE(std::sscanf(line.c_str(), "%lld,%lf,%lf", &iteration, &res, &sec) == 3);
            CHECK(iteration > last);
            CHECK(sec >= seconds);
            last = iteration;
            residual = res;
            seconds = sec;
            ++rows;
        }
        CHECK(rows >= 2);
        CHECK(residual <= 1e-5);  // the default tolerance, reached
        // The last row is the iteration the summary reports.
        CHECK_THAT(r.out, Catch::Matchers::Contains(" " + std::to_string(last) + " to steady state"));
    }
    const fs::path wrong = d / "history.txt";
    const Result r =
        run_tool("--size 12 --width 8 --height 8 --output " + (d / "history.png").string() + " --history " +
                 wrong.string());
    CHECK(r.status == 2);
    CHECK_THAT(r.err, Catch::Matchers::Contains("--history") && Catch::Matchers::Contains(".csv"));
    CHECK_FALSE(fs::exists(wrong));
}

TEST_CASE("lbl-cloud reads a volume whose extension is in capitals", "[tool]") {
    const fs::path d = work_dir();
    const fs::path vol = d / "CAPITALS.VOL", png = d / "capitals.png";
    write_vol(vol, 6, 1.0f);
    const Result r = run_tool("--input " + vol.string() + " --size 8 --width 8 --height 8 --output " + png.string());
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(fs::exists(png));
}

TEST_CASE("lbl-cloud turns a y-up volume to z-up on request", "[tool]") {
    const fs::path d = work_dir();
    const fs::path vol = d / "tall.vol", png = d / "tall.png";
    write_vol(vol, 8, 0.5f, 12, 4);  // 8 x 12 x 4, y longest
    const Result z = run_tool("--input " + vol.string() + " --size 12 --width 16 --height 12 --output " + png.string());
    INFO(z.err);
    CHECK_THAT(z.out, Catch::Matchers::Contains("8 x 12 x 4 = 384 sites"));
    const Result y = run_tool("--input " + vol.string() + " --up y --size 12 --width 16 --height 12 --output " +
                              png.string());
    INFO(y.err);
    CHECK_THAT(y.out, Catch::Matchers::Contains("8 x 4 x 12 = 384 sites"));
}

TEST_CASE("lbl-cloud places a y-up volume's voxels where the quarter turn puts them", "[tool]") {
    const fs::path d = work_dir();
    const fs::path vol = d / "marked.vol", vdb = d / "marked.vdb";
    // 8 x 12 x 4, 0.5 everywhere but 1 at the middle site, (0, 0, 2); --size 12 keeps the extents,
    // so the lattice holds the turned volume as it is: (x, y, z) -> (x, nz - 1 - z, y) = (0, 1, 0).
    write_vol(vol, 8, 1.0f, 12, 4);
    const Result r = run_tool("--input " + vol.string() + " --up y --size 12 --output \"\" --vdb " + vdb.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    const auto density = lbl::io::read_vdb(vdb.string(), "density");
    REQUIRE(density.extents.nx == 8);
    REQUIRE(density.extents.ny == 4);
    REQUIRE(density.extents.nz == 12);
    CHECK(density.values[density.extents.site(0, 1, 0)] == 1.0f);
    CHECK(std::count(density.values.begin(), density.values.end(), 1.0f) == 1);
}

TEST_CASE("a failed lbl-cloud run leaves every earlier output as it was, and none of its own", "[tool][outputs]") {
    const fs::path d = work_dir() / "set";
    fs::remove_all(d);
    fs::create_directories(d);
    const fs::path png = d / "a.png", pfm = d / "a.pfm", vdb = d / "a.vdb";
    const std::string outputs = " --output " + png.string() + " --pfm " + pfm.string() + " --vdb " + vdb.string();
    const std::string small = "--size 12 --width 16 --height 12";
    const Result first = run_tool(small + outputs);
    INFO(first.err);
    REQUIRE(first.status == 0);
    const std::string png_bytes = read_all(png), pfm_bytes = read_all(pfm), vdb_bytes = read_all(vdb);
    auto unchanged = [&] {
        CHECK(read_all(png) == png_bytes);
        CHECK(read_all(pfm) == pfm_bytes);
        CHECK(read_all(vdb) == vdb_bytes);
        CHECK(temporaries_in(d).empty());
    };

    // Found late, after the lighting: a file size limit (1 or 2 kB, as the shell counts blocks)
    // that the PNG (under 1 kB) passes and the PFM (2.3 kB) does not; the VDB file, after it, is
    // never reached. (OpenVDB itself takes most of a minute to fail against such a limit.) Another
    // seed: had the files been moved, they would differ.
    const std::string size_limit = "trap '' XFSZ; ulimit -f 2; ";
    const Result late = run_tool("--seed 7 " + small + outputs, size_limit);
    INFO(late.err);
    CHECK(late.status == 1);
    CHECK_THAT(late.err, Catch::Matchers::Contains("a.pfm"));
    unchanged();
    // The same with the PFM the last of the run's files.
    const Result also_late = run_tool("--seed 7 " + small + " --output " + png.string() + " --pfm " + pfm.string(),
                                      size_limit);
    INFO(also_late.err);
    CHECK(also_late.status == 1);
    unchanged();

    // Found early, before the lighting: a folder where the VDB file would go, or a write-protected
    // file (by its mode bits, so also where the tests run as root). Exit 2; the folder made for
    // the new PNG is gone again.
    fs::create_directories(d / "dir.vdb");
    const fs::path fresh = d / "new" / "deeper" / "b.png";
    const Result folder = run_tool("--seed 7 " + small + " --output " + fresh.string() + " --pfm " + pfm.string() +
                                   " --vdb " + (d / "dir.vdb").string());
    CHECK(folder.status == 2);
    CHECK_THAT(folder.err, Catch::Matchers::Contains("dir.vdb: cannot write: it is a directory"));
    CHECK_FALSE(fs::exists(d / "new"));
    unchanged();
    fs::permissions(vdb, fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write,
                    fs::perm_options::remove);
    const Result locked = run_tool("--seed 7 " + small + outputs);
    CHECK(locked.status == 2);
    CHECK_THAT(locked.err, Catch::Matchers::Contains("a.vdb: cannot write: the file is write-protected"));
    fs::permissions(vdb, fs::perms::owner_write, fs::perm_options::add);
    unchanged();

    // And a run that succeeds replaces all three.
    const Result again = run_tool("--seed 7 " + small + outputs);
    CHECK(again.status == 0);
    CHECK(read_all(png) != png_bytes);
    CHECK(read_all(pfm) != pfm_bytes);
    CHECK(temporaries_in(d).empty());
}

TEST_CASE("lbl-cloud writes through a symbolic link, and refuses image names of another format", "[tool][outputs]") {
    const fs::path d = work_dir() / "links";
    fs::remove_all(d);
    fs::create_directories(d / "real");
    const fs::path real = d / "real" / "cloud.png", link = d / "cloud.png";
    std::ofstream(real) << "an earlier file";
    fs::create_symlink(fs::path("real") / "cloud.png", link);
    const Result r = run_tool("--size 12 --width 16 --height 12 --output " + link.string());
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(fs::is_symlink(link));
    CHECK(read_all(real).substr(1, 3) == "PNG");
    CHECK(temporaries_in(d).empty());

    struct Wrong {
        std::string flag, name, message;
    };
    for (const Wrong& w :
         {Wrong{"--output", "x.jpg", "--output " + (d / "x.jpg").string() + ": the file is written as png"},
          Wrong{"--pfm", "x.png", "give a name ending in .pfm"},
          Wrong{"--vdb", "x.vol", "give a name ending in .vdb"}}) {
        const std::string no_png = w.flag == "--output" ? "" : "--output \"\" ";
        const Result bad = run_tool("--size 12 " + no_png + w.flag + " " + (d / w.name).string());
        INFO(bad.err);
        CHECK(bad.status == 2);
        CHECK_THAT(bad.err, Catch::Matchers::Contains(w.message));
        CHECK_FALSE(fs::exists(d / w.name));
    }
    const Result capitals = run_tool("--size 12 --width 8 --height 8 --output " + (d / "X.PNG").string());
    CHECK(capitals.status == 0);
}

TEST_CASE("lbl-cloud looks straight down without an up of its own, and turns with --camera-up", "[tool]") {
    const fs::path d = work_dir();
    const std::string small = "--size 12 --width 16 --height 12 --output \"\" --pfm ";
    const Result top = run_tool(small + (d / "top.pfm").string() + " --camera 6,6,40 --target 6,6,6");
    INFO(top.err);
    CHECK(top.status == 0);
    const Result parallel = run_tool(small + (d / "never-up.pfm").string() +
                                     " --camera 6,6,40 --target 6,6,6 --camera-up 0,0,1");
    CHECK(parallel.status == 2);
    CHECK_THAT(parallel.err, Catch::Matchers::Contains("camera up (0, 0, 1) is zero or parallel to the view"));
    CHECK_FALSE(fs::exists(d / "never-up.pfm"));
    // Up turned over: the same picture, turned half a turn.
    const Result upright = run_tool(small + (d / "upright.pfm").string());
    const Result over = run_tool(small + (d / "over.pfm").string() + " --camera-up 0,0,-1");
    REQUIRE(upright.status == 0);
    REQUIRE(over.status == 0);
    const auto a = lbl::render::read_pfm(d / "upright.pfm"), b = lbl::render::read_pfm(d / "over.pfm");
    double worst = 0, largest = 0;
    for (int row = 0; row < a.height; ++row)
        for (int column = 0; column < a.width; ++column)
            for (int c = 0; c < 3; ++c) {
                const double v = a.at(row, column, c);
                worst = std::max(worst, std::abs(v - b.at(a.height - 1 - row, a.width - 1 - column, c)));
                largest = std::max(largest, std::abs(v - b.at(row, column, c)));
            }
    CHECK(worst < 1e-4);
    CHECK(largest > 1e-2);  // not a picture that looks the same either way
}

TEST_CASE("lbl-cloud refuses a lattice or an image larger than the memory it may use (status 2), writing nothing",
          "[tool][memory]") {
    const fs::path d = work_dir();
    const fs::path png = d / "too-large.png";
    // LBL_MEMORY_LIMIT makes the test the same on any machine: 4 GiB, where 1024^3 needs about 100 GB.
    const Result lattice = run_tool("--size 1024 --output " + png.string(), "LBL_MEMORY_LIMIT=4G ");
    CHECK(lattice.status == 2);
    CHECK_THAT(lattice.err, Catch::Matchers::Contains("lighting a 1024 x 1024 x 1024 lattice (populations") &&
                                Catch::Matchers::Contains("of memory is available") &&
                                Catch::Matchers::Contains("the largest lattice of its proportions that fits is "));
    CHECK_FALSE(fs::exists(png));
    const Result image = run_tool("--size 12 --width 100000 --height 100000 --output " + png.string(),
                                  "LBL_MEMORY_LIMIT=4G ");
    CHECK(image.status == 2);
    CHECK_THAT(image.err, Catch::Matchers::Contains("a 100000 x 100000 image needs 290 GB") &&
                              Catch::Matchers::Contains("the largest image of its proportions that fits is "));
    CHECK_FALSE(fs::exists(png));
    const Result bad = run_tool("--size 12 --output " + png.string(), "LBL_MEMORY_LIMIT=lots ");
    CHECK(bad.status == 2);
    CHECK_THAT(bad.err, Catch::Matchers::Contains("LBL_MEMORY_LIMIT=lots: expected a positive number of bytes"));
}

namespace {
/// The summary's peak resident and estimated bytes ("memory  1.2 GB peak resident<between>, 1.3 GB estimated").
std::pair<double, double> peak_and_estimate(const std::string& out, const std::string& between) {
    const std::regex line("memory +([0-9.]+) (kB|MB|GB) peak resident" + between + ", ([0-9.]+) (kB|MB|GB) estimated");
    std::smatch m;
    if (!std::regex_search(out, m, line)) return {0.0, 0.0};
    auto bytes = [](const std::string& number, const std::string& unit) {
        return std::stod(number) * (unit == "kB" ? 1e3 : unit == "MB" ? 1e6 : 1e9);
    };
    return {bytes(m[1], m[2]), bytes(m[3], m[4])};
}
}  // namespace

TEST_CASE("lbl-cloud's memory estimate, made before the run, is what the run holds at its peak", "[tool][memory]") {
    const fs::path d = work_dir();
    // Anisotropic (the droplet phase) and isotropic: with and without the light by direction; time
    // stepping's lattice and the sweeps' two buffers.
    for (const std::string phase : {" --solver step", " --phase hg --g 0 --solver step", "", " --phase hg --g 0"}) {
        // Under a sanitizer only the line is checked: a small lattice will do.
        const std::string size = sanitized ? "24" : "112";
        const Result r = run_tool("--size " + size + " --width 64 --height 48 --output " + (d / "memory.png").string() +
                                  phase);
        REQUIRE(r.status == 0);
        const auto [peak, estimate] = peak_and_estimate(r.out, "");
        INFO(r.out);
        // With what the program held at the check (its libraries: tens of MB); where the estimate
        // errs it errs high. Under AddressSanitizer the resident memory also holds its shadow and
        // the freed blocks it keeps in quarantine, which no estimate of lbl's can know.
        CHECK(estimate > 0.0);
        if (!sanitized) {
            CHECK(estimate > 0.95 * peak);
            CHECK(estimate < 1.2 * peak);
        }
    }
}

namespace {

/// The address space lbl-cloud estimates for the run under `ulimit -v` (its summary's "N kB
/// estimated"), in kB; 0 where the line is missing.
long long address_space_estimate(const std::string& out) {
    const std::regex line("under the address-space limit of [0-9]+ kB \\(ulimit -v\\): ([0-9]+) kB estimated");
    std::smatch m;
    return std::regex_search(out, m, line) ? std::stoll(m[1]) : 0;
}

/// Under an address-space limit 1% above lbl-cloud's estimate the run succeeds; 1% below it is
/// refused (exit 2) before the work. `run` runs lbl-cloud's args under a shell prefix.
template <class Run>
void check_address_space_limit(const std::string& args, Run&& run) {
    const Result generous = run(args, "ulimit -v 8000000; ");
    INFO(args << "\n" << generous.out << generous.err);
    REQUIRE(generous.status == 0);
    const long long estimate = address_space_estimate(generous.out);
    REQUIRE(estimate > 0);
    const Result above = run(args, "ulimit -v " + std::to_string(estimate * 101 / 100) + "; ");
    INFO("1% above " << estimate << " kB: " << above.out << above.err);
    CHECK(above.status == 0);
    const Result below = run(args, "ulimit -v " + std::to_string(estimate * 99 / 100) + "; ");
    INFO("1% below: " << below.out << below.err);
    CHECK(below.status == 2);
    CHECK_THAT(below.err, Catch::Matchers::Contains("memory is available"));
}

}  // namespace

TEST_CASE("lbl-cloud names the system's reason where a file cannot be written whole", "[tool][validation]") {
    const fs::path d = work_dir() / "file-size";
    fs::remove_all(d);
    fs::create_directories(d);
    // Past `ulimit -f` (SIGXFSZ ignored) a write fails with EFBIG, as one fails on a full disk with ENOSPC.
    const std::string limit = "trap '' XFSZ; ulimit -f 64; ";
    const Result pfm = run_tool("--size 16 --width 256 --height 192 --output '' --pfm " + (d / "big.pfm").string(),
                                limit);
    INFO(pfm.out << pfm.err);
    CHECK(pfm.status == 1);
    CHECK_THAT(pfm.err, Catch::Matchers::Contains("big.pfm: cannot write the file (File too large)"));
    const Result vdb = run_tool("--size 32 --output '' --vdb " + (d / "big.vdb").string(), limit);
    INFO(vdb.out << vdb.err);
    CHECK(vdb.status == 1);
    CHECK_THAT(vdb.err, Catch::Matchers::Contains("big.vdb: cannot write the VDB file (File too large)"));
    CHECK(temporaries_in(d).empty());
    CHECK(!fs::exists(d / "big.pfm"));
    CHECK(!fs::exists(d / "big.vdb"));
}

// Under AddressSanitizer the address space holds its shadow (terabytes reserved): no limit applies.
// (An image of 1200 x 900 holds the renderer's 31 MB beside the lattice's; docs/reliability.md
// gives the runs at 128^3 and 2600 x 2600, a minute each here.)
TEST_CASE("lbl-cloud under an address-space limit: 1% above its estimate runs, 1% below is refused", "[tool][memory]") {
    if (sanitized) return;
    const fs::path d = work_dir();
    for (const std::string& args : std::vector<std::string>{
             "--size 64 --solver step", "--size 64 --solver sweep", "--size 24 --width 1200 --height 900 --solver step",
             "--size 100 --solver step --vdb " + (d / "limited.vdb").string()})
        check_address_space_limit(args + " --output " + (d / "limited.png").string(),
                                  [](const std::string& a, const std::string& prefix) { return run_tool(a, prefix); });
}

#ifdef LBL_MPIEXEC
namespace {

/// As the mpi.ranks_* tests: root allowed, no single-copy transport, and no LeakSanitizer reports
/// of Open MPI's own allocations (sanitized builds).
const std::string mpi_environment =
    "OMP_NUM_THREADS=1 OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
    "OMPI_MCA_btl_vader_single_copy_mechanism=none ASAN_OPTIONS=detect_leaks=0 ";

/// Runs lbl-cloud on `ranks` MPI ranks of one thread each, after `shell_prefix`.
Result run_over_ranks(int ranks, const std::string& args, const std::string& shell_prefix = "") {
    return run_tool(args,
                    shell_prefix + mpi_environment + LBL_MPIEXEC " -np " + std::to_string(ranks) + " --oversubscribe ");
}

/// Runs one lbl-cloud rank with `first`'s flags and one with `second`'s (mpirun's MPMD form,
/// `a : b`), each in its folder (-wdir); and how long they took.
std::pair<Result, double> run_two_ranks(const std::string& first, const std::string& second,
                                        const fs::path& first_folder, const fs::path& second_folder) {
    const auto start = std::chrono::steady_clock::now();
    const Result r = run_tool(
        first + " : -np 1 -wdir " + second_folder.string() + " " + LBL_CLOUD_TOOL + " --progress off " + second,
        mpi_environment + LBL_MPIEXEC " --oversubscribe -np 1 -wdir " + first_folder.string() + " ");
    return {r, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()};
}

/// A grid's values by their index coordinates (voxel size 1: a grid's box starts at its first index).
double value_at(const lbl::io::GridVolume& g, long long x, long long y, long long z) {
    const long long i = x - std::lround(g.bounds[0]), j = y - std::lround(g.bounds[1]),
                    k = z - std::lround(g.bounds[2]);
    if (i < 0 || j < 0 || k < 0 || i >= g.extents.nx || j >= g.extents.ny || k >= g.extents.nz) return 0.0;
    return g.values[g.extents.site(i, j, k)];
}

}  // namespace

TEST_CASE("lbl-cloud over MPI ranks gives one rank's image and light field", "[tool][mpi]") {
    const fs::path d = work_dir() / "ranks";
    fs::remove_all(d);
    fs::create_directories(d);
    // Time stepping on one rank (what the ranks run), the sun between the lattice's directions (marched).
    const std::string scene = "--size 22 --width 40 --height 30 --sun 0.5 0.3 -1 ";
    const Result alone = run_tool(scene + "--solver step --output '' --pfm " + (d / "one.pfm").string() + " --vdb " +
                                  (d / "one.vdb").string());
    REQUIRE(alone.status == 0);
    const auto expected = lbl::render::read_pfm(d / "one.pfm");
    const auto expected_light = lbl::io::read_vdb((d / "one.vdb").string(), "light");
    for (const int ranks : {2, 3}) {
        const std::string n = std::to_string(ranks);
        const Result r = run_over_ranks(ranks, scene + "--output '' --pfm " + (d / (n + ".pfm")).string() + " --vdb " +
                                                   (d / (n + ".vdb")).string());
        INFO(r.out << r.err);
        REQUIRE(r.status == 0);
        CHECK_THAT(r.out, Catch::Matchers::Contains(n + " MPI ranks, blocks 1 x 1 x " + n));
        CHECK_THAT(r.out, Catch::Matchers::Contains("halo"));
        const auto image = lbl::render::read_pfm(d / (n + ".pfm"));
        REQUIRE(image.rgb.size() == expected.rgb.size());
        double worst = 0.0, largest = 0.0;
        for (std::size_t i = 0; i < image.rgb.size(); ++i) {
            worst = std::max(worst, double(std::abs(image.rgb[i] - expected.rgb[i])));
            largest = std::max(largest, double(std::abs(expected.rgb[i])));
        }
        CHECK(worst <= 1e-6 * largest);
        // Each rank wrote its block; together they are one rank's light field.
        long long voxels = 0;
        worst = 0.0;
        for (int rank = 0; rank < ranks; ++rank) {
            const auto part = lbl::io::read_vdb((d / (n + ".rank" + std::to_string(rank) + ".vdb")).string(), "light");
            for (long long z = 0; z < part.extents.nz; ++z)
                for (long long y = 0; y < part.extents.ny; ++y)
                    for (long long x = 0; x < part.extents.nx; ++x) {
                        const long long gx = x + std::lround(part.bounds[0]), gy = y + std::lround(part.bounds[1]),
                                        gz = z + std::lround(part.bounds[2]);
                        worst = std::max(worst, std::abs(double(part.values[part.extents.site(x, y, z)]) -
                                                         value_at(expected_light, gx, gy, gz)));
                        ++voxels;
                    }
        }
        CHECK(voxels == 22LL * 22 * 22);
        CHECK(worst <= 1e-6 * *std::max_element(expected_light.values.begin(), expected_light.values.end()));
    }
}

TEST_CASE("lbl-cloud over MPI ranks reads each rank's part of a file: one rank's density and image", "[tool][mpi]") {
    const fs::path d = work_dir() / "ranks-files";
    fs::remove_all(d);
    fs::create_directories(d);
    // A volume smaller than the lattice (enlarged), with values above 1 (normalised by the whole's largest).
    const fs::path ramp = d / "ramp.vol";
    {
        std::ofstream out(ramp, std::ios::binary);
        out.write("VOL\x03", 4);
        auto i32 = [&](std::int32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
        auto f32 = [&](float v) { out.write(reinterpret_cast<const char*>(&v), 4); };
        for (std::int32_t v : {1, 9, 7, 8, 1}) i32(v);
        for (float b : {0.f, 0.f, 0.f, 1.f, 1.f, 1.f}) f32(b);
        for (int z = 0; z < 8; ++z)
            for (int y = 0; y < 7; ++y)
                for (int x = 0; x < 9; ++x) f32(x > 1 && x < 7 && y > 0 && z > 1 ? 0.3f * float(x + y + z) : 0.0f);
    }
    std::vector<std::string> inputs{"--input " + ramp.string() + " --normalize --size 20"};
    // Real volumes: a .vol shrunk, a .vdb turned y-up and shrunk.
    for (const auto& [file, flags] :
         {std::pair{"volume.vol", " --normalize --size 18"}, std::pair{"smoke.vdb", " --up y --size 22"}}) {
        const std::string path = std::string(LBL_SHARED_DATA) + "/" + file;
        if (fs::exists(path)) inputs.push_back("--input " + path + flags);
        else if (lbl::test::sample_required(path))
            FAIL("sample volume not found at " << path << " (LBL_TESTS_REQUIRE=all)");
    }
    for (std::size_t c = 0; c < inputs.size(); ++c) {
        const std::string scene = inputs[c] + " --width 32 --height 24 --output '' ";
        const std::string one = (d / ("one" + std::to_string(c))).string();
        const Result alone = run_tool(scene + "--solver step --pfm " + one + ".pfm --vdb " + one + ".vdb");
        INFO(inputs[c] << "\n" << alone.out << alone.err);
        REQUIRE(alone.status == 0);
        const auto expected = lbl::render::read_pfm(one + ".pfm");
        const auto density = lbl::io::read_vdb(one + ".vdb", "density");
        for (const int ranks : {2, 3}) {
            const std::string n = (d / (std::to_string(c) + "-" + std::to_string(ranks))).string();
            const Result r = run_over_ranks(ranks, scene + "--pfm " + n + ".pfm --vdb " + n + ".vdb");
            INFO(ranks << " ranks: " << r.out << r.err);
            REQUIRE(r.status == 0);
            const auto image = lbl::render::read_pfm(n + ".pfm");
            REQUIRE(image.rgb.size() == expected.rgb.size());
            double worst = 0.0, largest = 0.0;
            for (std::size_t i = 0; i < image.rgb.size(); ++i) {
                worst = std::max(worst, double(std::abs(image.rgb[i] - expected.rgb[i])));
                largest = std::max(largest, double(std::abs(expected.rgb[i])));
            }
            CHECK(largest > 0.0);
            CHECK(worst <= 1e-6 * largest);
            // Each rank's block of the density is one rank's, bit for bit.
            long long differing = 0, dense = 0;
            for (int rank = 0; rank < ranks; ++rank) {
                // A block without density writes an empty grid, which reads as an error.
                lbl::io::GridVolume part;
                try {
                    part = lbl::io::read_vdb(n + ".rank" + std::to_string(rank) + ".vdb", "density");
                } catch (const std::runtime_error& e) {
                    CHECK_THAT(e.what(), Catch::Matchers::Contains("has no active voxels"));
                    continue;
                }
                for (long long z = 0; z < part.extents.nz; ++z)
                    for (long long y = 0; y < part.extents.ny; ++y)
                        for (long long x = 0; x < part.extents.nx; ++x) {
                            const float v = part.values[part.extents.site(x, y, z)];
                            differing += v != float(value_at(density, x + std::lround(part.bounds[0]),
                                                             y + std::lround(part.bounds[1]),
                                                             z + std::lround(part.bounds[2])));
                            dense += v > 0.0f;
                        }
            }
            CHECK(differing == 0);
            CHECK(dense > 0);
        }
    }
}

TEST_CASE("lbl-cloud over MPI ranks: the memory estimate a rank makes is what it holds at its peak",
          "[tool][mpi][memory]") {
    const fs::path d = work_dir();
    // With and without the light by direction (the droplet phase, isotropic): the image's phase
    // and the lighting's are each the peak of one of them.
    for (const std::string phase : {"", " --phase hg --g 0"}) {
        const std::string size = sanitized ? "24" : "128";
        const Result r = run_over_ranks(
            2, "--size " + size + " --width 64 --height 48 --output " + (d / "ranks-memory.png").string() + phase);
        INFO(r.out << r.err);
        REQUIRE(r.status == 0);
        const auto [peak, estimate] = peak_and_estimate(r.out, " on the largest rank");
        CHECK(estimate > 0.0);
        // Measured at 128^3: 0.95 and 0.90 of the peak; what it misses is about 25 MB a rank that
        // Open MPI's shared-memory transport touches after the check.
        if (!sanitized) {
            CHECK(estimate > 0.85 * peak);
            CHECK(estimate < 1.2 * peak);
        }
    }
}

TEST_CASE("lbl-cloud over MPI ranks: bad input ends every rank with the message", "[tool][mpi][validation]") {
    const fs::path d = work_dir() / "ranks-bad";
    fs::remove_all(d);
    fs::create_directories(d);
    // A file that is there but no volume: the rank reading it fails, and every rank ends with its message.
    std::ofstream(d / "broken.vol", std::ios::binary) << "VOL\x03 not a volume";
    const Result broken = run_over_ranks(
        3, "--input " + (d / "broken.vol").string() + " --output " + (d / "never.png").string());
    CHECK(broken.status == 2);
    CHECK_THAT(broken.err, Catch::Matchers::Contains("rank 0: "));
    CHECK_THAT(broken.err, Catch::Matchers::Contains("broken.vol"));
    const Result sweeps = run_over_ranks(2, "--size 12 --solver sweep --output " + (d / "never.png").string());
    CHECK(sweeps.status == 2);
    CHECK_THAT(sweeps.err, Catch::Matchers::Contains("--solver sweep runs on one rank"));
    CHECK(!fs::exists(d / "never.png"));
}

TEST_CASE("lbl-cloud over MPI ranks: ranks started with other flags end, every one, within seconds",
          "[tool][mpi][validation]") {
    const fs::path d = work_dir() / "ranks-flags";
    fs::remove_all(d);
    fs::create_directories(d / "a");
    fs::create_directories(d / "b");
    const std::string out = " --width 32 --height 24 --output " + (d / "never.png").string();
    // Another size on one rank; --vdb on one rank only (the file was silently not written).
    for (const auto& [first, second, why] :
         {std::tuple<std::string, std::string, std::string>{"--size 12" + out, "--size 14" + out,
                                                            "is '14' where rank 0's is '12'"},
          {"--size 12" + out + " --vdb " + (d / "light.vdb").string(), "--size 12" + out,
           "is nothing where rank 0's is '--vdb'"}}) {
        const auto [r, seconds] = run_two_ranks(first, second, d, d);
        INFO(r.out << r.err);
        CHECK(r.status == 2);
        CHECK_THAT(r.err, Catch::Matchers::Contains("rank 1: started with other flags than rank 0 (its argument "));
        CHECK_THAT(r.err, Catch::Matchers::Contains(why));
        CHECK(seconds < 10.0);
    }
    // The same flags, but a scene file that differs where each rank runs, or is missing there.
    std::ofstream(d / "a" / "scene.toml") << "size = 12\nwidth = 32\nheight = 24\n";
    std::ofstream(d / "b" / "scene.toml") << "size = 14\nwidth = 32\nheight = 24\n";
    const std::string flags = "--scene scene.toml --output " + (d / "never.png").string();
    const auto [other, other_seconds] = run_two_ranks(flags, flags, d / "a", d / "b");
    INFO(other.out << other.err);
    CHECK(other.status == 2);
    CHECK_THAT(other.err, Catch::Matchers::Contains("rank 1: reads other settings than rank 0 from the same flags"));
    CHECK_THAT(other.err, Catch::Matchers::Contains("'size=14' where rank 0's is 'size=12'"));
    CHECK(other_seconds < 10.0);
    const auto [missing, missing_seconds] = run_two_ranks(flags, flags, d / "a", d);
    INFO(missing.out << missing.err);
    CHECK(missing.status == 2);
    CHECK_THAT(missing.err, Catch::Matchers::Contains("rank 1: scene.toml was not readable"));
    CHECK(missing_seconds < 10.0);
    CHECK(!fs::exists(d / "never.png"));
    CHECK(!fs::exists(d / "light.rank0.vdb"));
}

TEST_CASE("lbl-cloud over MPI ranks: an image too large for the ranks is refused on every rank at once",
          "[tool][mpi][memory]") {
    const fs::path d = work_dir() / "ranks-image";
    fs::remove_all(d);
    fs::create_directories(d);
    for (const auto& [size, why] :
         {std::pair<std::string, std::string>{"--width 2147483647 --height 1", "a 2147483647 x 1 image needs"},
          {"--width 100000 --height 100000", "an image has at most 2147483647"}}) {
        const auto start = std::chrono::steady_clock::now();
        const Result r = run_over_ranks(2, "--size 12 " + size + " --output " + (d / "never.png").string());
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        INFO(r.out << r.err);
        CHECK(r.status == 2);
        CHECK_THAT(r.err, Catch::Matchers::Contains(why));
        CHECK(seconds < 10.0);
    }
    CHECK(!fs::exists(d / "never.png"));
}

TEST_CASE("lbl-cloud over MPI ranks under an address-space limit: 1% above its estimate runs, 1% below is refused",
          "[tool][mpi][memory]") {
    if (sanitized) return;
    const fs::path d = work_dir() / "ranks-limit";
    fs::create_directories(d);
    for (const std::string args : {"--size 64", "--size 24 --width 1200 --height 900"})
        check_address_space_limit(
            args + " --output " + (d / "limited.png").string(),
            [](const std::string& a, const std::string& prefix) { return run_over_ranks(2, a, prefix); });
}
#endif
