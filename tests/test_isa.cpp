// The instruction set of the CPU kernels, chosen at run time: what is chosen, what is refused,
// and that every set this CPU runs lights a scene alike.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include <lbl/core/isa.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/kernel.hpp>

#include "scene_helpers.hpp"

using namespace lbl;

namespace {

/// LBL_ISA set for a scope, and restored.
class IsaEnvironment {
public:
    explicit IsaEnvironment(const char* value) {
        if (const char* old = std::getenv("LBL_ISA")) old_ = old;
        if (value) setenv("LBL_ISA", value, 1);
        else unsetenv("LBL_ISA");
    }
    ~IsaEnvironment() {
        if (old_) setenv("LBL_ISA", old_->c_str(), 1);
        else unsetenv("LBL_ISA");
    }
    IsaEnvironment(const IsaEnvironment&) = delete;
    IsaEnvironment& operator=(const IsaEnvironment&) = delete;

private:
    std::optional<std::string> old_;
};

}  // namespace

TEST_CASE("isa: the widest set the CPU runs is chosen unless one is asked for", "[isa]") {
    const IsaEnvironment unset(nullptr);
    const std::vector<cpu::Isa> all(cpu::x86_isas.begin(), cpu::x86_isas.end());
    const cpu::Isa best = cpu::choose_isa(all);
    CHECK(cpu::cpu_supports(best));
    for (cpu::Isa wider : cpu::x86_isas) {  // nothing wider than the choice runs here
        if (wider == best) break;
        CHECK_FALSE(cpu::cpu_supports(wider));
    }
    CHECK(cpu::cpu_supports(cpu::Isa::sse2));  // baseline x86-64
    CHECK(cpu::choose_isa(all, cpu::Isa::sse2) == cpu::Isa::sse2);
    CHECK(cpu::parse_isa("avx2") == cpu::Isa::avx2);
    CHECK_FALSE(cpu::parse_isa("avx").has_value());
    CHECK(cpu::float_lanes(cpu::Isa::avx512) == 16);
    // What was not built, or what this CPU cannot run, is refused with what there is.
    const std::vector<cpu::Isa> sse2_only{cpu::Isa::sse2};
    CHECK_THROWS_WITH(cpu::choose_isa(sse2_only, cpu::Isa::avx2),
                      Catch::Matchers::Contains("not built for avx2 (built: sse2)"));
    if (!cpu::cpu_supports(cpu::Isa::avx512))
        CHECK_THROWS_WITH(cpu::choose_isa(all, cpu::Isa::avx512), Catch::Matchers::Contains("this CPU cannot run avx512"));
}

TEST_CASE("isa: LBL_ISA picks the set, and a wrong one is an error that names it", "[isa]") {
    const scene::KernelTable table = kernels::lbl_kernels();
    REQUIRE_FALSE(table.cpu_isas().empty());
    {
        const IsaEnvironment env("sse2");
        const auto built = table.cpu_isas();
        if (std::find(built.begin(), built.end(), cpu::Isa::sse2) != built.end())
            CHECK(table.cpu_isa() == cpu::Isa::sse2);
        else CHECK_THROWS_WITH(table.cpu_isa(), Catch::Matchers::Contains("not built for sse2"));
    }
    {
        const IsaEnvironment env("avx3");
        CHECK_THROWS_WITH(table.cpu_isa(), Catch::Matchers::Contains("LBL_ISA=avx3: expected sse2, avx2 or avx512"));
        // The device's own choice comes first.
        CHECK(table.cpu_isa(scene::Device::cpu(table.cpu_isas().back())) == table.cpu_isas().back());
    }
}

TEST_CASE("isa: every instruction set this CPU runs lights a cloud alike", "[isa]") {
    // A physical forward-scattering cloud (HG product, exponentials, empty blocks) and the seed's
    // isotropic model with absorption (compensated sums): the sets with FMA agree to a few float
    // roundings (AVX-512 and AVX2 differ by 3e-7 in the physical model after 60 steps, measured on
    // Zen 5: xsimd's math differs by set), SSE2 (a multiply and an add for each FMA) within float
    // rounding.
    const scene::KernelTable table = kernels::lbl_kernels();
    std::vector<cpu::Isa> runs;
    for (cpu::Isa isa : table.cpu_isas())
        if (cpu::cpu_supports(isa)) runs.push_back(isa);
    REQUIRE(!runs.empty());
    for (const auto model : {scene::Model::physical, scene::Model::seed}) {
        scene::Scene sc;
        sc.extents = {37, 24, 20};  // rows that end in a partial batch of every width
        sc.density = scene::generate_cloud(scene::cumulus(sc.extents, 3));
        sc.medium = model == scene::Model::physical ? scene::Medium{0.999, 0.001, 0.85, model}
                                                    : scene::Medium{0.9, 0.1, 0.0, model};
        sc.sun = scene::Sun{{0.3, 0.2, -1}, 1.0};
        sc.sky = 0.1;
        const auto reference = test::fluence_after(sc, 60, scene::Device::cpu(runs.front()));
        double total = 0.0;
        for (float v : reference) total += v;
        REQUIRE(total > 0.0);
        for (cpu::Isa isa : runs) {
            INFO(cpu::token(runs.front()) << " against " << cpu::token(isa) << ", "
                                          << (model == scene::Model::physical ? "physical" : "seed") << " model");
            const auto other = test::fluence_after(sc, 60, scene::Device::cpu(isa));
            REQUIRE(other.size() == reference.size());
            double worst = 0.0;
            for (std::size_t s = 0; s < other.size(); ++s)
                worst = std::max(worst, std::abs(double(other[s]) - reference[s]) / std::max(1e-3, double(reference[s])));
            const bool both_fused = isa != cpu::Isa::sse2 && runs.front() != cpu::Isa::sse2;
            INFO("largest relative difference " << worst);
            if (both_fused) CHECK(worst < 2e-6);
            else CHECK(worst < 1e-4);
        }
    }
}
