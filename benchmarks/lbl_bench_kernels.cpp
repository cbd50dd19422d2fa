// The kernel benchmarks of lbl-bench for one instruction set: this file is
// compiled once per set the build dispatches over (LBL_BENCH_ISA names it,
// benchmarks/CMakeLists.txt), or once with the build's flags. cpu::simd here is
// that set's batch.
//
// Layouts: every layout x streaming pattern (two buffers, in place) x collision
// x {scalar, SIMD} x {1, all threads} at 64^3 and 128^3, beside two ceilings
// measured in the same run: the stream-only kernel (the same access pattern,
// no collision) and a STREAM-style copy of the same number of bytes.
// Counters: MLUPS (million site updates per second) and GB/s from the bytes a
// site update moves: 19 populations read and written, plus the density read
// (collisions) -- 2 * 19 * 4 + 4 = 156 bytes in float.
//
// collide_only/<collision>/<isa>: the site update alone, for every instruction set.
//
// prune/<volume>/<collision>/<pruning>: each kernel that leaves out what a scene
// does not need beside the full kernel it replaces (counter `gain`, full time
// over pruned time, both timed in the same iterations).
#include <array>
#include <string>
#include <type_traits>
#include <vector>

#include <lbl/collision/physical.hpp>
#include <lbl/scene/sun.hpp>

#include "bench_common.hpp"

#ifdef LBL_BENCH_ISA
#define LBL_BENCH_PASTE(a, b) a##b
#define LBL_BENCH_ENTRY(isa) LBL_BENCH_PASTE(lbl_bench_register_, isa)
#define LBL_BENCH_REGISTER LBL_BENCH_ENTRY(LBL_BENCH_ISA)
#else
#define LBL_BENCH_REGISTER lbl_bench_register
#endif

namespace {

using namespace lbl;
using lbl_bench::Real;
using lbl_bench::PruningVolume;
using lbl_bench::seconds_of;
using lbl_bench::set_counters;

// The collisions, made when first used: this file runs no code before main, since it may be built
// for an instruction set this CPU lacks.
const collision::SeedIsotropic<D3Q19>& isotropic() {
    static const collision::SeedIsotropic<D3Q19> c({0.9, 0.1});
    return c;
}
const collision::SeedAnisotropic<D3Q19>& henyey_greenstein() {
    static const collision::SeedAnisotropic<D3Q19> c({0.9, 0.1}, phase::HenyeyGreenstein(0.8));
    return c;
}
constexpr collision::Vacuum<D3Q19> vacuum{};
// The physical model of a natural cloud: albedo 0.999, forward-peaked, one voxel a mean free path.
const collision::Physical<phase::Isotropic, D3Q19>& physical_isotropic() {
    static const collision::Physical<phase::Isotropic, D3Q19> c({0.999, 0.001, 1.0});
    return c;
}
const collision::Physical<phase::HenyeyGreenstein, D3Q19>& physical_hg() {
    static const collision::Physical<phase::HenyeyGreenstein, D3Q19> c({0.999, 0.001, 1.0},
                                                                       phase::HenyeyGreenstein(0.85));
    return c;
}

DensityField<Real> cloud_density(Extents e) {
    std::vector<Real> v(e.sites());
    for (std::size_t s = 0; s < v.size(); ++s) v[s] = static_cast<Real>((s * 2654435761u % 1000) / 1000.0);
    return DensityField<Real>(e, std::move(v));
}

// Copies `count` values of a into b with all threads: SIMD loads and ordinary stores, as the kernels do.
void copy_buffer_loop(const Real* a, Real* b, std::size_t count) {
    const long long chunks = 1024;
#pragma omp parallel for schedule(static)
    for (long long c = 0; c < chunks; ++c) {
        const std::size_t lo = count * c / chunks, hi = count * (c + 1) / chunks;
        using V = xsimd::batch<Real>;
        std::size_t k = lo;
        for (; k + V::size <= hi; k += V::size) V::load_unaligned(a + k).store_unaligned(b + k);
        for (; k < hi; ++k) b[k] = a[k];
    }
}

// Two steps of the kernel per iteration (a whole even-odd cycle of in-place streaming), timed
// alone; beside them, on the same lattice and threads, two steps of the stream-only kernel
// (same layout, pattern and code) and two copies of the same bytes, so that the ratios to
// both ceilings come from the same moments of a shared, noisy machine. Times are per step.
template <class Exec, class L, class S, class C, class T = Real>
void step(benchmark::State& state, const C& collision, bool with_density) {
    const long long n = state.range(0);
    const int threads = static_cast<int>(state.range(1));
    omp_set_num_threads(threads);
    const Extents e{n, n, n};
    Lattice<D3Q19, L, T, S> lattice(e, Boundaries::open());
    lattice.fill(T(Real(1) / 19));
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
                    for (int k = 0; k < 2; ++k) lbl_bench::memcpy_buffer(a.data(), b.data(), copy_count);
                }) /
                2;
        benchmark::DoNotOptimize(b.data());
    }
    // The density is read as float whatever the populations are stored in; a collision that leaves
    // the rest direction out moves 18 populations.
    const int moving = leaves_rest_out<C> ? 18 : 19;
    const double bytes = 2.0 * moving * sizeof(T) + (with_density ? sizeof(Real) : 0);
    set_counters(state, e.sites(), bytes, threads);
    // Ratios of effective bandwidth: kernel bytes per kernel time over ceiling bytes per ceiling time.
    state.counters["vs_stream_only"] = (bytes / kernel) / (2.0 * 19 * sizeof(T) / stream);
    state.counters["vs_copy"] = (bytes / kernel) / (2.0 * 19 * sizeof(Real) / copy);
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

// A layout and streaming pattern's benchmarks, its populations stored in T.
template <class L, class S, class T = Real>
void register_layout(const std::string& layout, const std::vector<long long>& sizes, const std::vector<int>& threads) {
    auto add = [&](const std::string& name, auto fn) {
        auto* b = benchmark::RegisterBenchmark(name.c_str(), fn);
        for (long long n : sizes)
            for (int t : threads) b->Args({n, t});
        b->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->UseManualTime();
    };
    add("stream_only/" + layout + "/simd", [](benchmark::State& s) { step<cpu::simd, L, S, decltype(vacuum), T>(s, vacuum, false); });
    add("stream_only/" + layout + "/scalar",
        [](benchmark::State& s) { step<cpu::scalar, L, S, decltype(vacuum), T>(s, vacuum, false); });
    using Iso = collision::SeedIsotropic<D3Q19>;
    using HG = collision::SeedAnisotropic<D3Q19>;
    add("step/" + layout + "/isotropic/simd", [](benchmark::State& s) { step<cpu::simd, L, S, Iso, T>(s, isotropic(), true); });
    add("step/" + layout + "/isotropic/scalar",
        [](benchmark::State& s) { step<cpu::scalar, L, S, Iso, T>(s, isotropic(), true); });
    add("step/" + layout + "/hg/simd", [](benchmark::State& s) { step<cpu::simd, L, S, HG, T>(s, henyey_greenstein(), true); });
    add("step/" + layout + "/hg/scalar",
        [](benchmark::State& s) { step<cpu::scalar, L, S, HG, T>(s, henyey_greenstein(), true); });
    if constexpr (std::is_same_v<S, streaming::in_place> && std::is_same_v<L, layout::SoA>) {
        // The lighting's kernels: the physical model of a natural cloud (albedo 0.999, HG 0.85).
        using PhysicalIso = collision::Physical<phase::Isotropic, D3Q19>;
        using PhysicalHG = collision::Physical<phase::HenyeyGreenstein, D3Q19>;
        add("step/" + layout + "/physical_isotropic/simd",
            [](benchmark::State& s) { step<cpu::simd, L, S, PhysicalIso, T>(s, physical_isotropic(), true); });
        add("step/" + layout + "/physical_hg/simd",
            [](benchmark::State& s) { step<cpu::simd, L, S, PhysicalHG, T>(s, physical_hg(), true); });
    }
}

}  // namespace

extern "C" void LBL_BENCH_REGISTER(const lbl_bench::Options& o) {
    const std::string isa = o.isa;
    for (auto* b : {benchmark::RegisterBenchmark(("collide_only/isotropic/" + isa).c_str(),
                                                 [](benchmark::State& s) { collide_only<cpu::simd>(s, isotropic()); }),
                    benchmark::RegisterBenchmark(("collide_only/hg/" + isa).c_str(),
                                                 [](benchmark::State& s) { collide_only<cpu::simd>(s, henyey_greenstein()); }),
                    benchmark::RegisterBenchmark(
                        ("collide_only/physical_isotropic/" + isa).c_str(),
                        [](benchmark::State& s) { collide_only<cpu::simd>(s, physical_isotropic()); }),
                    benchmark::RegisterBenchmark(("collide_only/physical_hg/" + isa).c_str(),
                                                 [](benchmark::State& s) { collide_only<cpu::simd>(s, physical_hg()); })})
        b->Unit(benchmark::kMillisecond);
    if (!o.everything) return;
    for (auto* b :
         {benchmark::RegisterBenchmark("collide_only/isotropic/scalar",
                                       [](benchmark::State& s) { collide_only<cpu::scalar>(s, isotropic()); }),
          benchmark::RegisterBenchmark("collide_only/hg/scalar",
                                       [](benchmark::State& s) { collide_only<cpu::scalar>(s, henyey_greenstein()); })})
        b->Unit(benchmark::kMillisecond);
    // STREAM-style copy with SIMD loads and ordinary stores, as the kernels do.
    auto* copy = benchmark::RegisterBenchmark(
        "stream_copy_loop", [](benchmark::State& s) { lbl_bench::stream_copy(s, copy_buffer_loop); });
    for (long long n : o.sizes)
        for (int t : o.threads) copy->Args({n, t});
    copy->ArgNames({"n", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
    using AoSoA = layout::AoSoA<lanes<xsimd::batch<Real>>>;
    register_layout<layout::SoA, streaming::two_buffer>("SoA", o.sizes, o.threads);
    register_layout<layout::AoS, streaming::two_buffer>("AoS", o.sizes, o.threads);
    register_layout<AoSoA, streaming::two_buffer>("AoSoA", o.sizes, o.threads);
    register_layout<layout::SoA, streaming::in_place>("SoA-AA", o.sizes, o.threads);
    register_layout<layout::AoS, streaming::in_place>("AoS-AA", o.sizes, o.threads);
    register_layout<AoSoA, streaming::in_place>("AoSoA-AA", o.sizes, o.threads);
    // Half storage (core/half.hpp): half the bytes, the same arithmetic in float.
    register_layout<layout::SoA, streaming::in_place, half>("SoA-AA-half", o.sizes, o.threads);
    for (const auto& [name, volume] : o.volumes) register_pruning(name, volume);
}
