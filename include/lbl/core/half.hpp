#pragma once
// IEEE 754 binary16 as a storage type: 1 sign, 5 exponent, 10 fraction bits
// (11 bits of precision, normal numbers from 6.1e-5 to 65504, subnormals down
// to 6.0e-8). Arithmetic is never done in it: a half converts to float to be
// computed with and back, rounding to nearest even, which is what F16C's
// vcvtps2ph and AVX-512's conversions do. Files built without F16C convert in
// software, bit for bit the same.
#include <bit>
#include <concepts>
#include <cstdint>
#include <cstring>

#if defined(__F16C__)
#include <immintrin.h>
#endif

namespace lbl {

class half {
public:
    half() = default;
    /// The nearest half (ties to even); beyond 65504 it is infinite, NaN stays NaN.
    template <class T>
    requires std::is_arithmetic_v<T>
    constexpr half(T value) : bits_(from_float(static_cast<float>(value))) {}  // NOLINT: a storage type
    constexpr operator float() const { return to_float(bits_); }             // NOLINT

    [[nodiscard]] constexpr std::uint16_t bits() const { return bits_; }
    static constexpr half from_bits(std::uint16_t b) {
        half h;
        h.bits_ = b;
        return h;
    }

    static constexpr std::uint16_t from_float(float f) {
#if defined(__F16C__)
        if (!std::is_constant_evaluated()) return static_cast<std::uint16_t>(_cvtss_sh(f, _MM_FROUND_TO_NEAREST_INT));
#endif
        const std::uint32_t x = std::bit_cast<std::uint32_t>(f);
        const std::uint32_t sign = (x >> 16) & 0x8000u;
        const std::uint32_t magnitude = x & 0x7fffffffu;
        if (magnitude >= 0x7f800000u)  // inf or NaN (a quiet NaN keeps its top fraction bits)
            return static_cast<std::uint16_t>(sign | 0x7c00u | (magnitude > 0x7f800000u ? 0x200u | ((magnitude >> 13) & 0x3ffu) : 0u));
        if (magnitude >= 0x477ff000u) return static_cast<std::uint16_t>(sign | 0x7c00u);  // rounds past 65504
        if (magnitude >= 0x38800000u) {  // a normal half: drop 13 fraction bits, ties to even
            const std::uint32_t rounded = magnitude + 0xfffu + ((magnitude >> 13) & 1u);
            return static_cast<std::uint16_t>(sign | ((rounded - 0x38000000u) >> 13));
        }
        if (magnitude < 0x33000000u) return static_cast<std::uint16_t>(sign);  // below half the least subnormal
        // A subnormal half: the fraction with its hidden bit, shifted into place, ties to even.
        const std::uint32_t exponent = magnitude >> 23;
        const std::uint32_t fraction = (magnitude & 0x7fffffu) | 0x800000u;
        const std::uint32_t shift = 126u - exponent;  // 14 .. 24
        const std::uint32_t kept = fraction >> shift;
        const std::uint32_t rest = fraction & ((1u << shift) - 1u);
        const std::uint32_t halfway = 1u << (shift - 1u);
        const std::uint32_t up = rest > halfway || (rest == halfway && (kept & 1u));
        return static_cast<std::uint16_t>(sign | (kept + up));
    }

    static constexpr float to_float(std::uint16_t h) {
#if defined(__F16C__)
        if (!std::is_constant_evaluated()) return _cvtsh_ss(h);
#endif
        const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
        const std::uint32_t exponent = (h >> 10) & 0x1fu;
        std::uint32_t fraction = h & 0x3ffu;
        if (exponent == 0x1fu) return std::bit_cast<float>(sign | 0x7f800000u | (fraction << 13));
        if (exponent != 0) return std::bit_cast<float>(sign | ((exponent + 112u) << 23) | (fraction << 13));
        if (fraction == 0) return std::bit_cast<float>(sign);
        // Subnormal: normalise.
        std::uint32_t e = 113u;
        while ((fraction & 0x400u) == 0) {
            fraction <<= 1;
            --e;
        }
        return std::bit_cast<float>(sign | (e << 23) | ((fraction & 0x3ffu) << 13));
    }

private:
    std::uint16_t bits_ = 0;
};

static_assert(sizeof(half) == 2);

// Stochastic rounding. Rounded to nearest, an update smaller than half a half-ulp
// (2^-12 of the value) is lost every step, so light that changes slowly stagnates
// short of its steady state. Rounded up with probability equal to the dropped
// fraction, the stored value is right on average. In half's normal range a float
// whose low 13 fraction bits are 0 is a half, and the float bit patterns step
// uniformly across binades: adding r uniform in [0, 2^13) to the bits and clearing
// those 13 bits rounds up with probability (dropped bits) / 2^13, exactly, and the
// store's conversion to half is then exact. 0, infinities and NaN stay what they
// are; below half's normal range (6.1e-5) the store rounds the result once more, to
// nearest, and beyond 65504 it overflows as before.

/// The multiplier of dither_bits' hash and the mask that clears the 13 fraction bits half drops;
/// the SIMD path (backend/cpu/simd.hpp) uses the same, bit for bit.
inline constexpr std::uint32_t dither_multiplier = 0x9E3779B1u;
inline constexpr std::uint32_t half_kept_bits = 0xffffe000u;

/// A step's key, mixed from the step count (splitmix64's finaliser).
constexpr std::uint32_t dither_step_key(long long step) {
    std::uint64_t z = static_cast<std::uint64_t>(step) + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<std::uint32_t>(z ^ (z >> 31));
}

/// A site's key in a step: its index times q (the index of its first population), mixed with the
/// step's key.
constexpr std::uint32_t dither_site_key(std::uint32_t first_population, std::uint32_t step_key) {
    return first_population ^ step_key;
}

/// 13 random bits for population i of a site: one multiplicative hash.
constexpr std::uint32_t dither_bits(std::uint32_t site_key, std::uint32_t i) {
    return ((site_key + i) * dither_multiplier) >> 19;
}

/// v rounded stochastically to a half, as a float (r: dither_bits).
inline float dither_for_half(float v, std::uint32_t r) {
    return std::bit_cast<float>((std::bit_cast<std::uint32_t>(v) + r) & half_kept_bits);
}

}  // namespace lbl
