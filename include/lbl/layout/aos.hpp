#pragma once
// Array of structures: the q populations of a site are adjacent, as in the
// seed's textures (all directional densities of a site together). SIMD access
// to consecutive sites is a strided gather.
#include <string>

#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct AoS {
    static constexpr std::string_view name = "AoS";

    /// Unpadded index of the GPU buffers, in C++ and as GLSL (of `uint site` and `int i`).
    template <int Q>
    static constexpr std::size_t flat_index(std::size_t site, int i, std::size_t /*sites*/) {
        return site * Q + static_cast<std::size_t>(i);
    }
    static std::string glsl_flat_index(int q, std::size_t /*sites*/) {
        std::string s = "site * ";
        s += std::to_string(q);
        s += "u + uint(i)";
        return s;
    }

    template <int Q>
    class mapping {
    public:
        explicit mapping(const Extents& e) : rows_(e) {}
        [[nodiscard]] std::size_t size() const { return rows_.padded_sites() * Q; }
        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const {
            return rows_.position(site) * Q + static_cast<std::size_t>(i);
        }
        [[nodiscard]] std::size_t index(std::size_t row, long long x, int i) const {
            return rows_.position(row, x) * Q + static_cast<std::size_t>(i);
        }
        template <class V, class T>
        V load(const T* buffer, std::size_t row, long long x, int i) const {
            return detail::load_lanes<V>(buffer + index(row, x, i), [](int l) { return std::size_t(l) * Q; });
        }
        template <class V, class T>
        void store(T* buffer, std::size_t row, long long x, int i, const V& v) const {
            detail::store_lanes<V>(buffer + index(row, x, i), [](int l) { return std::size_t(l) * Q; }, v);
        }

    private:
        RowGeometry rows_;
    };
};

static_assert(Layout<AoS>);

}  // namespace lbl::layout
