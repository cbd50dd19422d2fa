// Half storage: the conversions, the kernels that store half against float, the scale that keeps
// the light in half's range, and what asks for half where it is not.
#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <lbl/backend/cpu/simd.hpp>
#include <lbl/collision/physical.hpp>
#include <lbl/core/half.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/problems/slab.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/kernel.hpp>
#include <lbl/scene/lighting.hpp>

#include "scene_helpers.hpp"

using namespace lbl;

namespace {

/// The relative L2 difference of two fields.
double relative_l2(const std::vector<float>& a, const std::vector<float>& b) {
    double num = 0.0, den = 0.0;
    for (std::size_t s = 0; s < a.size(); ++s) {
        num += (double(a[s]) - b[s]) * (double(a[s]) - b[s]);
        den += double(b[s]) * b[s];
    }
    return std::sqrt(num / den);
}

scene::Scene forward_cloud(double sun_intensity) {
    scene::Scene sc;
    sc.extents = {37, 24, 20};
    sc.density = scene::generate_cloud(scene::cumulus(sc.extents, 3));
    sc.medium = scene::Medium{2.0, 0.002, 0.85, scene::Model::physical};  // albedo 0.999
    sc.sun = scene::Sun{{0.3, 0.2, -1}, sun_intensity};
    sc.sky = 0.1 * sun_intensity;
    return sc;
}

std::vector<float> fluence_after(const scene::Scene& sc, scene::Storage storage, int steps) {
    return test::fluence_after(sc, steps, scene::Device::cpu(), storage);
}

}  // namespace

TEST_CASE("half: every half converts to float and back to itself", "[half]") {
    long mismatches = 0;
    for (std::uint32_t b = 0; b < 65536; ++b) {
        const half h = half::from_bits(static_cast<std::uint16_t>(b));
        const float f = h;
        if (std::isnan(f)) {
            if ((b & 0x7c00u) != 0x7c00u || (b & 0x3ffu) == 0) ++mismatches;  // only NaN patterns are NaN
            continue;
        }
        if (half(f).bits() != b) ++mismatches;
    }
    CHECK(mismatches == 0);
}

TEST_CASE("half: floats round to the nearest half, ties to even", "[half]") {
    CHECK(half(1.0f).bits() == 0x3c00);
    CHECK(half(65504.0f).bits() == 0x7bff);
    CHECK(half(65519.99f).bits() == 0x7bff);  // below the midpoint to 65536
    CHECK(half(65520.0f).bits() == 0x7c00);   // the midpoint rounds to even: infinity
    CHECK(std::isinf(float(half(1e10f))));
    CHECK(half(-2.0f).bits() == 0xc000);
    // 1 + 2^-11 is halfway between 1 and 1 + 2^-10: even (1); 1 + 3 2^-11 goes up to 1 + 2^-9.
    CHECK(half(1.0f + std::ldexp(1.0f, -11)).bits() == 0x3c00);
    CHECK(half(1.0f + 3 * std::ldexp(1.0f, -11)).bits() == 0x3c02);
    // Subnormals: the least is 2^-24; half of it rounds to 0 (even), a little more to 2^-24.
    CHECK(float(half(std::ldexp(1.0f, -24))) == std::ldexp(1.0f, -24));
    CHECK(half(std::ldexp(1.0f, -25)).bits() == 0);
    CHECK(half(std::ldexp(1.5f, -25)).bits() == 1);
    CHECK(float(half(6.0e-5f)) == Approx(6.0e-5).epsilon(1e-3));
    CHECK(std::isnan(float(half(std::numeric_limits<float>::quiet_NaN()))));
    // Every float from a sweep of the bit patterns rounds to a nearest half.
    long off = 0;
    for (std::uint64_t x = 0; x < (1ull << 32); x += 65521) {
        const float f = std::bit_cast<float>(static_cast<std::uint32_t>(x));
        if (!std::isfinite(f) || std::abs(f) >= 65504.0f) continue;
        const float h = half(f);
        const float up = half::to_float(static_cast<std::uint16_t>(half(f).bits() + 1));
        const float down = half::to_float(static_cast<std::uint16_t>(half(f).bits() - 1));
        if ((h != 0.0f && std::abs(h - f) > std::abs(up - f)) || (h != 0.0f && std::abs(h - f) > std::abs(down - f)))
            ++off;
    }
    CHECK(off == 0);
}

TEST_CASE("half: stochastic rounding is unbiased, leaves halves as they are, and is the same on every path",
          "[half]") {
    const std::uint32_t step_key = dither_step_key(7);
    constexpr std::uint32_t sites = 1u << 16;
    auto bits_of = [&](std::uint32_t site, std::uint32_t i) { return dither_bits(dither_site_key(site * 19, step_key), i); };
    for (const float v : {1.0f + 0x1p-12f, 1.0f + 0x1.8p-11f, 1000.3f, 3.0e-4f, 6.5e-5f, 0.7071f, 40000.5f, -2.3f}) {
        CAPTURE(v);
        for (const std::uint32_t i : {0u, 7u, 18u}) {
            double sum = 0.0;
            bool halves = true, neighbours = true;
            for (std::uint32_t s = 0; s < sites; ++s) {
                const float d = dither_for_half(v, bits_of(s, i));
                halves = halves && static_cast<float>(half(d)) == d;
                neighbours = neighbours && std::abs(d - v) < std::abs(v) * 0x1p-10f;
                sum += d;
            }
            CHECK(halves);      // the store's conversion is then exact
            CHECK(neighbours);  // one of the two halves beside v
            // The mean is v: its standard error is at most half an ulp / 256.
            CHECK(std::abs(sum / sites - v) < std::abs(v) * 0x1p-10 / 64);
        }
    }
    for (const float exact : {1.0f, 1.5f, 1024.0f, 0x1p-14f, 65504.0f, 0.0f, -0.0f})
        for (std::uint32_t s = 0; s < 4096; ++s)
            REQUIRE(std::bit_cast<std::uint32_t>(dither_for_half(exact, bits_of(s, 3))) ==
                    std::bit_cast<std::uint32_t>(exact));
    for (std::uint32_t s = 0; s < 4096; ++s) {
        REQUIRE(dither_for_half(std::numeric_limits<float>::infinity(), bits_of(s, 1)) ==
                std::numeric_limits<float>::infinity());
        REQUIRE(std::isnan(dither_for_half(std::numeric_limits<float>::quiet_NaN(), bits_of(s, 1))));
    }
    // The batch of this build's instruction set gives each lane what the scalar function gives.
    using V = xsimd::batch<float>;
    using T = value_traits<V>;
    alignas(64) std::array<float, V::size> in, out;
    bool same = true;
    for (std::uint32_t first = 0; first < 4000; first += 7) {
        for (std::size_t l = 0; l < V::size; ++l) in[l] = 1.0f + float(first + l) * 0.37f + 0x1p-13f;
        const auto keys = T::lane_keys(first * 19, 19) ^ T::key_type(step_key);
        T::dither_for_half(V::load_aligned(in.data()), keys, 5).store_aligned(out.data());
        for (std::size_t l = 0; l < V::size; ++l)
            same = same && out[l] == dither_for_half(in[l], bits_of(first + std::uint32_t(l), 5));
    }
    CHECK(same);
}

TEST_CASE("half: slab R and T within 1e-3 of float storage", "[half]") {
    // A 1 x 1 x 64 slab: the x and y directions return to their own site every step, so each update
    // is a small change of the value it replaces, which rounding to nearest would lose. The run stops
    // at the noise of the storage (steady_state.hpp) and averages R and T over the states after it.
    struct Case {
        double tau, albedo, g;
    };
    for (const Case c : {Case{1.0, 0.9, 0.0}, Case{8.0, 0.9, 0.0}, Case{8.0, 0.999, 0.0}, Case{4.0, 0.999, 0.85}}) {
        CAPTURE(c.tau, c.albedo, c.g);
        const long long cells = 64;
        const PhysicalCoefficients coefficients{c.albedo * c.tau, (1.0 - c.albedo) * c.tau, 1.0 / double(cells)};
        auto run = [&]<class T>(T) {
            const collision::Physical<phase::HenyeyGreenstein, D3Q19> hg(coefficients, phase::HenyeyGreenstein(c.g));
            return scene::slab_steady_state<decltype(hg), T>(hg, cells, scene::slab_settings());
        };
        const auto f = run(float{});
        const auto h = run(half{});
        CHECK(f.report.converged);
        CHECK(h.report.converged);
        CHECK(std::isfinite(h.report.noise_floor));  // below its noise, not below the tolerance 1e-10
        CHECK(h.report.steps < 20 * f.report.steps + 10000);
        CHECK(std::abs(h.reflectance - f.reflectance) < 1e-3);
        CHECK(std::abs(h.transmittance - f.transmittance) < 1e-3);
    }
}

TEST_CASE("half: the physical kernels store half to within its rounding of float", "[half]") {
    // A forward-scattering cloud of albedo 0.999, 400 steps, on every instruction set this CPU runs.
    const scene::Scene sc = forward_cloud(1.0);
    const auto reference = fluence_after(sc, scene::Storage::float32, 400);
    const auto stored = fluence_after(sc, scene::Storage::float16, 400);
    const double difference = relative_l2(stored, reference);
    INFO("relative L2 difference " << difference);
    CHECK(difference < 1e-3);
    CHECK(difference > 0.0);  // it is half that ran
}

TEST_CASE("half: the scale keeps a bright sun and a faint one in range", "[half]") {
    // Half overflows at 65504 and loses precision below 6.1e-5: the lattice keeps the light at a
    // scale of its own, so that the result does not depend on the sun's units.
    const auto unit = fluence_after(forward_cloud(1.0), scene::Storage::float16, 200);
    for (const double intensity : {1e6, 1e-6}) {
        CAPTURE(intensity);
        auto scaled = fluence_after(forward_cloud(intensity), scene::Storage::float16, 200);
        for (float& v : scaled) v = static_cast<float>(v / intensity);
        CHECK(relative_l2(scaled, unit) < 1e-3);
        bool finite = true;
        for (float v : scaled) finite = finite && std::isfinite(v);
        CHECK(finite);
    }
}

TEST_CASE("half: light that grows past the scale is scaled down, not lost to infinity", "[half]") {
    // A source at every site of a homogeneous non-absorbing medium, no inflow: the scale is set from
    // the source's peak share (1/18 -> 2^14), and what the source builds up over the steps grows
    // past half's range at that scale (65504) long before the light escapes.
    scene::Scene sc;
    sc.extents = {24, 20, 16};
    sc.medium = scene::Medium{4.0, 0.0, 0.0, scene::Model::physical};
    Source source;
    source.strength.assign(sc.extents.sites(), 1.0f);
    source.share.assign(19, 1.0 / 18);
    source.share[0] = 0.0;
    const std::vector<double> dark(19, 0.0);
    const auto a = test::fluence_after(sc, 300, scene::Device::cpu(), scene::Storage::float32, &dark, &source);
    const auto b = test::fluence_after(sc, 300, scene::Device::cpu(), scene::Storage::float16, &dark, &source);
    double peak = 0.0;
    for (float v : a) peak = std::max(peak, double(v));
    // A population is about fluence / (18 mean |c|) = fluence / 23: past 65504 / 2^14.
    REQUIRE(peak / 23.0 * 16384.0 > 65504.0);
    bool finite = true;
    for (float v : b) finite = finite && std::isfinite(v);
    CHECK(finite);
    INFO("relative L2 difference " << relative_l2(b, a));
    CHECK(relative_l2(b, a) < 1e-3);
}

TEST_CASE("half: only the physical model's CPU kernels store half", "[half]") {
    scene::Scene sc;
    sc.extents = {8, 8, 8};
    sc.medium = scene::Medium{0.9, 0.1, 0.0, scene::Model::seed};
    const scene::KernelTable table = kernels::lbl_kernels();
    const auto kernel = table.make(scene::choose_kernel(sc, scene::BackendKind::cpu), sc, sc.medium,
                                   scene::Device::cpu());
    CHECK_THROWS_WITH(kernel->stepper(kernel->inflow(sc.sun, 0.1), nullptr, scene::Storage::float16),
                      Catch::Matchers::Contains("the physical model's kernels store half"));
    CHECK_THROWS_WITH(scene::parse_storage("bfloat16"), Catch::Matchers::Contains("expected float or half"));
}
