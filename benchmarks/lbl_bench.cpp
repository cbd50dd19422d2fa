// Layout microbenchmarks of the CPU step and the GL step. The CPU kernel
// benchmarks (layouts, collide-only ceilings, prunings) are in
// lbl_bench_kernels.cpp, compiled once per instruction set: the layouts and
// prunings run on the set this CPU is given at run time (LBL_ISA picks
// another), the collide-only ceilings on every set it runs. Beside them here:
// the memcpy copy ceiling and the GL steps. The context names the CPU model
// and the instruction set.
//
//   lbl-bench [--smoke] [google benchmark flags, e.g. --benchmark_format=json]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <omp.h>

#include <lbl/core/isa.hpp>
#include <lbl/lattice.hpp>
#if LBL_WITH_OPENVDB
#include <lbl/io/openvdb.hpp>
#include <lbl/io/resample.hpp>
#endif
#if LBL_WITH_GL
#include <lbl/backend/gl/seed_texture.hpp>
#include <lbl/backend/gl/stream_collide.hpp>
#endif

#include "bench_common.hpp"

namespace {

using namespace lbl;
using lbl_bench::PruningVolume;
using lbl_bench::Real;
using lbl_bench::set_counters;

const collision::SeedIsotropic<D3Q19> isotropic({0.9, 0.1});
const collision::SeedAnisotropic<D3Q19> henyey_greenstein({0.9, 0.1}, phase::HenyeyGreenstein(0.8));

/// The CPU model as /proc/cpuinfo names it (empty where there is none).
std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0)
            if (const auto colon = line.find(':'); colon != std::string::npos) return line.substr(colon + 2);
    return "";
}

// The kernel benchmarks of each instruction set this program has.
using RegisterKernels = void (*)(const lbl_bench::Options&);
struct IsaBenchmarks {
    cpu::Isa isa;
    RegisterKernels add;
};
#if LBL_BENCH_DISPATCH
// The sets this build compiled them for (LBL_BENCH_ISAS), widest first.
constexpr IsaBenchmarks isa_benchmarks[] = {
#if LBL_BENCH_AVX512
    {cpu::Isa::avx512, &lbl_bench_register_avx512},
#endif
#if LBL_BENCH_AVX2
    {cpu::Isa::avx2, &lbl_bench_register_avx2},
#endif
#if LBL_BENCH_SSE2
    {cpu::Isa::sse2, &lbl_bench_register_sse2},
#endif
};
#else
constexpr std::array<IsaBenchmarks, 1> isa_benchmarks{{{cpu::this_file_isa, &lbl_bench_register}}};
#endif

// --- Leaving out what a scene does not need ------------------------------------------------------

bool smoke_run = false;

// The default cloud of lbl-cloud: the generated cumulus, 128^3, seed 1 (16^3 in a smoke run).
const PruningVolume& cloud_volume() {
    static const PruningVolume v([] {
        const long long n = smoke_run ? 16 : 128;
        return scene::generate_cloud(scene::cumulus(Extents{n, n, n}, 1));
    }());
    return v;
}

#if LBL_WITH_OPENVDB
const std::string smoke_path = std::string(LBL_SHARED_DATA) + "/smoke.vdb";

// smoke.vdb as stored (128 x 64 x 64, densities in [0, 1]); 16 x 8 x 8 in a smoke run.
const PruningVolume& smoke_volume() {
    static const PruningVolume v([] {
        io::GridVolume vol = io::read_vdb(smoke_path);
        vol.values = io::prepare_density(std::move(vol.values), vol.extents, false, smoke_path);
        if (!smoke_run) return DensityField<float>(vol.extents, std::move(vol.values));
        const Extents small = io::lattice_extents_for(vol.extents, 16);
        return DensityField<float>(small, io::resample(vol, small));
    }());
    return v;
}
#endif

#if LBL_WITH_GL
std::string gl_platform = "osmesa";

// A density field for the GL steps' medium.
DensityField<Real> cloud_density(Extents e) {
    std::vector<Real> v(e.sites());
    for (std::size_t s = 0; s < v.size(); ++s) v[s] = static_cast<Real>((s * 2654435761u % 1000) / 1000.0);
    return DensityField<Real>(e, std::move(v));
}

// A GL step (llvmpipe on a CPU-only machine): MLUPS and GB/s of the GPU part alone, timed to
// glFinish. make_solver(context, lattice, density) builds the compute or the seed's texture path.
template <class MakeSolver>
void gl_benchmark(benchmark::State& state, MakeSolver make_solver) {
    const long long n = state.range(0);
    const Extents e{n, n, n};
    Lattice<D3Q19, layout::SoA, Real> lattice(e, Boundaries::open());
    lattice.fill(Real(1) / 19);
    lattice.set_inflow(5, 1.0);
    const auto density = cloud_density(e);
    try {
        static const gl::Context context = gl::Context::create(gl_platform);
        state.SetLabel(context.renderer());
        auto gpu = make_solver(context, lattice, density);
        gpu->step(2);
        for (auto _ : state) state.SetIterationTime(gpu->step(2) / 2);
    } catch (const std::exception& e) {
        state.SkipWithError(e.what());
        return;
    }
    set_counters(state, e.sites(), (2.0 * 19 + 1) * sizeof(Real), 0);
}

// The generated compute step.
template <class L, class C>
void gl_step(benchmark::State& state, const C& collision) {
    gl_benchmark(state, [&](const gl::Context& context, const auto& lattice, const auto& density) {
        return std::make_unique<gl::Solver<L, C>>(context, collision, lattice, &density);
    });
}

// The seed's fragment-shader mapping: RGBA32F textures, four sites per texel.
template <class C>
void gl_texture_step(benchmark::State& state, const C& collision) {
    gl_benchmark(state, [&](const gl::Context& context, const auto& lattice, const auto& density) {
        return std::make_unique<gl::SeedTextureSolver<C>>(context, collision, lattice, density);
    });
}
#endif

}  // namespace

int main(int argc, char** argv) {
    bool smoke = false;
    std::vector<long long> gl_sizes{64};
    std::vector<char*> args;
    for (int i = 0; i < argc; ++i) {
        if (std::strcmp(argv[i], "--smoke") == 0) smoke = true;
#if LBL_WITH_GL
        else if (std::strncmp(argv[i], "--gl=", 5) == 0) gl_platform = argv[i] + 5;
        else if (std::strncmp(argv[i], "--gl-sizes=", 11) == 0) {
            gl_sizes.clear();
            for (const char* p = argv[i] + 11; *p;) {
                char* end = nullptr;
                gl_sizes.push_back(std::strtoll(p, &end, 10));
                if (end == p || gl_sizes.back() <= 0) {
                    std::fprintf(stderr, "lbl-bench: error: --gl-sizes wants positive sizes, e.g. 128,256\n");
                    return 2;
                }
                p = *end == ',' ? end + 1 : end;
            }
        }
#endif
        else
            args.push_back(argv[i]);
    }
    if (smoke) gl_sizes = {8};
    smoke_run = smoke;
    const std::vector<long long> sizes = smoke ? std::vector<long long>{8} : std::vector<long long>{64, 128};
    const int all = omp_get_num_procs();
    const std::vector<int> threads = all > 1 ? std::vector<int>{1, all} : std::vector<int>{1};

    // STREAM-style copy with the C library's memcpy.
    auto* copy = benchmark::RegisterBenchmark(
        "stream_copy", [](benchmark::State& s) { lbl_bench::stream_copy(s, lbl_bench::memcpy_buffer); });
    for (long long n : sizes)
        for (int t : threads) copy->Args({n, t});
    copy->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();

    // The CPU kernels: every benchmark on the instruction set this CPU is given, the collide-only
    // ceilings on each one it runs.
    std::vector<cpu::Isa> built;
    for (const auto& b : isa_benchmarks) built.push_back(b.isa);
    cpu::Isa chosen;
    try {
        chosen = cpu::choose_isa(built);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "lbl-bench: error: %s\n", e.what());
        return 2;
    }
    lbl_bench::Options options;
    options.sizes = sizes;
    options.threads = threads;
    options.volumes.emplace_back("cloud", cloud_volume);
#if LBL_WITH_OPENVDB
    if (std::filesystem::exists(smoke_path)) options.volumes.emplace_back("smoke", smoke_volume);
    else std::fprintf(stderr, "lbl-bench: %s not found: no prune/smoke benchmarks\n", smoke_path.c_str());
#else
    std::fprintf(stderr, "lbl-bench: built without OpenVDB: no prune/smoke benchmarks\n");
#endif
    for (const auto& b : isa_benchmarks) {
        if (!cpu::cpu_supports(b.isa)) continue;
        options.isa = cpu::token(b.isa).data();
        options.everything = b.isa == chosen;
        b.add(options);
    }
    benchmark::AddCustomContext("lbl_isa", cpu::describe(chosen));
    benchmark::AddCustomContext("cpu_model", cpu_model());
#if LBL_WITH_GL
    for (auto* b : {benchmark::RegisterBenchmark("gl_step/SoA/isotropic",
                                                 [](benchmark::State& s) { gl_step<layout::SoA>(s, isotropic); }),
                    benchmark::RegisterBenchmark(
                        "gl_step/SoA/hg", [](benchmark::State& s) { gl_step<layout::SoA>(s, henyey_greenstein); }),
                    benchmark::RegisterBenchmark("gl_step/AoS/isotropic",
                                                 [](benchmark::State& s) { gl_step<layout::AoS>(s, isotropic); }),
                    benchmark::RegisterBenchmark("gl_texture_step/isotropic",
                                                 [](benchmark::State& s) { gl_texture_step(s, isotropic); }),
                    benchmark::RegisterBenchmark("gl_texture_step/hg",
                                                 [](benchmark::State& s) { gl_texture_step(s, henyey_greenstein); })}) {
        for (long long n : gl_sizes) b->Args({n, 0});
        b->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->UseManualTime();
    }
#endif
    std::string min_time = "--benchmark_min_time=0.000001";
    if (smoke) args.push_back(min_time.data());
    int count = static_cast<int>(args.size());
    benchmark::Initialize(&count, args.data());
    if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
