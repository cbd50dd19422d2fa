#pragma once
// Structure of arrays: one contiguous array per direction (direction-major),
// so the populations of consecutive sites are adjacent: SIMD access is one
// unaligned load or store.
#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct SoA {
    static constexpr std::string_view name = "SoA";

    template <int Q>
    class mapping {
    public:
        explicit mapping(const Extents& e) : sites_(e.sites()) {}
        [[nodiscard]] std::size_t size() const { return sites_ * Q; }
        [[nodiscard]] std::size_t operator()(std::size_t site, int i) const {
            return static_cast<std::size_t>(i) * sites_ + site;
        }
        template <class V, class T>
        V load(const T* buffer, std::size_t site, int i) const {
            return value_traits<V>::load(buffer + (*this)(site, i));
        }
        template <class V, class T>
        void store(T* buffer, std::size_t site, int i, const V& v) const {
            value_traits<V>::store(buffer + (*this)(site, i), v);
        }

    private:
        std::size_t sites_;
    };
};

static_assert(Layout<SoA>);

}  // namespace lbl::layout
