// The physical collision on the GL path: the generated shader of the same
// collide<V> runs 100 steps and matches the CPU backend.
#include <catch2/catch.hpp>

#include <lbl/backend/gl/context.hpp>
#include <lbl/backend/gl/stream_collide.hpp>
#include <lbl/collision/physical.hpp>

#include "gl_helpers.hpp"
#include "helpers.hpp"

using namespace lbl;

namespace {

template <class D, class C>
double gl_against_cpu(gl::Context& context, const C& col) {
    Boundaries b = Boundaries::open();
    b.axis[1] = BoundaryKind::periodic;
    const Extents e{12, 10, 9};
    Lattice<D, layout::SoA, float> cpu(e, b);
    test::fill_random(cpu, 31);
    for (std::size_t s = 0; s < cpu.sites(); ++s) cpu(s, 0) = 0.0f;  // the rest direction is left out
    for (int i = 1; i < D::q; ++i) cpu.set_inflow(i, 0.02 * i);
    const auto density = test::random_density<float>(e, 32);
    gl::Solver<layout::SoA, C> gpu(context, col, cpu, &density);
    for (int t = 0; t < 100; ++t) cpu::stream_collide(cpu, col, density);
    gpu.step(100);
    Lattice<D, layout::SoA, float> back(e, b);
    gpu.download(back);
    return test::largest_population_difference(cpu, back);
}

}  // namespace

TEST_CASE("100 GL steps of the physical collision match the CPU", "[gl][physical]") {
    std::optional<gl::Context> context = test::osmesa_or_skip();
    if (!context) return;
    const PhysicalCoefficients c{3.0, 1.0, 0.2};
    const double d3q19_hg = gl_against_cpu<D3Q19>(
        *context, collision::Physical<phase::HenyeyGreenstein>(c, phase::HenyeyGreenstein(0.7)));
    const double d3q27_hg = gl_against_cpu<D3Q27>(
        *context, collision::Physical<phase::HenyeyGreenstein, D3Q27>(c, phase::HenyeyGreenstein(0.7)));
    const double d3q27_iso = gl_against_cpu<D3Q27>(*context, collision::Physical<phase::Isotropic, D3Q27>(c));
    INFO("largest differences relative to the site density: D3Q19 HG " << d3q19_hg << ", D3Q27 HG " << d3q27_hg
                                                                       << ", D3Q27 isotropic " << d3q27_iso);
    CHECK(d3q19_hg < 1e-5);
    CHECK(d3q27_hg < 1e-5);
    CHECK(d3q27_iso < 1e-5);
}
