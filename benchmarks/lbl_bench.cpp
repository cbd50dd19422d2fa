// Layout microbenchmarks of the CPU step: every layout x streaming pattern
// (two buffers, in place) x collision x {scalar, SIMD} x {1, all threads}
// at 64^3 and 128^3, beside two ceilings
// measured in the same run: the stream-only kernel (the same access pattern,
// no collision) and a STREAM-style copy of the same number of bytes.
//
// Counters: MLUPS (million site updates per second) and GB/s from the bytes a
// site update moves: 19 populations read and written, plus the density read
// (collisions) -- 2 * 19 * 4 + 4 = 156 bytes in float.
//
// prune/<volume>/<collision>/<pruning>: each kernel that leaves out what a scene
// does not need beside the full kernel it replaces (counter `gain`, full time
// over pruned time, both timed in the same iterations), on the default cloud
// and on smoke.vdb.
//
//   lbl-bench [--smoke] [google benchmark flags, e.g. --benchmark_format=json]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <omp.h>

#include <lbl/lattice.hpp>
#include <lbl/scene/sun.hpp>
#if LBL_WITH_OPENVDB
#include <lbl/io/openvdb.hpp>
#include <lbl/io/resample.hpp>
#endif
#if LBL_WITH_GL
#include <lbl/backend/gl/seed_texture.hpp>
#include <lbl/backend/gl/stream_collide.hpp>
#endif

namespace {

using namespace lbl;
using Real = float;

const collision::SeedIsotropic<D3Q19> isotropic({0.9, 0.1});
const collision::SeedAnisotropic<D3Q19> henyey_greenstein({0.9, 0.1}, phase::HenyeyGreenstein(0.8));
const collision::Vacuum<D3Q19> vacuum{};

DensityField<Real> cloud_density(Extents e) {
    std::vector<Real> v(e.sites());
    for (std::size_t s = 0; s < v.size(); ++s) v[s] = static_cast<Real>((s * 2654435761u % 1000) / 1000.0);
    return DensityField<Real>(e, std::move(v));
}

void set_counters(benchmark::State& state, std::size_t sites, double bytes_per_site, int threads) {
    const double updates = static_cast<double>(sites) * static_cast<double>(state.iterations());
    state.counters["MLUPS"] = benchmark::Counter(updates * 1e-6, benchmark::Counter::kIsRate);
    state.counters["GB/s"] = benchmark::Counter(updates * bytes_per_site * 1e-9, benchmark::Counter::kIsRate);
    state.counters["threads"] = threads;
    state.counters["bytes_per_site"] = bytes_per_site;
}

// Copies `count` values of a into b with all threads (the STREAM copy kernel).
template <bool library>
void copy_buffer(const Real* a, Real* b, std::size_t count) {
    const long long chunks = 1024;
#pragma omp parallel for schedule(static)
    for (long long c = 0; c < chunks; ++c) {
        const std::size_t lo = count * c / chunks, hi = count * (c + 1) / chunks;
        if constexpr (library) {
            std::memcpy(b + lo, a + lo, (hi - lo) * sizeof(Real));
        } else {
            using V = xsimd::batch<Real>;
            std::size_t k = lo;
            for (; k + V::size <= hi; k += V::size) V::load_unaligned(a + k).store_unaligned(b + k);
            for (; k < hi; ++k) b[k] = a[k];
        }
    }
}

double seconds_of(auto&& work) {
    const auto start = std::chrono::steady_clock::now();
    work();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Two steps of the kernel per iteration (a whole even-odd cycle of in-place streaming), timed
// alone; beside them, on the same lattice and threads, two steps of the stream-only kernel
// (same layout, pattern and code) and two copies of the same bytes, so that the ratios to
// both ceilings come from the same moments of a shared, noisy machine. Times are per step.
template <class Exec, class L, class S, class C>
void step(benchmark::State& state, const C& collision, bool with_density) {
    const long long n = state.range(0);
    const int threads = static_cast<int>(state.range(1));
    omp_set_num_threads(threads);
    const Extents e{n, n, n};
    Lattice<D3Q19, L, Real, S> lattice(e, Boundaries::open());
    lattice.fill(Real(1) / 19);
    lattice.set_inflow(5, 1.0);
    const auto density = cloud_density(e);
    const std::size_t copy_count = e.sites() * 19;
    Buffer<Real> a(copy_count, Real(1)), b(copy_count, Real(0));
    double kernel = 0.0, stream = 0.0, copy = 0.0;
    for (auto _ : state) {
        const double t = seconds_of([&] {
                             for (int k = 0; k < 2; ++k) {
                                 if (with_density) cpu::stream_collide<Exec>(lattice, collision, density);
                                 else cpu::stream_collide<Exec>(lattice, collision);
                             }
                             benchmark::ClobberMemory();
                         }) /
                         2;
        state.SetIterationTime(t);
        kernel += t;
        stream += seconds_of([&] {
                      for (int k = 0; k < 2; ++k) cpu::stream_collide<Exec>(lattice, vacuum);
                  }) /
                  2;
        copy += seconds_of([&] {
                    for (int k = 0; k < 2; ++k) copy_buffer<true>(a.data(), b.data(), copy_count);
                }) /
                2;
        benchmark::DoNotOptimize(b.data());
    }
    const double bytes = (2.0 * 19 + (with_density ? 1 : 0)) * sizeof(Real);
    set_counters(state, e.sites(), bytes, threads);
    // Ratios of effective bandwidth: kernel bytes per kernel time over ceiling bytes per ceiling time.
    state.counters["vs_stream_only"] = (bytes / kernel) / (2.0 * 19 * sizeof(Real) / stream);
    state.counters["vs_copy"] = (bytes / kernel) / (2.0 * 19 * sizeof(Real) / copy);
}

// STREAM-style copy: b = a over the bytes of one population buffer, counted as read + write.
// `memcpy` (the C library's) or `loop` (SIMD loads and ordinary stores, as the kernels do).
template <bool library>
void stream_copy(benchmark::State& state) {
    const long long n = state.range(0);
    const int threads = static_cast<int>(state.range(1));
    omp_set_num_threads(threads);
    const std::size_t count = static_cast<std::size_t>(n * n * n) * 19;
    Buffer<Real> a(count, Real(1)), b(count, Real(0));
    for (auto _ : state) {
        copy_buffer<library>(a.data(), b.data(), count);
        benchmark::DoNotOptimize(b.data());
        benchmark::ClobberMemory();
        std::swap(a, b);
    }
    set_counters(state, static_cast<std::size_t>(n * n * n), 2.0 * 19 * sizeof(Real), threads);
}

// The site update alone, on values held in registers: the compute ceiling of a collision
// (MLUPS per thread; no memory traffic), to tell a compute-bound kernel from a memory-bound one.
template <class Exec, class C>
void collide_only(benchmark::State& state, const C& collision) {
    using V = typename Exec::template value<Real>;
    std::array<V, 19> f;
    for (int i = 0; i < 19; ++i) f[i] = V(Real(0.05) * Real(i + 1));
    const V density(Real(0.7));
    const long long groups = 1 << 16;
    for (auto _ : state) {
        for (long long g = 0; g < groups; ++g) {
            collision.collide(f, density);
            benchmark::DoNotOptimize(f);
        }
    }
    state.counters["MLUPS"] = benchmark::Counter(static_cast<double>(state.iterations()) * groups * lanes<V> * 1e-6,
                                                 benchmark::Counter::kIsRate);
}

// --- Leaving out what a scene does not need ------------------------------------------------------

// A volume of the pruning benchmarks: its density field, the same with its block mask, and a
// field of ones (a homogeneous medium that still reads a density buffer).
struct PruningVolume {
    DensityField<float> field;
    SparseDensity<float> sparse;
    DensityField<float> ones;

    explicit PruningVolume(DensityField<float> f)
        : field(std::move(f)),
          sparse(field),
          ones(field.extents(), std::vector<float>(field.extents().sites(), 1.0f)) {}
    PruningVolume(const PruningVolume&) = delete;
};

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

// The full kernel and a pruned one, two in-place steps each per iteration on lattices of their
// own (SoA, SIMD, all threads: the CPU lighting backend), lit by the sun and sky and started with
// no rest population. Manual time and MLUPS are the pruned kernel's; `gain` is full time over
// pruned time, `MLUPS_full` the full kernel's rate.
template <class Full, class FullDensity, class Pruned, class PrunedDensity>
void pruning(benchmark::State& state, const PruningVolume& volume, const Full& full, const FullDensity& full_density,
             const Pruned& pruned, const PrunedDensity& pruned_density) {
    const int threads = omp_get_num_procs();
    omp_set_num_threads(threads);
    const Extents e = volume.field.extents();
    using Lat = Lattice<D3Q19, layout::SoA, Real, streaming::in_place>;
    Lat a(e, Boundaries::open()), b(e, Boundaries::open());
    const auto inflow = scene::sun_and_sky_inflow<D3Q19>(scene::Sun{{0.3, 0.2, -1}, 1}, 0.15);
    for (Lat* lattice : {&a, &b})
        for (int i = 0; i < 19; ++i) lattice->set_inflow(i, inflow[i]);
    double full_time = 0.0, pruned_time = 0.0;
    for (auto _ : state) {
        const double t = seconds_of([&] {
                             for (int k = 0; k < 2; ++k) cpu::stream_collide(b, pruned, pruned_density);
                         }) /
                         2;
        state.SetIterationTime(t);
        pruned_time += t;
        full_time += seconds_of([&] {
                         for (int k = 0; k < 2; ++k) cpu::stream_collide(a, full, full_density);
                     }) /
                     2;
    }
    const int moving = leaves_rest_out<Pruned> ? 18 : 19;
    const bool reads_density = !std::is_same_v<PrunedDensity, UniformDensity>;
    set_counters(state, e.sites(), (2.0 * moving + (reads_density ? 1 : 0)) * sizeof(Real), threads);
    state.counters["gain"] = full_time / pruned_time;
    state.counters["MLUPS_full"] = double(e.sites()) * double(state.iterations()) / full_time * 1e-6;
    state.counters["empty_blocks"] = volume.sparse.mask().empty_fraction();
    state.SetLabel(std::to_string(e.nx) + "x" + std::to_string(e.ny) + "x" + std::to_string(e.nz));
}

// The prunings of one volume: each beside its full kernel, for the isotropic and the HG collision.
void register_pruning(const std::string& name, const PruningVolume& (*volume)()) {
    using D = D3Q19;
    using collision::non_absorbing;
    using HG = phase::HenyeyGreenstein;
    static const ScatteringCoefficients absorbs{0.9, 0.1}, conserves{0.9, 0.0};
    static const collision::SeedIsotropic<D> iso(absorbs);
    static const collision::SeedIsotropic<D> iso_conserving(conserves);
    static const collision::SeedIsotropic<D, non_absorbing> iso_no_absorption(conserves);
    static const collision::SeedAnisotropic<D> hg(absorbs, HG(0.8));
    static const collision::SeedAnisotropic<D> hg_isotropic(absorbs, HG(0.0));
    static const collision::SeedAnisotropic<D> hg_isotropic_conserving(conserves, HG(0.0));
    static const collision::SeedAnisotropic<D> hg_conserving(conserves, HG(0.8));
    static const collision::SeedAnisotropic<D, HG, non_absorbing> hg_no_absorption(conserves, HG(0.8));
    auto add = [&](const std::string& family, auto fn) {
        benchmark::RegisterBenchmark(("prune/" + name + "/" + family).c_str(),
                                     [volume, fn](benchmark::State& s) { fn(s, volume()); })
            ->Unit(benchmark::kMillisecond)
            ->UseManualTime();
    };
    using V = const PruningVolume&;
    // The isotropic O(q) update in place of the O(q^2) product with an isotropic phase.
    add("iso/isotropic", [](benchmark::State& s, V v) { pruning(s, v, hg_isotropic, v.field, iso, v.field); });
    // No density buffer: a homogeneous medium read as a field of ones, and as UniformDensity.
    add("iso/homogeneous", [](benchmark::State& s, V v) { pruning(s, v, iso, v.ones, iso, UniformDensity{}); });
    add("hg/homogeneous", [](benchmark::State& s, V v) { pruning(s, v, hg, v.ones, hg, UniformDensity{}); });
    // sigma_a = 0: the rest direction left out.
    add("iso/no_absorption",
        [](benchmark::State& s, V v) { pruning(s, v, iso_conserving, v.field, iso_no_absorption, v.field); });
    add("hg/no_absorption",
        [](benchmark::State& s, V v) { pruning(s, v, hg_conserving, v.field, hg_no_absorption, v.field); });
    // Empty blocks only stream.
    add("iso/empty_blocks", [](benchmark::State& s, V v) { pruning(s, v, iso, v.field, iso, v.sparse); });
    add("hg/empty_blocks", [](benchmark::State& s, V v) { pruning(s, v, hg, v.field, hg, v.sparse); });
    // What lighting a non-absorbing volume picks, against the full kernel (for g = 0: the product).
    add("iso/all",
        [](benchmark::State& s, V v) { pruning(s, v, hg_isotropic_conserving, v.field, iso_no_absorption, v.sparse); });
    add("hg/all", [](benchmark::State& s, V v) { pruning(s, v, hg_conserving, v.field, hg_no_absorption, v.sparse); });
}

#if LBL_WITH_GL
std::string gl_platform = "osmesa";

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

template <class L, class S>
void register_layout(const std::string& layout, const std::vector<long long>& sizes, const std::vector<int>& threads) {
    auto add = [&](const std::string& name, auto fn) {
        auto* b = benchmark::RegisterBenchmark(name.c_str(), fn);
        for (long long n : sizes)
            for (int t : threads) b->Args({n, t});
        b->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->UseManualTime();
    };
    add("stream_only/" + layout + "/simd", [](benchmark::State& s) { step<cpu::simd, L, S>(s, vacuum, false); });
    add("stream_only/" + layout + "/scalar", [](benchmark::State& s) { step<cpu::scalar, L, S>(s, vacuum, false); });
    add("step/" + layout + "/isotropic/simd", [](benchmark::State& s) { step<cpu::simd, L, S>(s, isotropic, true); });
    add("step/" + layout + "/isotropic/scalar",
        [](benchmark::State& s) { step<cpu::scalar, L, S>(s, isotropic, true); });
    add("step/" + layout + "/hg/simd", [](benchmark::State& s) { step<cpu::simd, L, S>(s, henyey_greenstein, true); });
    add("step/" + layout + "/hg/scalar",
        [](benchmark::State& s) { step<cpu::scalar, L, S>(s, henyey_greenstein, true); });
}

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

    using Fn = void (*)(benchmark::State&);
    for (auto [name, fn] : {std::pair<const char*, Fn>{"stream_copy", stream_copy<true>},
                            std::pair<const char*, Fn>{"stream_copy_loop", stream_copy<false>}}) {
        auto* copy = benchmark::RegisterBenchmark(name, fn);
        for (long long n : sizes)
            for (int t : threads) copy->Args({n, t});
        copy->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
    }
    for (auto* b :
         {benchmark::RegisterBenchmark("collide_only/isotropic/simd",
                                       [](benchmark::State& s) { collide_only<cpu::simd>(s, isotropic); }),
          benchmark::RegisterBenchmark("collide_only/isotropic/scalar",
                                       [](benchmark::State& s) { collide_only<cpu::scalar>(s, isotropic); }),
          benchmark::RegisterBenchmark("collide_only/hg/simd",
                                       [](benchmark::State& s) { collide_only<cpu::simd>(s, henyey_greenstein); }),
          benchmark::RegisterBenchmark("collide_only/hg/scalar",
                                       [](benchmark::State& s) { collide_only<cpu::scalar>(s, henyey_greenstein); })})
        b->Unit(benchmark::kMillisecond);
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
    using AoSoA = layout::AoSoA<lanes<xsimd::batch<Real>>>;
    register_layout<layout::SoA, streaming::two_buffer>("SoA", sizes, threads);
    register_layout<layout::AoS, streaming::two_buffer>("AoS", sizes, threads);
    register_layout<AoSoA, streaming::two_buffer>("AoSoA", sizes, threads);
    register_layout<layout::SoA, streaming::in_place>("SoA-AA", sizes, threads);
    register_layout<layout::AoS, streaming::in_place>("AoS-AA", sizes, threads);
    register_layout<AoSoA, streaming::in_place>("AoSoA-AA", sizes, threads);

    register_pruning("cloud", cloud_volume);
#if LBL_WITH_OPENVDB
    if (std::filesystem::exists(smoke_path)) register_pruning("smoke", smoke_volume);
    else std::fprintf(stderr, "lbl-bench: %s not found: no prune/smoke benchmarks\n", smoke_path.c_str());
#else
    std::fprintf(stderr, "lbl-bench: built without OpenVDB: no prune/smoke benchmarks\n");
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
