// The sweep solver's light fields against time stepping's converged to 1e-8, on
// the default cloud, the forward-scattering high-albedo cloud and smoke.vdb,
// D3Q19 and D3Q27: a measurement of minutes, run by hand (docs/solvers.md):
//   lbl-vdb-tests "[sweep-study]"
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include <lbl/io/openvdb.hpp>
#include <lbl/io/resample.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/problems/slab.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>

using namespace lbl;

TEST_CASE("sweeps: the light fields of the scenes measured equal time stepping's", "[.sweep-study]") {
    const auto table = kernels::lbl_kernels();
    struct Case {
        std::string name;
        scene::Scene scene;
    };
    std::vector<Case> cases;
    io::GridVolume smoke = io::read_vdb(std::string(LBL_SHARED_DATA) + "/smoke.vdb");
    smoke.values = io::prepare_density(std::move(smoke.values), smoke.extents, true, "smoke.vdb");
    const Extents smoke_extents = io::lattice_extents_for(smoke.extents, 64);
    for (const auto lattice : {scene::LatticeKind::d3q19, scene::LatticeKind::d3q27}) {
        const std::string l = lattice == scene::LatticeKind::d3q19 ? "D3Q19" : "D3Q27";
        scene::Scene cloud;  // lbl-cloud's defaults at --size 64
        cloud.extents = {64, 64, 64};
        cloud.lattice = lattice;
        cloud.medium = scene::Medium{0.999, 0.001, 0.0, scene::Model::physical};
        cloud.medium.phase = phase::PhaseKind::cloud;
        cloud.density = scene::generate_cloud(scene::cumulus(cloud.extents, 1));
        cloud.sun = scene::Sun{{1.0, 0.0, -1.0}, 10.0};
        cloud.sky = 0.15;
        cases.push_back({"default cloud 64^3, " + l, cloud});
        cloud.medium.phase = phase::PhaseKind::henyey_greenstein;
        cloud.medium.g = 0.85;
        cases.push_back({"forward cloud (g 0.85, albedo 0.999) 64^3, " + l, cloud});
        scene::Scene s = cloud;
        s.extents = smoke_extents;
        s.density = DensityField<float>(smoke_extents, io::resample(smoke, smoke_extents));
        cases.push_back({"smoke.vdb, g 0.85, " + l, s});
    }
    for (const auto& c : cases) {
        scene::LightingSettings step;
        step.steady.tolerance = 1e-8;
        step.steady.max_steps = 400000;
        step.steady.progress = 0;
        scene::LightingSettings sweep;
        sweep.solver = scene::Solver::sweep;
        sweep.sweep.tolerance = 1e-6;
        sweep.sweep.progress = 0;
        const auto a = scene::light_scene(c.scene, step, table);
        const auto b = scene::light_scene(c.scene, sweep, table);
        double diff = 0, total = 0;
        for (std::size_t i = 0; i < a.total.size(); ++i) {
            diff += std::abs(double(b.total[i]) - double(a.total[i]));
            total += std::abs(double(a.total[i]));
        }
        WARN(c.name << ": relative L1 " << diff / total << "; stepping " << a.report.steps << " steps "
                    << a.report.seconds << " s, sweeps " << b.report.sweeps << " in " << b.report.seconds << " s");
        CHECK(a.report.converged);
        CHECK(b.report.converged);
        CHECK(diff / total <= 1e-5);
    }
}

TEST_CASE("sweeps: a slab of tau 200 at albedo 0.99999, sweeps against steps", "[.sweep-study]") {
    const scene::SlabProblem p{200.0, 0.99999, 0.0};
    const long long cells = 3200;
    const auto c = scene::slab_coefficients(p, cells);
    const collision::Physical<phase::Isotropic, D3Q27> collision(c);
    scene::SweepSettings sweeps;
    sweeps.tolerance = 1e-11;
    sweeps.progress = 0;
    const auto fast = scene::slab_by_sweeps(collision, cells, sweeps);
    auto steps = scene::slab_settings();
    steps.max_steps = 100000;
    const auto slow = scene::slab_steady_state(collision, cells, steps);
    const double more = std::log(steps.tolerance / slow.report.residual) / std::log(slow.report.rate);
    WARN("sweeps: " << fast.report.sweeps << " in " << fast.report.seconds << " s, R " << fast.reflectance << " T "
                    << fast.transmittance << "; steps: " << slow.report.steps << " in " << slow.report.seconds
                    << " s, residual " << slow.report.residual << ", rate " << slow.report.rate << " (about " << more
                    << " steps more to 1e-10), R " << slow.reflectance << " T " << slow.transmittance);
    CHECK(fast.report.converged);
    CHECK(!slow.report.converged);
}
