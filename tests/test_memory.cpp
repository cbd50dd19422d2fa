// The memory budget: what a lighting or an image needs, known before anything is allocated, and
// the refusal of what does not fit, with both numbers and the largest size that does.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <regex>
#include <string>

#include <lbl/backend/cpu/scene_backend.hpp>
#include <lbl/core/system_memory.hpp>
#include <lbl/render/image.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/memory.hpp>

using namespace lbl;

namespace {

scene::Scene forward_cloud(Extents e) {
    scene::Scene s;
    s.extents = e;
    s.medium = scene::Medium{0.999, 0.001, 0.85, scene::Model::physical};
    s.sun = scene::Sun{{0.3, -0.4, -1.0}, 1.0};
    return s;
}

double part(const scene::MemoryEstimate& m, const std::string& name) {
    for (const auto& [what, bytes] : m.parts)
        if (what == name) return bytes;
    return 0.0;
}

Extents extents_in(const std::string& message, const std::string& after) {
    std::smatch m;
    const std::regex pattern(after + "([0-9]+) x ([0-9]+) x ([0-9]+)");
    REQUIRE(std::regex_search(message, m, pattern));
    return Extents{std::stoll(m[1]), std::stoll(m[2]), std::stoll(m[3])};
}

}  // namespace

TEST_CASE("memory budget: the lighting's parts are the allocations it makes", "[memory]") {
    const Extents e{90, 60, 30};
    scene::Scene s = forward_cloud(e);
    const double field = 4.0 * double(e.sites());
    // A sun between the lattice's velocities is the physical model's source: no uncollided run.
    const auto peak = scene::lighting_memory(s, {}, scene::BackendKind::cpu);
    CHECK(part(peak, "populations") == cpu::SceneLattice<D3Q19>::bytes(e));
    CHECK(cpu::SceneLattice<D3Q19>::bytes(e) >= 19.0 * field);
    CHECK(part(peak, "density of ones") == field);  // homogeneous: the kernel's field of ones
    CHECK(part(peak, "sun source") == 3.0 * field);
    CHECK(part(peak, "fluence by direction") == 19.0 * field);
    // A sun along a velocity enters on it alone: no source, and the uncollided light's run, holding
    // a second kernel's field of ones, is the peak, unless the settings leave it out.
    scene::Scene axial = s;
    axial.sun.direction = {0.0, 0.0, -2.0};
    const auto both = scene::lighting_memory(axial, {}, scene::BackendKind::cpu);
    CHECK(part(both, "sun source") == 0.0);
    CHECK(part(both, "populations") == cpu::SceneLattice<D3Q19>::bytes(e));
    CHECK(part(both, "density of ones") == 2.0 * field);
    // Beside the scattered light's by direction, the uncollided light's on the sun's directions only.
    CHECK(part(both, "fluence by direction") == (19.0 + 3.0) * field);
    CHECK(part(scene::lighting_memory(axial, {.uncollided = false}, scene::BackendKind::cpu), "density of ones") ==
          field);
    axial.sun.direction = {1.0, 0.0, -1.0};  // a face diagonal
    CHECK(part(scene::lighting_memory(axial, {}, scene::BackendKind::cpu), "sun source") == 0.0);
    // After the lattices: the fluence, the uncollided fluence and both by direction (the uncollided
    // light's on at most three directions).
    CHECK(peak.result == Approx(2.0 * field + (19.0 + 3.0) * field));
    // Beside the result after the lattices are gone, or beside the lattices: whichever is more.
    const scene::OtherMemory small{4.0, 0.0, 1.0, 0.0}, large{4.0, 0.0, 1000.0, 0.0};
    const double sites = double(e.sites());
    CHECK(small.peak_with(peak, sites) == Approx(4.0 * sites + peak.total()));
    CHECK(large.peak_with(peak, sites) == Approx(4.0 * sites + peak.result + 1000.0 * sites));
    // Isotropic: no light by direction; a density field: no field of ones.
    s.medium.g = 0.0;
    s.density.emplace(e, std::vector<float>(e.sites(), 0.5f));
    const auto iso = scene::lighting_memory(s, {.uncollided = false}, scene::BackendKind::cpu);
    CHECK(part(iso, "fluence by direction") == 0.0);
    CHECK(part(iso, "density of ones") == 0.0);
    CHECK(iso.total() < peak.total());
    // The sweeps' coarse balance: per cell, 8 times as many cells of 4 sites as of 8 (90 x 60 x 30:
    // 12 x 8 x 4 cells of 8, 23 x 15 x 8 of 4), none without it; by the medium counted as 4.
    scene::LightingSettings sweeping;
    sweeping.solver = scene::Solver::sweep;
    sweeping.sweep.block = 8;
    const double coarse8 = part(scene::lighting_memory(s, sweeping.parts(), scene::BackendKind::cpu), "coarse balance");
    CHECK(coarse8 == Approx(170.0 * 8.0 * 12 * 8 * 4));
    sweeping.sweep.block = 4;
    const double coarse4 = part(scene::lighting_memory(s, sweeping.parts(), scene::BackendKind::cpu), "coarse balance");
    CHECK(coarse4 == Approx(170.0 * 8.0 * 23 * 15 * 8));
    sweeping.sweep.block = scene::SweepSettings::by_medium;
    CHECK(part(scene::lighting_memory(s, sweeping.parts(), scene::BackendKind::cpu), "coarse balance") == coarse4);
    sweeping.sweep.block = 0;
    CHECK(part(scene::lighting_memory(s, sweeping.parts(), scene::BackendKind::cpu), "coarse balance") == 0.0);
    CHECK(part(scene::lighting_memory(s, {}, scene::BackendKind::cpu), "coarse balance") == 0.0);
    // D3Q27's lattice holds 27 populations a site.
    s.lattice = scene::LatticeKind::d3q27;
    CHECK(part(scene::lighting_memory(s, {.uncollided = false}, scene::BackendKind::cpu), "populations") ==
          cpu::SceneLattice<D3Q27>::bytes(e));
}

TEST_CASE("memory budget: a lattice that does not fit is refused with both numbers and the largest that does",
          "[memory]") {
    const Extents e{200, 100, 50};
    const scene::Scene s = forward_cloud(e);
    const scene::LatticeShape shape{e, true};
    const scene::OtherMemory besides{4.0, 1e6, 100.0, 1e6};
    auto need_at = [&](const Extents& x) {
        return besides.peak_with(scene::lighting_memory(s, {}, scene::BackendKind::cpu, {x, true}),
                                 double(x.sites()));
    };
    const double need = need_at(e), available = need / 5.0;
    try {
        scene::require_lighting_memory(s, {}, scene::BackendKind::cpu, shape, besides, available);
        FAIL("not refused");
    } catch (const MemoryRefused& refused) {
        const std::string message = refused.what();
        CHECK(refused.needed() == Approx(need));
        CHECK(refused.available() == available);
        CHECK_THAT(message, Catch::Matchers::Contains("lighting a 200 x 100 x 50 lattice (populations ") &&
                                Catch::Matchers::Contains(" needs " + format_bytes(need)) &&
                                Catch::Matchers::Contains(format_bytes(available) + " of memory is available"));
        const Extents fits = extents_in(message, "the largest lattice of its proportions that fits is ");
        CHECK(need_at(fits) <= available);
        CHECK(need_at(Extents{fits.nx + 2, fits.ny + 1, fits.nz + 1}) > available);
        CHECK(std::abs(fits.nx - 2 * fits.ny) <= 1);  // the proportions, to rounding
        CHECK(std::abs(fits.ny - 2 * fits.nz) <= 1);
    }
    CHECK_NOTHROW(scene::require_lighting_memory(s, {}, scene::BackendKind::cpu, shape, besides, need * 1.001));
    // Not even one site: said so.
    CHECK_THROWS_WITH(scene::require_lighting_memory(s, {}, scene::BackendKind::cpu, shape, besides, 100.0),
                      Catch::Matchers::Contains("not even a lattice of one site fits"));
}

TEST_CASE("memory budget: an image that does not fit is refused before it is allocated", "[memory]") {
    const double available = 1e9;
    try {
        render::Image::require_memory_for(100000, 50000, 0.0, available);
        FAIL("not refused");
    } catch (const MemoryRefused& refused) {
        const std::string message = refused.what();
        CHECK_THAT(message, Catch::Matchers::Contains("a 100000 x 50000 image needs 75 GB"));
        std::smatch m;
        REQUIRE(std::regex_search(message, m, std::regex("fits is ([0-9]+) x ([0-9]+)")));
        const long long w = std::stoll(m[1]), h = std::stoll(m[2]);
        CHECK(render::Image::bytes(w, h) <= available);
        CHECK(render::Image::bytes(w + 2, h + 1) > available);
    }
    CHECK_NOTHROW(render::Image::require_memory_for(640, 480, 0.0, available));
}

TEST_CASE("memory budget: LBL_MEMORY_LIMIT caps what is available; a malformed one is refused by name", "[memory]") {
    ::setenv("LBL_MEMORY_LIMIT", "1.5G", 1);
    const double capped = available_memory_bytes();
    ::setenv("LBL_MEMORY_LIMIT", "0.5M", 1);
    const double tiny = available_memory_bytes();
    ::setenv("LBL_MEMORY_LIMIT", "12X", 1);
    CHECK_THROWS_WITH(available_memory_bytes(), Catch::Matchers::Contains("LBL_MEMORY_LIMIT=12X"));
    ::setenv("LBL_MEMORY_LIMIT", "-3G", 1);
    CHECK_THROWS_AS(available_memory_bytes(), std::invalid_argument);
    ::unsetenv("LBL_MEMORY_LIMIT");
    CHECK(capped <= 1.5 * 0x1p30);
    CHECK(capped > 0.0);
    CHECK(tiny == 0.0);  // less than this process already holds
    CHECK(available_memory_bytes() > capped);
    CHECK(peak_resident_bytes() > 0.0);
    CHECK(format_bytes(1.5e9) == "1.5 GB");
    CHECK(format_bytes(999) == "999 bytes");
}
