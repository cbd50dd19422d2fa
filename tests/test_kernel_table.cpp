// The kernel table: every scene gets a kernel of kernel_list.inc, every listed kernel serves some
// scene, the compiled tables hold them all, and what a table lacks is refused by name.
#include <catch2/catch.hpp>

#include <algorithm>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/kernel.hpp>
#include <lbl/scene/lighting.hpp>

using namespace lbl;

namespace {

bool listed(const scene::KernelKey& k) {
    return std::find(scene::all_kernel_keys.begin(), scene::all_kernel_keys.end(), k) != scene::all_kernel_keys.end();
}

}  // namespace

TEST_CASE("kernel table: every scene's kernel is listed and every listed kernel serves a scene", "[kernel_table]") {
    std::set<std::string> chosen;
    for (const auto backend : {scene::BackendKind::cpu, scene::BackendKind::gl})
        for (const auto model : {scene::Model::seed, scene::Model::physical})
            for (const double g : {0.0, 0.7})
                for (const double sigma_a : {0.0, 0.1})
                    for (const auto lattice : {scene::LatticeKind::d3q19, scene::LatticeKind::d3q27}) {
                        scene::Scene sc;
                        sc.medium = scene::Medium{0.8, sigma_a, g, model};
                        sc.lattice = lattice;
                        if (model == scene::Model::seed && lattice == scene::LatticeKind::d3q27) {
                            CHECK_THROWS_WITH(scene::choose_kernel(sc, backend),
                                              Catch::Matchers::Contains("the seed's model is defined on D3Q19"));
                            continue;
                        }
                        for (const auto key :
                             {scene::choose_kernel(sc, backend), scene::choose_uncollided_kernel(sc, backend)}) {
                            INFO(scene::kernel_id(key));
                            CHECK(listed(key));
                            CHECK(key.backend == backend);
                            CHECK(key.lattice == lattice);
                            chosen.insert(scene::kernel_id(key));
                        }
                    }
    std::set<std::string> all;
    for (const auto& k : scene::all_kernel_keys) all.insert(scene::kernel_id(k));
    CHECK(all.size() == scene::all_kernel_keys.size());  // ids are unique
    CHECK(chosen == all);                                // no kernel is compiled for nothing
}

TEST_CASE("kernel table: the choice follows the scene", "[kernel_table]") {
    scene::Scene sc;
    sc.medium = scene::Medium{0.9, 0.1, 0.0};
    auto key = scene::choose_kernel(sc, scene::BackendKind::cpu);
    CHECK(scene::kernel_id(key) == "cpu-d3q19-seed_isotropic-rest-masked");
    sc.medium.sigma_a = 0.0;
    CHECK(scene::kernel_id(scene::choose_kernel(sc, scene::BackendKind::cpu)) ==
          "cpu-d3q19-seed_isotropic-norest-masked");
    CHECK(scene::kernel_id(scene::choose_uncollided_kernel(sc, scene::BackendKind::gl)) ==
          "gl-d3q19-seed_uncollided-norest-field");
    sc.medium = scene::Medium{0.9, 0.1, 0.85, scene::Model::physical};
    key = scene::choose_kernel(sc, scene::BackendKind::cpu);  // D3Q19 unless the scene asks
    CHECK(scene::kernel_id(key) == "cpu-d3q19-physical_henyey_greenstein-norest-masked");
    sc.lattice = scene::LatticeKind::d3q27;
    CHECK(scene::kernel_id(scene::choose_kernel(sc, scene::BackendKind::cpu)) ==
          "cpu-d3q27-physical_henyey_greenstein-norest-masked");
    CHECK(scene::kernel_id(scene::choose_uncollided_kernel(sc, scene::BackendKind::cpu)) ==
          "cpu-d3q27-physical_isotropic-norest-masked");
    const scene::Medium u = scene::uncollided_medium(sc.medium);
    CHECK(u.sigma_s == 0.0);
    CHECK(u.sigma_a == 0.9 + 0.1);
    sc.lattice = scene::LatticeKind::d3q19;
    CHECK(scene::kernel_id(scene::choose_kernel(sc, scene::BackendKind::gl)) ==
          "gl-d3q19-physical_henyey_greenstein-norest-field");
}

TEST_CASE("kernel table: the compiled table holds every kernel of its backends and refuses what it lacks",
          "[kernel_table]") {
    // lbl_kernels holds every CPU kernel, and every GL kernel where the build has GL.
    const scene::KernelTable table = kernels::lbl_kernels();
    const bool has_gl = std::any_of(table.entries().begin(), table.entries().end(), [](const scene::KernelEntry& e) {
        return e.key.backend == scene::BackendKind::gl;
    });
    std::size_t listed = 0;
    for (const auto& k : scene::all_kernel_keys) {
        const bool expected = k.backend == scene::BackendKind::cpu || has_gl;
        CHECK(table.contains(k) == expected);
        listed += expected ? 1 : 0;
    }
    CHECK(table.entries().size() == listed);
    // A table of the CPU kernels only refuses a GL one by name.
    std::vector<scene::KernelEntry> cpu_entries;
    for (const auto& e : table.entries())
        if (e.key.backend == scene::BackendKind::cpu) cpu_entries.push_back(e);
    const scene::KernelTable cpu_only(nullptr, {std::span<const scene::KernelEntry>(cpu_entries)}, table.cpu_isas());
    scene::Scene sc;
    sc.extents = {4, 4, 4};
    const scene::KernelKey gl = scene::choose_kernel(sc, scene::BackendKind::gl);
    CHECK_THROWS_WITH(cpu_only.find(gl),
                      Catch::Matchers::Contains("this program has no kernel gl-d3q19-seed_isotropic-rest-field"));
    CHECK_THROWS_WITH(table.make(gl, sc, sc.medium, scene::Device::cpu()),
                      Catch::Matchers::Contains("runs on gl, not on cpu"));
    // A kernel made for a scene: its name, its lattice and its inflow.
    const auto kernel = table.make(scene::choose_kernel(sc, scene::BackendKind::cpu), sc, sc.medium,
                                   scene::Device::cpu());
    CHECK(kernel->name() == "D3Q19 isotropic, homogeneous");
    CHECK(kernel->lattice().q == 19);
    CHECK(kernel->inflow(sc.sun, 0.0).size() == 19);
    CHECK_THROWS_WITH(kernel->stepper(std::vector<double>(27, 0.0)), Catch::Matchers::Contains("D3Q19 has 19"));
    // An empty table: no analysis, no kernels.
    const scene::KernelTable none;
    CHECK_THROWS_WITH(scene::light_scene(sc, {}, none), Catch::Matchers::Contains("this program has no kernel"));
}

TEST_CASE("kernel table: a D3Q27 scene lights as the D3Q19 one does, to the lattices' difference",
          "[kernel_table][physical]") {
    // The same physical cloud on both lattices: the same light entering, close fields, the
    // uncollided light equal where the sun runs along an axis.
    scene::Scene sc;
    sc.extents = {16, 14, 12};
    sc.voxel_size = 0.25;
    sc.medium = scene::Medium{2.0, 0.1, 0.6, scene::Model::physical};
    sc.sun = scene::Sun{{0, 0, -1}, 2.0};
    sc.sky = 0.1;
    // The same medium on both lattices: delta-M moves a different share into the beam on each.
    sc.truncation = scene::Truncation::none;
    scene::LightingSettings ls;
    ls.steady.progress = 0;
    ls.steady.tolerance = 1e-7;
    const scene::KernelTable table = kernels::lbl_kernels();
    sc.lattice = scene::LatticeKind::d3q19;
    const auto q19 = scene::light_scene(sc, ls, table);
    sc.lattice = scene::LatticeKind::d3q27;
    const auto q27 = scene::light_scene(sc, ls, table);
    CHECK_THAT(q19.kernel, Catch::Matchers::StartsWith("D3Q19 physical Henyey-Greenstein"));
    CHECK_THAT(q27.kernel, Catch::Matchers::StartsWith("D3Q27 physical Henyey-Greenstein"));
    REQUIRE(q19.report.converged);
    REQUIRE(q27.report.converged);
    double l1 = 0, sum = 0, unc = 0;
    for (std::size_t s = 0; s < q19.total.size(); ++s) {
        l1 += std::abs(double(q27.total[s]) - q19.total[s]);
        sum += q19.total[s];
        unc = std::max(unc, std::abs(double(q27.uncollided[s]) - q19.uncollided[s]) / 2.0);
    }
    INFO("relative L1 difference D3Q27 - D3Q19: " << l1 / sum << ", uncollided " << unc);
    CHECK(unc < 1e-6);
    CHECK(l1 / sum < 0.05);
    CHECK(l1 / sum > 1e-4);  // they are different lattices
}
