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

}  // namespace lbl
