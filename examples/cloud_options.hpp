#pragma once
// lbl-cloud's flags (cloud_options.cpp) and what the tool's main (lbl_cloud.cpp) calls, for the
// tool and for tests that parse as it does: standard types alone, so that the files that parse the
// flags do not parse the library (cloud_parts.hpp has the rest).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace lbl::cloud {

struct VolumeOptions {
    std::string input, grid, up = "z";
    bool normalize = false;
    long long size = 128;
    std::uint64_t seed = 1;
};

struct ImageOptions {
    std::optional<std::array<double, 3>> camera, target, camera_up;  ///< camera_up unset: default_up
    double fov = 35.0, exposure = 0.5, march_step = 0.5;
    int width = 640, height = 480;
    std::string light = "single+multiple";
    std::string output = "out/cloud.png", pfm;
};

/// Every flag of lbl-cloud (lbl_cloud.cpp parses them; a scene file holds the same).
struct Options {
    using Vec = std::vector<double>;

    lbl::cloud::VolumeOptions volume;
    double voxel_size = 1.0;
    // Medium and light
    // Unset: the model's defaults (cloud_run.cpp): a water cloud for the physical model, the
    // paper's medium for the seed's.
    std::optional<double> sigma_s, sigma_a;
    double g = 0.0;
    std::string model = "physical", lattice = "d3q19";
    std::optional<std::string> phase, truncation;  ///< truncation: delta-m unless given
    std::optional<double> droplet_diameter;        ///< 20 um unless given
    Vec sun{1.0, 0.0, -1.0};
    double sun_intensity = 10.0, sky = 0.15;
    // Solver
    double tolerance = 1e-5;
    long long max_steps = 20000;
    std::string solver = "auto";
    int max_sweeps = 1000;
    std::string coarse_cells = "auto";
    std::string backend = "cpu", gl_platform = "osmesa", progress = "auto", storage = "float";
    int threads = 0;
    // Camera and image
    std::optional<Vec> camera, target, camera_up;
    lbl::cloud::ImageOptions image;
    // Output
    std::string vdb;
    std::string history;
};

/// Every flag of lbl-cloud, and --scene, a TOML file of the same settings (unknown or empty
/// settings refused), bound to `o`.
void add_options(CLI::App& app, Options& o);

/// What this binary was built with: the CPU kernels' instruction sets and the optional parts
/// (GL, OpenVDB, MPI), each missing one with the packages that bring it (cloud_run.cpp).
std::string build_description();

/// Lights the scene the options describe, writes the files and the summary; the exit status.
int run(Options o);

/// The same over the ranks of MPI_COMM_WORLD (cloud_mpi.cpp, built with MPI): each rank lights
/// its block of the lattice, rank 0 writes the image and the summary.
int run_over_ranks(Options o);

}  // namespace lbl::cloud
