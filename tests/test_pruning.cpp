// Kernels that leave out what a scene does not need compute what the full
// kernel computes: skipping empty blocks bit for bit, leaving out the rest
// direction of a non-absorbing medium to float rounding.
#include <catch2/catch.hpp>

#include <cmath>

#include <lbl/backend/cpu/stepper.hpp>
#include <lbl/collision/physical.hpp>
#include <lbl/collision/uncollided.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/sun.hpp>

#include "helpers.hpp"

using namespace lbl;
using D = D3Q19;

namespace {

// The default cloud of lbl-cloud (cumulus, seed 1) at a size a test can afford.
const DensityField<float>& cloud() {
    static const DensityField<float> field = scene::generate_cloud(scene::cumulus(Extents{48, 48, 48}, 1));
    return field;
}

template <class Lat>
void light_from_sun(Lat& lattice) {
    const auto inflow = scene::sun_and_sky_inflow<D>(scene::Sun{{0.3, 0.2, -1}, 1}, 0.15);
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[i]);
}

template <class S, class Exec, class C>
void check_block_skipping_is_bitwise(const C& collision, long long steps) {
    const DensityField<float>& field = cloud();
    const SparseDensity<float> sparse(field);
    Lattice<D, layout::SoA, float, S> full(field.extents(), Boundaries::open()),
        pruned(field.extents(), Boundaries::open());
    light_from_sun(full);
    light_from_sun(pruned);
    for (long long t = 0; t < steps; ++t) {
        cpu::stream_collide<Exec>(full, collision, field);
        cpu::stream_collide<Exec>(pruned, collision, sparse);
    }
    REQUIRE(full.total() > 0.0);
    CHECK(test::bitwise_equal(test::canonical(full), test::canonical(pruned)));
}

}  // namespace

TEST_CASE("the block mask marks the blocks of 16 sites of a row that are empty throughout", "[pruning]") {
    const Extents e{40, 3, 2};  // 3 blocks per row, the last one partial
    std::vector<float> v(e.sites(), 0.0f);
    v[e.site(20, 1, 0)] = 0.5f;    // block 1 of row 1
    v[e.site(39, 2, 1)] = 1e-30f;  // the partial block of row 5: any nonzero density collides
    const BlockMask mask(DensityField<float>(e, v));
    CHECK(mask.blocks() == 18);
    CHECK(mask.empty_blocks() == 16);
    CHECK(mask.empty(1, 0));
    CHECK_FALSE(mask.empty(1, 16));
    CHECK_FALSE(mask.empty(1, 31));
    CHECK(mask.empty(1, 32));
    CHECK_FALSE(mask.empty(5, 32));
    CHECK(mask.empty_fraction() == Approx(16.0 / 18.0));
}

TEST_CASE("skipping empty blocks gives bitwise the full kernel's result on the default cloud", "[pruning][long]") {
    const BlockMask mask(cloud());
    INFO(mask.empty_blocks() << " of " << mask.blocks() << " blocks empty");
    REQUIRE(mask.empty_fraction() > 0.2);  // a test that skips nothing would prove nothing
    REQUIRE(mask.empty_fraction() < 0.9);
    const collision::SeedIsotropic<D> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.8));
    // Long enough for the light to cross the lattice; even, so in place ends on whole populations.
    constexpr long long steps = 60;
    SECTION("in place, SIMD") {
        check_block_skipping_is_bitwise<streaming::in_place, cpu::simd>(iso, steps);
        check_block_skipping_is_bitwise<streaming::in_place, cpu::simd>(hg, steps);
    }
    SECTION("two buffers, SIMD") {
        check_block_skipping_is_bitwise<streaming::two_buffer, cpu::simd>(iso, steps);
        check_block_skipping_is_bitwise<streaming::two_buffer, cpu::simd>(hg, steps);
    }
    SECTION("scalar, both patterns") {
        check_block_skipping_is_bitwise<streaming::in_place, cpu::scalar>(iso, steps);
        check_block_skipping_is_bitwise<streaming::two_buffer, cpu::scalar>(iso, steps);
    }
    SECTION("the uncollided light and a non-absorbing medium") {
        check_block_skipping_is_bitwise<streaming::in_place, cpu::simd>(collision::Uncollided<D>({0.9, 0.1}), steps);
        check_block_skipping_is_bitwise<streaming::in_place, cpu::simd>(
            collision::SeedIsotropic<D, collision::non_absorbing>({0.9, 0.0}), steps);
    }
}

TEST_CASE("without absorption the site update leaves the rest direction out", "[pruning]") {
    // With f_0 = 0 the moving populations are the full update's (HG: bit for bit; isotropic: to a
    // rounding, its weights are split in two); the full update's f_0 is then S - S', the rounding
    // of the moving sums, where the pruned one keeps 0.
    const ScatteringCoefficients s{0.9, 0.0};
    const collision::SeedIsotropic<D> iso(s);
    const collision::SeedIsotropic<D, collision::non_absorbing> iso_pruned(s);
    const collision::SeedAnisotropic<D> hg(s, phase::HenyeyGreenstein(0.8));
    const collision::SeedAnisotropic<D, phase::HenyeyGreenstein, collision::non_absorbing> hg_pruned(
        s, phase::HenyeyGreenstein(0.8));
    static_assert(!leaves_rest_out<decltype(iso)> && leaves_rest_out<decltype(iso_pruned)>);
    static_assert(leaves_rest_out<decltype(hg_pruned)> && leaves_rest_out<collision::Uncollided<D>>);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    auto same_moving = [&](const auto& full, const auto& pruned, float tolerance) {
        for (int trial = 0; trial < 50; ++trial) {
            std::array<float, D::q> a;
            for (auto& v : a) v = u(rng);
            a[0] = 0.0f;
            std::array<float, D::q> b = a;
            const float density = u(rng);
            full.collide(a, density);
            pruned.collide(b, density);
            CHECK(b[0] == 0.0f);
            CHECK(std::abs(a[0]) < 1e-6f);
            for (int i = 1; i < D::q; ++i) CHECK(std::abs(a[i] - b[i]) <= tolerance * a[i]);
        }
    };
    same_moving(iso, iso_pruned, 2.5e-7f);
    same_moving(hg, hg_pruned, 0.0f);
    CHECK(iso_pruned.lambda() == iso.lambda());
    CHECK_THROWS_WITH((collision::SeedIsotropic<D, collision::non_absorbing>({0.9, 0.1})),
                      Catch::Matchers::Contains("sigma_a = 0.1: the non-absorbing kernel needs sigma_a = 0"));
}

namespace {

template <class S, class Full, class Pruned>
void check_no_absorption_matches(const Full& full_collision, const Pruned& pruned_collision, long long steps) {
    static const DensityField<float> field = scene::generate_cloud(scene::cumulus(Extents{32, 32, 32}, 1));
    Lattice<D, layout::SoA, float, S> full(field.extents(), Boundaries::open()),
        pruned(field.extents(), Boundaries::open());
    light_from_sun(full);
    light_from_sun(pruned);
    for (long long t = 0; t < steps; ++t) {
        cpu::stream_collide(full, full_collision, field);
        cpu::stream_collide(pruned, pruned_collision, field);
    }
    double worst = 0.0, total_full = 0.0, total_pruned = 0.0, l1 = 0.0;
    bool rest_empty = true;
    for (std::size_t s = 0; s < field.extents().sites(); ++s) {
        const double a = full.site_density(s), b = pruned.site_density(s);
        total_full += a;
        total_pruned += b;
        l1 += std::abs(a - b);
        worst = lbl::test::worst_of(worst, std::abs(a - b) / a);
        rest_empty = rest_empty && pruned(s, 0) == 0.0f;  // the rest slot is never written
    }
    const double total = std::abs(total_full - total_pruned) / total_full;
    INFO(S::name << ": relative difference of the total " << total << ", L1 " << l1 / total_full
                 << ", largest of a site density " << worst);
    CHECK(rest_empty);
    // The kernels round differently (the full one parks S - S' in f_0 and re-emits it), so the
    // sites drift apart by a random walk of float roundings; no bias separates the totals
    // (2.5e-8 after 300 steps where the multiply-adds are not fused, 4 lanes of SSE2).
    CHECK(total < 4e-8);
    CHECK(l1 < 2e-7 * total_full);
    CHECK(worst < 1e-5);
}

}  // namespace

TEST_CASE("without absorption the pruned kernel matches the full one to float rounding", "[pruning][long]") {
    const ScatteringCoefficients s{0.9, 0.0};
    constexpr long long steps = 300;
    const collision::SeedIsotropic<D> iso(s);
    const collision::SeedIsotropic<D, collision::non_absorbing> iso_pruned(s);
    const collision::SeedAnisotropic<D> hg(s, phase::HenyeyGreenstein(0.8));
    const collision::SeedAnisotropic<D, phase::HenyeyGreenstein, collision::non_absorbing> hg_pruned(
        s, phase::HenyeyGreenstein(0.8));
    SECTION("isotropic") {
        check_no_absorption_matches<streaming::in_place>(iso, iso_pruned, steps);
        check_no_absorption_matches<streaming::two_buffer>(iso, iso_pruned, steps);
    }
    SECTION("Henyey-Greenstein") {
        check_no_absorption_matches<streaming::in_place>(hg, hg_pruned, steps);
        check_no_absorption_matches<streaming::two_buffer>(hg, hg_pruned, steps);
    }
}

TEST_CASE("without absorption a closed lattice keeps its photons", "[pruning]") {
    // No rest balance: what keeps the total is the unbiased rounding of each share.
    const Extents e{12, 12, 12};
    const auto density = test::random_density<float>(e, 7);
    Lattice<D, layout::SoA, float, streaming::in_place> lattice(e);
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (std::size_t s = 0; s < e.sites(); ++s)
        for (int i = 1; i < D::q; ++i) lattice(s, i) = u(rng);
    const double before = lattice.total();
    const collision::SeedIsotropic<D, collision::non_absorbing> iso({0.9, 0.0});
    for (int t = 0; t < 10000; ++t) cpu::stream_collide(lattice, iso, density);
    const double drift = std::abs(lattice.total() - before) / before;
    INFO("relative drift of the total after 10,000 float steps: " << drift);
    CHECK(drift < 1e-5);
}

TEST_CASE("a scene's kernel leaves out what the scene does not need, and says so", "[pruning][scene]") {
    const Extents e{20, 12, 14};
    std::vector<float> v(e.sites(), 0.0f);
    for (long long z = 4; z < 10; ++z)
        for (long long y = 3; y < 9; ++y)
            for (long long x = 2; x < 12; ++x) v[e.site(x, y, z)] = 0.8f;
    scene::Scene sc;
    sc.extents = e;
    sc.medium = scene::Medium{0.9, 0.0, 0.0};
    sc.density = DensityField<float>(e, v);
    // What the chosen kernel says it is, once made for the scene.
    const scene::KernelTable table = kernels::lbl_kernels();
    auto name = [&](const scene::Scene& s) {
        return table.make(scene::choose_kernel(s, scene::BackendKind::cpu), s, s.medium, scene::Device::cpu())->name();
    };
    // Rows of 20 sites hold two blocks; 36 of the 2 x 168 blocks hold the slab.
    CHECK(name(sc) == "D3Q19 isotropic, density field, no absorption, empty blocks skipped (89% of blocks)");
    sc.medium = scene::Medium{0.9, 0.1, 0.5};
    CHECK(name(sc) == "D3Q19 Henyey-Greenstein, density field, empty blocks skipped (89% of blocks)");
    std::fill(v.begin(), v.end(), 0.5f);
    sc.density = DensityField<float>(e, v);
    CHECK(name(sc) == "D3Q19 Henyey-Greenstein, density field");
    sc.density.reset();
    CHECK(name(sc) == "D3Q19 Henyey-Greenstein, homogeneous");

    // The keys chosen: the rest direction only where the seed's model absorbs; on the CPU always
    // the masked density (a homogeneous medium is a full field: no kernel without one measured faster).
    sc.medium = scene::Medium{0.9, 0.0, 0.0};
    sc.density = DensityField<float>(e, std::vector<float>(e.sites(), 0.0f));
    scene::KernelKey key = scene::choose_kernel(sc, scene::BackendKind::cpu);
    CHECK(key.rest == scene::RestKind::norest);
    CHECK(key.density == scene::DensityKind::masked);
    CHECK(key.collision == scene::CollisionKind::seed_isotropic);
    sc.medium = scene::Medium{0.9, 0.1, 0.3};
    sc.density.reset();
    key = scene::choose_kernel(sc, scene::BackendKind::cpu);
    CHECK(key.rest == scene::RestKind::rest);
    CHECK(key.density == scene::DensityKind::masked);
    CHECK(key.collision == scene::CollisionKind::seed_henyey_greenstein);
    CHECK(scene::choose_kernel(sc, scene::BackendKind::gl).density == scene::DensityKind::field);
}

TEST_CASE("lighting a non-absorbing cloud with the pruned kernels matches the full ones", "[pruning][scene]") {
    scene::Scene sc;
    sc.extents = Extents{24, 24, 24};
    sc.density = scene::generate_cloud(scene::cumulus(sc.extents, 1));
    sc.medium = scene::Medium{0.9, 0.0, 0.0};
    sc.sun = scene::Sun{{0.3, 0.2, -1}, 1};
    sc.sky = 0.15;
    scene::LightingSettings ls;
    ls.steady.progress = 0;
    ls.steady.tolerance = 1e-12;
    ls.steady.max_steps = 400;
    ls.uncollided = false;
    const auto pruned = scene::light_scene(sc, ls, kernels::lbl_kernels());
    REQUIRE(pruned.kernel.find("no absorption, empty blocks skipped") != std::string::npos);
    // The full kernels on the same lattice and steps.
    Lattice<D, layout::SoA, float, streaming::in_place> lattice(sc.extents, Boundaries::open());
    const auto inflow = scene::sun_and_sky_inflow<D>(sc.sun, sc.sky);
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[i]);
    const collision::SeedIsotropic<D> full(sc.medium.coefficients());
    for (long long t = 0; t < pruned.report.steps; ++t) cpu::stream_collide(lattice, full, *sc.density);
    std::vector<float> total;
    lattice.site_densities(total);
    double l1 = 0, sum = 0;
    for (std::size_t s = 0; s < total.size(); ++s) {
        l1 += std::abs(double(total[s]) - pruned.total[s]);
        sum += total[s];
    }
    INFO(pruned.kernel << ", " << pruned.report.steps << " steps: L1 difference " << l1 / sum);
    CHECK(l1 < 1e-6 * sum);
}
