#pragma once
// The instruction sets the CPU kernels are built for, and the choice among
// them at run time. A kernel library built with LBL_SIMD_ARCH=dispatch holds
// every CPU stepper once per instruction set it was built for (LBL_ISAS: the
// build machine's widest and sse2, or all of sse2, avx2 with FMA and avx512);
// the widest one the CPU runs is taken, unless LBL_ISA (or scene::Device::isa)
// names another. A program built for one target has that one alone.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdlib>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace lbl::cpu {

/// An instruction set of the CPU kernels; `other` is a non-x86 target's own (xsimd's default).
enum class Isa { sse2, avx2, avx512, other };

/// Widest first: the order of preference.
inline constexpr std::array<Isa, 3> x86_isas{Isa::avx512, Isa::avx2, Isa::sse2};

constexpr std::string_view token(Isa isa) {
    switch (isa) {
        case Isa::sse2: return "sse2";
        case Isa::avx2: return "avx2";
        case Isa::avx512: return "avx512";
        case Isa::other: return "native";
    }
    return "?";
}

/// Floats in one SIMD batch.
constexpr int float_lanes(Isa isa) {
    switch (isa) {
        case Isa::sse2: return 4;
        case Isa::avx2: return 8;
        case Isa::avx512: return 16;
        case Isa::other: return 0;
    }
    return 0;
}

/// "avx2 (AVX2 + FMA, 8 floats a batch)".
inline std::string describe(Isa isa) {
    switch (isa) {
        case Isa::sse2: return "sse2 (SSE2, 4 floats a batch)";
        case Isa::avx2: return "avx2 (AVX2 + FMA, 8 floats a batch)";
        case Isa::avx512: return "avx512 (AVX-512 F/CD/BW/DQ/VL, 16 floats a batch)";
        case Isa::other: return "native (this target's SIMD)";
    }
    return "?";
}

inline std::optional<Isa> parse_isa(std::string_view s) {
    for (Isa isa : {Isa::sse2, Isa::avx2, Isa::avx512})
        if (s == token(isa)) return isa;
    return std::nullopt;
}

/// The instruction set of this file's compile flags: what cpu::simd batches use here.
/// (A constant of internal linkage: files built for different targets each have their own.)
#if defined(__AVX512F__) && defined(__AVX512CD__) && defined(__AVX512BW__) && defined(__AVX512DQ__) && \
    defined(__AVX512VL__)
constexpr Isa this_file_isa = Isa::avx512;
#elif defined(__AVX2__) && defined(__FMA__)
constexpr Isa this_file_isa = Isa::avx2;
#elif defined(__SSE2__)
constexpr Isa this_file_isa = Isa::sse2;
#else
constexpr Isa this_file_isa = Isa::other;
#endif

#ifndef LBL_CPU_DISPATCH
#define LBL_CPU_DISPATCH 0
#endif
// The wide sets a dispatching kernel library holds beside sse2 (lbl_add_kernels defines both).
#ifndef LBL_CPU_DISPATCH_AVX2
#define LBL_CPU_DISPATCH_AVX2 1
#endif
#ifndef LBL_CPU_DISPATCH_AVX512
#define LBL_CPU_DISPATCH_AVX512 1
#endif
inline constexpr bool dispatch_has_avx2 = LBL_CPU_DISPATCH_AVX2 != 0;
inline constexpr bool dispatch_has_avx512 = LBL_CPU_DISPATCH_AVX512 != 0;

/// The instruction sets of a dispatching kernel library's steppers, widest first.
inline constexpr auto dispatch_isas = [] {
    std::array<Isa, 1 + int(dispatch_has_avx2) + int(dispatch_has_avx512)> isas{};
    std::size_t n = 0;
    if (dispatch_has_avx512) isas[n++] = Isa::avx512;
    if (dispatch_has_avx2) isas[n++] = Isa::avx2;
    isas[n] = Isa::sse2;
    return isas;
}();

/// The instruction set of a dispatching kernel library's sweepers, which lbl_add_kernels chooses
/// (LBL_CPU_DISPATCH_SWEEPER) and builds them for; a CPU whose set is wider than SSE2 sweeps with it.
#ifdef LBL_CPU_DISPATCH_SWEEPER
inline constexpr Isa dispatch_sweeper_isa = Isa::LBL_CPU_DISPATCH_SWEEPER;
#else
inline constexpr Isa dispatch_sweeper_isa = Isa::sse2;  // no dispatching library here
#endif

/// The instruction sets of the CPU steppers of this file's kernels: those of a kernel library built
/// with LBL_SIMD_ARCH=dispatch (LBL_CPU_DISPATCH=1) in its files, else this file's.
constexpr std::span<const Isa> kernel_isas =
    LBL_CPU_DISPATCH ? std::span<const Isa>(dispatch_isas) : std::span<const Isa>(&this_file_isa, 1);

/// "avx512, sse2": a list of instruction sets as the messages and summaries give it.
inline std::string isa_list(std::span<const Isa> isas) {
    std::string s;
    for (Isa isa : isas) s += (s.empty() ? "" : ", ") + std::string(token(isa));
    return s.empty() ? std::string("none") : s;
}

/// "avx2 (AVX2 + FMA, 8 floats a batch; built: avx512, avx2, sse2)": the set chosen among those built.
inline std::string describe(Isa isa, std::span<const Isa> built) {
    std::string s = describe(isa);
    s.pop_back();
    return s + "; built: " + isa_list(built) + ")";
}

/// Whether this CPU (and its operating system, which must save the wide registers) runs isa.
inline bool cpu_supports(Isa isa) {
#if defined(__x86_64__) || defined(__i386__)
    switch (isa) {
        case Isa::sse2: return __builtin_cpu_supports("sse2");
        case Isa::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
        case Isa::avx512:
            return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
                   __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
                   __builtin_cpu_supports("avx512vl");
        case Isa::other: return false;
    }
    return false;
#else
    return isa == Isa::other;
#endif
}

/// The instruction set to run, among those `built`: `requested`, else the environment's LBL_ISA,
/// else the widest the CPU supports. A request that names no instruction set, one not built or one
/// this CPU cannot run is an error that says which it has.
inline Isa choose_isa(std::span<const Isa> built, std::optional<Isa> requested = std::nullopt) {
    auto list = [&](auto&& keep) {
        std::vector<Isa> kept;
        for (Isa isa : built)
            if (keep(isa)) kept.push_back(isa);
        return isa_list(kept);
    };
    const auto runs = [](Isa isa) { return cpu_supports(isa); };
    const auto any = [](Isa) { return true; };
    if (!requested)
        if (const char* env = std::getenv("LBL_ISA"); env && *env) {
            requested = parse_isa(env);
            if (!requested)
                throw std::invalid_argument("LBL_ISA=" + std::string(env) + ": expected sse2, avx2 or avx512");
        }
    if (requested) {
        if (std::find(built.begin(), built.end(), *requested) == built.end())
            throw std::invalid_argument("the CPU kernels of this program are not built for " +
                                        std::string(token(*requested)) + " (built: " + list(any) + ")");
        if (!cpu_supports(*requested))
            throw std::invalid_argument("this CPU cannot run " + std::string(token(*requested)) +
                                        " (it runs: " + list(runs) + ")");
        return *requested;
    }
    for (Isa isa : built)  // built lists the widest first
        if (cpu_supports(isa)) return isa;
    throw std::invalid_argument("this CPU runs none of the instruction sets the CPU kernels are built for (" +
                                list(any) + ")");
}

}  // namespace lbl::cpu
