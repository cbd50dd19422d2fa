// The SIMD kernel is the scalar kernel instantiated with a batch type: same
// results to round-off for every layout, collision and lattice shape, and
// bitwise the same across layouts and thread counts.
#include <catch2/catch.hpp>
#include <omp.h>

#include "helpers.hpp"

using namespace lbl;

namespace {

template <class Exec, class L, class T, class C>
std::vector<T> run(const C& collision, Extents e, Boundaries b, int steps, bool with_density) {
    using D = typename C::descriptor;
    Lattice<D, L, T> lattice(e, b);
    test::fill_random(lattice, 17);
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, 0.05 * (i + 1));
    const auto density = test::random_density<T>(e, 23);
    for (int t = 0; t < steps; ++t) {
        if (with_density) cpu::stream_collide<Exec>(lattice, collision, density);
        else cpu::stream_collide<Exec>(lattice, collision);
    }
    return test::canonical(lattice);
}

template <class T>
double max_relative_difference(const std::vector<T>& a, const std::vector<T>& b) {
    REQUIRE(a.size() == b.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
        const double scale = std::max(std::abs(double(a[k])), 1e-30);
        worst = lbl::test::worst_of(worst, std::abs(double(a[k]) - double(b[k])) / scale);
    }
    return worst;
}

Boundaries mixed() {
    Boundaries b;
    b.axis = {BoundaryKind::open, BoundaryKind::periodic, BoundaryKind::open};
    return b;
}

template <class T, class C>
void check_all_layouts(const C& collision, Extents e, Boundaries b, int steps, double tolerance) {
    for (bool with_density : {false, true}) {
        const auto reference = run<cpu::scalar, layout::SoA, T>(collision, e, b, steps, with_density);
        const auto soa = run<cpu::simd, layout::SoA, T>(collision, e, b, steps, with_density);
        const auto aos = run<cpu::simd, layout::AoS, T>(collision, e, b, steps, with_density);
        const auto aosoa = run<cpu::simd, layout::AoSoA<8>, T>(collision, e, b, steps, with_density);
        const auto aosoa4 = run<cpu::simd, layout::AoSoA<4>, T>(collision, e, b, steps, with_density);
        INFO("extents " << e.nx << " x " << e.ny << " x " << e.nz << ", density " << with_density);
        CHECK(max_relative_difference(reference, soa) < tolerance);
        CHECK(test::bitwise_equal(soa, aos));
        CHECK(test::bitwise_equal(soa, aosoa));
        CHECK(test::bitwise_equal(soa, aosoa4));
        // The scalar kernel agrees with itself across layouts bitwise as well.
        CHECK(test::bitwise_equal(reference,
                                  run<cpu::scalar, layout::AoSoA<8>, T>(collision, e, b, steps, with_density)));
        CHECK(test::bitwise_equal(reference, run<cpu::scalar, layout::AoS, T>(collision, e, b, steps, with_density)));
    }
}

}  // namespace

TEST_CASE("SIMD matches scalar for every layout and collision, float", "[simd]") {
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({1.2, 0.2}, phase::HenyeyGreenstein(0.7));
    for (const Extents e : {Extents{17, 5, 3}, Extents{16, 8, 4}, Extents{3, 4, 5}, Extents{33, 2, 2}}) {
        for (const Boundaries b : {Boundaries::periodic(), Boundaries::open(), mixed()}) {
            check_all_layouts<float>(iso, e, b, 25, 1e-6);
            check_all_layouts<float>(hg, e, b, 25, 1e-6);
        }
    }
}

TEST_CASE("SIMD matches scalar in double and on D1Q2", "[simd]") {
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(-0.4));
    check_all_layouts<double>(hg, Extents{17, 5, 3}, mixed(), 25, 1e-12);
    const collision::TwoStream<D1Q2> ts(0.7);
    for (const Extents e : {Extents{37, 1, 1}, Extents{64, 1, 1}, Extents{5, 3, 2}}) {
        check_all_layouts<float>(ts, e, Boundaries::periodic(), 40, 1e-6);
        Boundaries open_x;
        open_x.axis[0] = BoundaryKind::open;
        check_all_layouts<double>(ts, e, open_x, 40, 1e-12);
    }
}

TEST_CASE("SIMD results are bitwise identical for 1, 2 and 4 threads", "[simd][threads]") {
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.5));
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const int saved = omp_get_max_threads();
    std::vector<std::vector<float>> results;
    for (int threads : {1, 2, 4}) {
        omp_set_num_threads(threads);
        // Large enough (> parallel_threshold sites) to run threaded.
        auto a = run<cpu::simd, layout::AoSoA<8>, float>(hg, Extents{19, 17, 15}, mixed(), 6, true);
        auto b = run<cpu::simd, layout::SoA, float>(iso, Extents{19, 17, 15}, mixed(), 6, true);
        a.insert(a.end(), b.begin(), b.end());
        results.push_back(std::move(a));
    }
    omp_set_num_threads(saved);
    CHECK(test::bitwise_equal(results[0], results[1]));
    CHECK(test::bitwise_equal(results[0], results[2]));
}

TEST_CASE("AoSoA maps every population to its own slot", "[layout]") {
    const Extents e{13, 3, 2};
    const layout::AoSoA<8>::mapping<19> m(e);
    std::vector<int> used(m.size(), 0);
    for (std::size_t s = 0; s < e.sites(); ++s)
        for (int i = 0; i < 19; ++i) {
            REQUIRE(m(s, i) < m.size());
            ++used[m(s, i)];
        }
    CHECK(*std::max_element(used.begin(), used.end()) == 1);
    CHECK(std::count(used.begin(), used.end(), 1) == static_cast<long>(e.sites() * 19));
}
