// In-place (AA) streaming: after an even number of steps it holds exactly the
// populations of the two-buffer step, for every layout, collision, boundary
// mix and lattice shape; after an odd number t it holds the streamed values,
// whose site densities are those of two-buffer step t + 1.
#include <catch2/catch.hpp>
#include <omp.h>

#include "helpers.hpp"

using namespace lbl;

namespace {

template <class Exec, class L, class S, class T, class C>
Lattice<typename C::descriptor, L, T, S> run(const C& collision, Extents e, Boundaries b, int steps) {
    using D = typename C::descriptor;
    Lattice<D, L, T, S> lattice(e, b);
    test::fill_random(lattice, 5);
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, 0.03 * (i + 2));
    const auto density = test::random_density<T>(e, 8);
    for (int t = 0; t < steps; ++t) cpu::stream_collide<Exec>(lattice, collision, density);
    return lattice;
}

template <class Exec, class L, class T, class C>
void check_matches_two_buffer(const C& collision, Extents e, Boundaries b) {
    for (int steps : {1, 2, 7, 12}) {
        const auto pull = run<Exec, L, streaming::two_buffer, T>(collision, e, b, steps + steps % 2);
        const auto aa = run<Exec, L, streaming::in_place, T>(collision, e, b, steps);
        INFO("extents " << e.nx << " x " << e.ny << " x " << e.nz << ", " << steps << " steps, " << L::name << ", "
                        << Exec::name);
        if (steps % 2 == 0) {
            CHECK(test::bitwise_equal(test::canonical(pull), test::canonical(aa)));
        } else {
            double worst = 0.0;
            for (std::size_t s = 0; s < e.sites(); ++s)
                worst = lbl::test::worst_of(worst, std::abs(pull.site_density(s) - aa.site_density(s)) / pull.site_density(s));
            CHECK(worst < 20 * std::numeric_limits<T>::epsilon());
            CHECK_THROWS_AS(aa(0, 1), std::logic_error);
        }
    }
}

std::vector<Boundaries> boundary_mixes() {
    std::vector<Boundaries> all{Boundaries::periodic(), Boundaries::open()};
    for (int a = 0; a < 3; ++a) {
        Boundaries one_open;
        one_open.axis[a] = BoundaryKind::open;
        all.push_back(one_open);
        Boundaries one_periodic = Boundaries::open();
        one_periodic.axis[a] = BoundaryKind::periodic;
        all.push_back(one_periodic);
    }
    return all;
}

}  // namespace

TEST_CASE("in-place streaming equals the two-buffer step", "[in_place]") {
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({1.1, 0.2}, phase::HenyeyGreenstein(0.6));
    for (const Extents e : {Extents{17, 5, 3}, Extents{16, 4, 6}, Extents{1, 3, 4}, Extents{9, 1, 1}})
        for (const Boundaries& b : boundary_mixes()) {
            check_matches_two_buffer<cpu::simd, layout::SoA, float>(iso, e, b);
            check_matches_two_buffer<cpu::simd, layout::AoSoA<8>, float>(hg, e, b);
            check_matches_two_buffer<cpu::scalar, layout::AoS, double>(hg, e, b);
        }
    const collision::TwoStream<D1Q2> ts(0.6);
    Boundaries open_x;
    open_x.axis[0] = BoundaryKind::open;
    for (const Extents e : {Extents{37, 1, 1}, Extents{8, 1, 1}})
        for (const Boundaries& b : {Boundaries::periodic(), open_x}) {
            check_matches_two_buffer<cpu::simd, layout::SoA, float>(ts, e, b);
            check_matches_two_buffer<cpu::scalar, layout::AoS, double>(ts, e, b);
        }
}

TEST_CASE("in-place streaming conserves photons and ignores the thread count", "[in_place][threads]") {
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.5));
    const Extents e{19, 17, 15};
    const auto density = test::random_density<double>(e, 4);
    Lattice<D3Q19, layout::SoA, double, streaming::in_place> lattice(e);
    test::fill_random(lattice, 9);
    const double mass = lattice.total();
    for (int t = 0; t < 201; ++t) cpu::stream_collide(lattice, hg, density);
    CHECK(std::abs(lattice.total() - mass) / mass < 1e-12);

    const int saved = omp_get_max_threads();
    std::vector<std::vector<float>> results;
    for (int threads : {1, 2, 4}) {
        omp_set_num_threads(threads);
        Boundaries mixed = Boundaries::open();
        mixed.axis[1] = BoundaryKind::periodic;
        results.push_back(test::canonical(run<cpu::simd, layout::SoA, streaming::in_place, float>(hg, e, mixed, 6)));
    }
    omp_set_num_threads(saved);
    CHECK(test::bitwise_equal(results[0], results[1]));
    CHECK(test::bitwise_equal(results[0], results[2]));
}
