#pragma once
// What lbl-bench's files share: the counters, the timing, the volumes of the
// pruning benchmarks and what the main file hands the kernel benchmarks, which
// are compiled once per instruction set (lbl_bench_kernels.cpp).
#include <chrono>
#include <cstddef>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <omp.h>

#include <lbl/lattice.hpp>

namespace lbl_bench {

using Real = float;

/// A volume of the pruning benchmarks: its density field, the same with its block mask, and a
/// field of ones (a homogeneous medium that still reads a density buffer).
struct PruningVolume {
    lbl::DensityField<float> field;
    lbl::SparseDensity<float> sparse;
    lbl::DensityField<float> ones;

    explicit PruningVolume(lbl::DensityField<float> f)
        : field(std::move(f)),
          sparse(field),
          ones(field.extents(), std::vector<float>(field.extents().sites(), 1.0f)) {}
    PruningVolume(const PruningVolume&) = delete;
};

/// What the main file asks of one instruction set's kernel benchmarks.
struct Options {
    const char* isa = "";  ///< its token, in the names of the collide-only benchmarks
    bool everything = false;  ///< also the layouts, the SIMD-loop copy and the prunings (the chosen set)
    std::vector<long long> sizes;
    std::vector<int> threads;
    /// The pruning volumes by name; each made when its benchmark first runs.
    std::vector<std::pair<std::string, const PruningVolume& (*)()>> volumes;
};

inline void set_counters(benchmark::State& state, std::size_t sites, double bytes_per_site, int threads) {
    const double updates = static_cast<double>(sites) * static_cast<double>(state.iterations());
    state.counters["MLUPS"] = benchmark::Counter(updates * 1e-6, benchmark::Counter::kIsRate);
    state.counters["GB/s"] = benchmark::Counter(updates * bytes_per_site * 1e-9, benchmark::Counter::kIsRate);
    state.counters["threads"] = threads;
    state.counters["bytes_per_site"] = bytes_per_site;
}

inline double seconds_of(auto&& work) {
    const auto start = std::chrono::steady_clock::now();
    work();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Copies `count` values of a into b with all threads and the C library's memcpy (the STREAM copy).
inline void memcpy_buffer(const Real* a, Real* b, std::size_t count) {
    const long long chunks = 1024;
#pragma omp parallel for schedule(static)
    for (long long c = 0; c < chunks; ++c) {
        const std::size_t lo = count * c / chunks, hi = count * (c + 1) / chunks;
        std::memcpy(b + lo, a + lo, (hi - lo) * sizeof(Real));
    }
}

/// A STREAM-style copy benchmark: copy(a, b, count) over the bytes of one population buffer,
/// counted as read + write (state.range: n, threads).
template <class Copy>
void stream_copy(benchmark::State& state, Copy copy) {
    const long long n = state.range(0);
    const int threads = static_cast<int>(state.range(1));
    omp_set_num_threads(threads);
    const std::size_t count = static_cast<std::size_t>(n * n * n) * 19;
    lbl::Buffer<Real> a(count, Real(1)), b(count, Real(0));
    for (auto _ : state) {
        copy(a.data(), b.data(), count);
        benchmark::DoNotOptimize(b.data());
        benchmark::ClobberMemory();
        std::swap(a, b);
    }
    set_counters(state, static_cast<std::size_t>(n * n * n), 2.0 * 19 * sizeof(Real), threads);
}

}  // namespace lbl_bench

// One instruction set's kernel benchmarks (lbl_bench_kernels.cpp), registered with Google Benchmark.
extern "C" {
void lbl_bench_register_sse2(const lbl_bench::Options&);
void lbl_bench_register_avx2(const lbl_bench::Options&);
void lbl_bench_register_avx512(const lbl_bench::Options&);
void lbl_bench_register(const lbl_bench::Options&);  // a build for one instruction set
}
