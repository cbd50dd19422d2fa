#pragma once
// Population buffers: 64-byte aligned (whole cache lines, aligned SIMD rows),
// and on Linux backed by transparent huge pages when large: a step streams
// through 2q arrays at once, and 4 KiB pages would cost a TLB miss every few
// rows of each.
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace lbl {

template <class T>
struct BufferAllocator {
    using value_type = T;
    static constexpr std::size_t line = 64;
    static constexpr std::size_t huge_page = std::size_t(2) << 20;

    BufferAllocator() = default;
    template <class U>
    BufferAllocator(const BufferAllocator<U>&) noexcept {}

    T* allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        const std::size_t alignment = bytes >= 2 * huge_page ? huge_page : line;
        const std::size_t size = (bytes + alignment - 1) / alignment * alignment;
        void* p = std::aligned_alloc(alignment, size);
        if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
        if (alignment == huge_page) madvise(p, size, MADV_HUGEPAGE);  // advice only: failure is harmless
#endif
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t) noexcept { std::free(p); }

    template <class U>
    bool operator==(const BufferAllocator<U>&) const noexcept {
        return true;
    }
};

template <class T>
using Buffer = std::vector<T, BufferAllocator<T>>;

}  // namespace lbl
