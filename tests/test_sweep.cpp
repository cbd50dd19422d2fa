// The sweep solver (scene/sweep_solver.hpp, backend/cpu/sweep.hpp): the same
// fixed point as time stepping for every collision and lattice that scenes use,
// the uncollided light in one sweep, the coarse balance's acceleration, and
// clear ends to runs that cannot reach their tolerance.
#include <catch2/catch.hpp>

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/problems/slab.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>

using namespace lbl;

namespace {

double relative_l1(std::span<const float> a, std::span<const float> b) {
    REQUIRE(a.size() == b.size());
    if (a.empty()) return 0.0;  // neither has it (the light by direction of an isotropic phase)
    double diff = 0, total = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        diff += std::abs(double(a[i]) - double(b[i]));
        total += std::abs(double(b[i]));
    }
    return diff / total;
}

scene::Scene small_cloud(scene::Medium medium, scene::LatticeKind lattice, std::array<double, 3> sun) {
    scene::Scene sc;
    sc.extents = {20, 18, 16};
    sc.medium = medium;
    sc.lattice = lattice;
    sc.density = scene::generate_cloud(scene::cumulus(sc.extents, 3));
    sc.sun.direction = sun;
    sc.sun.intensity = 1.0;
    sc.sky = 0.05;
    return sc;
}

scene::LightingSettings stepping() {
    scene::LightingSettings s;
    s.steady.tolerance = 1e-9;
    s.steady.max_steps = 400000;
    s.steady.progress = 0;
    return s;
}

scene::LightingSettings sweeping(int block = 4) {
    scene::LightingSettings s;
    s.solver = scene::Solver::sweep;
    s.sweep.tolerance = 1e-6;
    s.sweep.block = block;
    s.sweep.progress = 0;
    return s;
}

}  // namespace

TEST_CASE("sweeps: the fixed point of time stepping, for every model and lattice", "[sweep]") {
    struct Case {
        std::string name;
        scene::Medium medium;
        scene::LatticeKind lattice;
    };
    using scene::LatticeKind;
    using scene::Model;
    const std::vector<Case> cases = {
        {"seed isotropic, absorbing", {0.6, 0.1, 0.0, Model::seed}, LatticeKind::d3q19},
        {"seed Henyey-Greenstein, conservative", {0.7, 0.0, 0.5, Model::seed}, LatticeKind::d3q19},
        {"physical isotropic", {0.9, 0.01, 0.0, Model::physical}, LatticeKind::d3q19},
        {"physical forward, albedo 0.999", {0.999, 0.001, 0.85, Model::physical}, LatticeKind::d3q19},
        {"physical forward, D3Q27", {0.999, 0.001, 0.85, Model::physical}, LatticeKind::d3q27},
    };
    const auto table = kernels::lbl_kernels();
    for (const auto& c : cases)
        for (const auto sun : {std::array<double, 3>{0, 0, -1}, std::array<double, 3>{0.3, -0.2, -1}}) {
            const auto sc = small_cloud(c.medium, c.lattice, sun);
            const auto step = scene::light_scene(sc, stepping(), table);
            const auto sweep = scene::light_scene(sc, sweeping(), table);
            INFO(c.name << ", sun (" << sun[0] << ", " << sun[1] << ", " << sun[2] << "): " << step.report.steps
                        << " steps, " << sweep.report.sweeps << " sweeps, residual " << sweep.report.residual
                        << "; " << sweep.report.stopped_because);
            REQUIRE(step.report.converged);
            REQUIRE(sweep.report.converged);
            CHECK(relative_l1(sweep.total, step.total) < 1e-5);
            CHECK(relative_l1(sweep.uncollided, step.uncollided) < 1e-5);
            CHECK(relative_l1(sweep.directional, step.directional) < 1e-5);
            // The uncollided light by direction, of the sun's directions only: along -z all of it.
            CHECK(sweep.uncollided_directions == step.uncollided_directions);
            CHECK(relative_l1(sweep.uncollided_directional, step.uncollided_directional) < 1e-5);
            if (sweep.uncollided_directions.size() == 1)
                CHECK(relative_l1(sweep.uncollided_directional, sweep.uncollided) < 1e-6);
            CHECK(sweep.report.sweeps < step.report.steps / 4);
        }
}

TEST_CASE("sweeps: the coarse balance converges a thick conservative box in few sweeps", "[sweep]") {
    scene::Scene sc;
    sc.extents = {24, 24, 24};
    sc.medium = scene::Medium{0.99999, 0.00001, 0.0, scene::Model::physical};
    sc.sun.direction = {0, 0, -1};
    sc.sun.intensity = 1.0;
    const auto table = kernels::lbl_kernels();
    auto plain = sweeping(0);
    plain.sweep.tolerance = 1e-6;
    plain.sweep.max_iterations = 60;
    auto accelerated = plain;
    accelerated.sweep.block = 4;
    const auto slow = scene::light_scene(sc, plain, table);
    const auto fast = scene::light_scene(sc, accelerated, table);
    INFO("plain: " << slow.report.sweeps << " sweeps, residual " << slow.report.residual << "; balanced: "
                   << fast.report.sweeps << " sweeps, residual " << fast.report.residual);
    CHECK(!slow.report.converged);  // 24 mean free paths across: hundreds of scattering orders
    CHECK(!slow.report.stopped_because.empty());
    CHECK(fast.report.converged);
    CHECK(fast.report.sweeps <= 40);  // measured: 35
}

TEST_CASE("sweeps: the coarse cells follow the medium, 4 sites where 8 span more than 3 diffusion lengths", "[sweep]") {
    scene::Scene sc;
    sc.extents = {24, 24, 24};
    sc.sun.direction = {0, 0, -1};
    sc.sun.intensity = 1.0;
    const auto table = kernels::lbl_kernels();
    auto s = sweeping(scene::SweepSettings::by_medium);
    s.sweep.max_iterations = 2;
    auto cells = [&](const scene::Medium& medium, const scene::LightingSettings& settings) {
        sc.medium = medium;
        return scene::light_scene(sc, settings, table).report.coarse_cells;
    };
    // Isotropic at density 1: D about 0.5, 8 sites 5.3 diffusion lengths.
    const scene::Medium thick{0.99999, 0.00001, 0.0, scene::Model::physical};
    CHECK(cells(thick, s) == 4);
    // Ten times thinner: 8 sites are half a diffusion length.
    CHECK(cells({0.1, 0.00001, 0.0, scene::Model::physical}, s) == 8);
    // Forward scattering at the same density (delta-M leaves g 0.6 on the lattice): 8.
    CHECK(cells({0.99999, 0.00001, 0.85, scene::Model::physical}, s) == 8);
    // A size given is kept; 0 is plain source iteration.
    CHECK(cells(thick, sweeping(6)) == 6);
    CHECK(cells(thick, sweeping(0)) == 0);
    // The thick box converges with the cells chosen, as with those named above.
    s.sweep.max_iterations = 60;
    sc.medium = thick;
    const auto light = scene::light_scene(sc, s, table);
    CHECK(light.report.converged);
    CHECK(light.report.sweeps <= 40);
}

TEST_CASE("sweeps: a tolerance below float's round-off ends unconverged, with the residual reached", "[sweep]") {
    const auto sc = small_cloud({0.9, 0.01, 0.0, scene::Model::physical}, scene::LatticeKind::d3q19, {0, 0, -1});
    auto s = sweeping();
    s.sweep.tolerance = 1e-14;
    s.sweep.stall_iterations = 8;
    const auto light = scene::light_scene(sc, s, kernels::lbl_kernels());
    CHECK(!light.report.converged);
    CHECK_THAT(light.report.stopped_because, Catch::Matchers::Contains("stopped falling"));
    CHECK(std::isfinite(light.report.residual));
    CHECK(light.report.residual < 1e-5);
}

TEST_CASE("sweeps: settings they cannot run are refused with the reason", "[sweep]") {
    const auto sc = small_cloud({0.9, 0.01, 0.0, scene::Model::physical}, scene::LatticeKind::d3q19, {0, 0, -1});
    auto s = sweeping();
    s.storage = scene::Storage::float16;
    CHECK_THROWS_WITH(scene::light_scene(sc, s, kernels::lbl_kernels()), Catch::Matchers::Contains("half storage"));
    s = sweeping();
    s.sweep.block = -2;
    CHECK_THROWS_WITH(scene::light_scene(sc, s, kernels::lbl_kernels()), Catch::Matchers::Contains("block"));
    s = sweeping();
    s.sweep.tolerance = 0;
    CHECK_THROWS_WITH(scene::light_scene(sc, s, kernels::lbl_kernels()), Catch::Matchers::Contains("tolerance"));
}

TEST_CASE("sweeps: a slab's R and T equal time stepping's, and a tau 200 slab converges in few sweeps", "[sweep][slab]") {
    scene::SlabSettings sweeps;
    sweeps.solver = scene::Solver::sweep;
    for (const double g : {0.0, 0.8}) {
        const scene::SlabProblem p{8.0, 0.999, g};
        const auto step = scene::slab_run(p, 128);
        const auto sweep = scene::slab_run(p, 128, sweeps);
        INFO("g " << g << ": R " << sweep.R << " vs " << step.R << ", T " << sweep.T << " vs " << step.T << "; "
                  << sweep.sweeps << " sweeps, " << step.steps << " steps");
        REQUIRE(step.converged);
        REQUIRE(sweep.converged);
        CHECK(std::abs(sweep.R - step.R) < 1e-7);
        CHECK(std::abs(sweep.T - step.T) < 1e-7);
        CHECK(sweep.sweeps < step.steps / 50);
    }
    // 200 mean free paths, albedo 0.99999: time stepping would need millions of steps.
    const auto thick = scene::slab_run({200.0, 0.99999, 0.0}, 3200, sweeps);
    INFO(thick.sweeps << " sweeps: R " << thick.R << ", T " << thick.T);
    CHECK(thick.converged);
    CHECK(thick.sweeps <= 50);
    CHECK(thick.R > 0.95);
    CHECK(thick.T > 1e-3);
}

namespace {

/// Density 1 in a ball of `radius` sites at the centre of a cube of `n` sites, 0 around it.
DensityField<float> ball(long long n, double radius) {
    const Extents e{n, n, n};
    std::vector<float> v(e.sites(), 0.0f);
    const double c = 0.5 * double(n - 1);
    for (long long z = 0; z < n; ++z)
        for (long long y = 0; y < n; ++y)
            for (long long x = 0; x < n; ++x) {
                const double r2 = (x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c);
                if (r2 <= radius * radius) v[e.site(x, y, z)] = 1.0f;
            }
    return DensityField<float>(e, std::move(v));
}

scene::Scene ball_in_space(long long n, double radius, const scene::Medium& medium) {
    scene::Scene sc;
    sc.extents = {n, n, n};
    sc.medium = medium;
    sc.density = ball(n, radius);
    sc.sun.direction = {0.3, -0.2, -1};
    sc.sun.intensity = 1.0;
    sc.sky = 0.05;
    return sc;
}

}  // namespace

TEST_CASE("sweeps: empty space is left out of the balance, all but the shell of cells around the medium", "[sweep]") {
    const auto sc = ball_in_space(40, 6.0, {0.999, 0.001, 0.0, scene::Model::physical});
    const auto table = kernels::lbl_kernels();
    const auto medium = scene::lattice_medium(sc).medium;
    const auto kernel = table.make(scene::choose_kernel(sc, scene::BackendKind::cpu), sc, medium, scene::Device::cpu());
    const auto sweeper = kernel->sweeper(kernel->inflow(sc.sun, sc.sky), nullptr, 4);
    const scene::CoarseGrid& grid = sweeper->grid();
    REQUIRE(grid.cells.nx == 10);
    const auto balanced = balanced_cells(*sweeper);
    // Counted from the density: a cell takes part where it or a neighbour holds a site of medium.
    const auto& density = sc.density->values();
    std::vector<char> holds(grid.size(), 0);
    for (long long z = 0; z < 40; ++z)
        for (long long y = 0; y < 40; ++y)
            for (long long x = 0; x < 40; ++x)
                if (density[sc.extents.site(x, y, z)] > 0.0f)
                    holds[std::size_t(((z / 4) * 10 + y / 4) * 10 + x / 4)] = 1;
    int in = 0, out = 0;
    for (long long z = 0; z < 10; ++z)
        for (long long y = 0; y < 10; ++y)
            for (long long x = 0; x < 10; ++x) {
                bool near = false;
                for (long long dz = -1; dz <= 1; ++dz)
                    for (long long dy = -1; dy <= 1; ++dy)
                        for (long long dx = -1; dx <= 1; ++dx) {
                            const long long bx = x + dx, by = y + dy, bz = z + dz;
                            if (bx >= 0 && by >= 0 && bz >= 0 && bx < 10 && by < 10 && bz < 10)
                                near = near || holds[std::size_t((bz * 10 + by) * 10 + bx)];
                        }
                const std::size_t cell = std::size_t((z * 10 + y) * 10 + x);
                CHECK(bool(balanced[cell]) == near);
                (near ? in : out)++;
            }
    CHECK(in > 0);
    CHECK(out > 0);
    CHECK(!balanced[0]);   // a corner, far from the ball
    CHECK(balanced[555]);  // the centre
    // The lit ball: the fixed point of time stepping still.
    const auto step = scene::light_scene(sc, stepping(), table);
    const auto sweep = scene::light_scene(sc, sweeping(), table);
    INFO(step.report.steps << " steps, " << sweep.report.sweeps << " sweeps");
    REQUIRE(sweep.report.converged);
    CHECK(relative_l1(sweep.total, step.total) < 1e-5);
}

TEST_CASE("sweeps: a thick ball in wide empty space converges in few sweeps", "[sweep]") {
    // Radius 30 in 72^3 at albedo 0.99999: the corrections overshoot at first and are weighted
    // down; kept down while the residual then fell slowly, this took 51 sweeps (lbl-cloud's sun
    // and sky: 673, at 0.98 a sweep). Measured: 34.
    const auto sc = ball_in_space(72, 30.0, {0.99999, 0.00001, 0.0, scene::Model::physical});
    auto s = sweeping(scene::SweepSettings::by_medium);
    s.sweep.tolerance = 1e-5;
    s.sweep.max_iterations = 200;
    const auto light = scene::light_scene(sc, s, kernels::lbl_kernels());
    INFO(light.report.sweeps << " sweeps, residual " << light.report.residual << "; " << light.report.stopped_because);
    CHECK(light.report.coarse_cells == 4);
    CHECK(light.report.converged);
    CHECK(light.report.sweeps <= 45);
}
