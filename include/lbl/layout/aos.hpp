#pragma once
// Array of structures: the q populations of a site are adjacent, as in the
// seed's textures (all directional densities of a site together). SIMD access
// to consecutive sites is a strided gather.
#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct AoS {
    static constexpr std::string_view name = "AoS";

    template <int Q>
    class mapping {
    public:
        explicit mapping(const Extents& e) : sites_(e.sites()) {}
        [[nodiscard]] std::size_t size() const { return sites_ * Q; }
        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const {
            return site * Q + static_cast<std::size_t>(i);
        }
        template <class V, class T>
        V load(const T* buffer, std::size_t site, int i) const {
            return detail::load_lanes<V>(buffer + (*this)(site, i), [](int l) { return std::size_t(l) * Q; });
        }
        template <class V, class T>
        void store(T* buffer, std::size_t site, int i, const V& v) const {
            detail::store_lanes<V>(buffer + (*this)(site, i), [](int l) { return std::size_t(l) * Q; }, v);
        }

    private:
        std::size_t sites_;
    };
};

static_assert(Layout<AoS>);

}  // namespace lbl::layout
