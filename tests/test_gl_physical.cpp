// The physical collision on the GL path: the generated shader of the same
// collide<V> runs 100 steps and matches the CPU backend.
#include <catch2/catch.hpp>

#include <lbl/backend/gl/context.hpp>
#include <lbl/backend/gl/stream_collide.hpp>
#include <lbl/collision/physical.hpp>

#include "helpers.hpp"

using namespace lbl;

TEST_CASE("100 GL steps of the physical collision match the CPU", "[gl][physical]") {
    std::optional<gl::Context> context;
    try {
        context = gl::Context::osmesa();
    } catch (const gl::Unavailable& e) {
        WARN("GL tests skipped: " << e.what());
        return;
    }
    Boundaries b = Boundaries::open();
    b.axis[1] = BoundaryKind::periodic;
    const Extents e{12, 10, 9};
    const collision::Physical<phase::HenyeyGreenstein> col({3.0, 1.0, 0.2}, phase::HenyeyGreenstein(0.7));
    Lattice<D3Q19, layout::SoA, float> cpu(e, b);
    test::fill_random(cpu, 31);
    for (std::size_t s = 0; s < cpu.sites(); ++s) cpu(s, 0) = 0.0f;  // the rest direction is left out
    for (int i = 1; i < D3Q19::q; ++i) cpu.set_inflow(i, 0.02 * i);
    const auto density = test::random_density<float>(e, 32);
    gl::Solver<layout::SoA, decltype(col)> gpu(*context, col, cpu, &density);
    for (int t = 0; t < 100; ++t) cpu::stream_collide(cpu, col, density);
    gpu.step(100);
    Lattice<D3Q19, layout::SoA, float> back(e, b);
    gpu.download(back);
    const double worst = test::largest_population_difference(cpu, back);
    INFO("largest difference relative to the site density: " << worst);
    CHECK(worst < 1e-5);
}
