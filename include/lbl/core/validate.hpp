#pragma once
// Parameter checks shared by every policy: one wording for every error, so a
// user always reads the parameter, its value and the range it must lie in.
#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lbl {

enum class Bound { open, closed };

struct Range {
    double low;
    double high;
    Bound low_bound = Bound::closed;
    Bound high_bound = Bound::closed;

    [[nodiscard]] bool contains(double v) const {
        if (std::isnan(v)) return false;
        const bool above = low_bound == Bound::open ? v > low : v >= low;
        const bool below = high_bound == Bound::open ? v < high : v <= high;
        return above && below;
    }

    [[nodiscard]] std::string to_string() const {
        std::ostringstream s;
        s << (low_bound == Bound::open ? '(' : '[');
        if (std::isinf(low)) s << "-inf";
        else s << low;
        s << ", ";
        if (std::isinf(high)) s << "inf";
        else s << high;
        s << (high_bound == Bound::open ? ')' : ']');
        return s.str();
    }
};

inline constexpr double infinity = HUGE_VAL;

/// Shortest text that reads back as the same double ("0.1", not "0.10000000000000001").
inline std::string format_value(double v) {
    if (std::isnan(v)) return "nan";
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, result.ptr);
}

/// Throws std::invalid_argument "<name> = <value> is outside the valid range <range>".
inline void require_in_range(std::string_view name, double value, const Range& range) {
    if (range.contains(value)) return;
    std::ostringstream s;
    s << name << " = " << format_value(value);
    if (std::isnan(value)) s << " is not a number; the valid range is " << range.to_string();
    else s << " is outside the valid range " << range.to_string();
    throw std::invalid_argument(s.str());
}

/// Sizes and counts: strictly positive integers.
inline void require_positive(std::string_view name, long long value) {
    if (value > 0) return;
    std::ostringstream s;
    s << name << " = " << value << " must be positive (valid range [1, inf))";
    throw std::invalid_argument(s.str());
}

}  // namespace lbl
