#pragma once
// Population buffers: 64-byte aligned (whole cache lines, aligned SIMD rows),
// and on Linux backed by transparent huge pages when large: a step streams
// through 2q arrays at once, and 4 KiB pages would cost a TLB miss every few
// rows of each.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

// Large buffers are mapped on their own on Linux; under AddressSanitizer they go through its
// allocator, which watches them.
#if defined(__SANITIZE_ADDRESS__)
#define LBL_BUFFER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LBL_BUFFER_ASAN 1
#endif
#endif
#if defined(__linux__) && !defined(LBL_BUFFER_ASAN)
#define LBL_BUFFER_MAPPED 1
#else
#define LBL_BUFFER_MAPPED 0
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

    /// A large buffer (two huge pages or more) starts on a huge page. On Linux it is mapped on its
    /// own, the address space around the aligned start given back: aligned_alloc would keep a
    /// huge page more mapped and round the size up to huge pages, 4 MB of address space a buffer
    /// beyond its bytes, which an address-space limit (ulimit -v) counts.
    T* allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        if (bytes >= 2 * huge_page) {
#if LBL_BUFFER_MAPPED
            const std::size_t size = mapped_size(bytes), span = size + huge_page;
            void* mapped = mmap(nullptr, span, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
            if (mapped == MAP_FAILED) throw std::bad_alloc();
            const auto at = reinterpret_cast<std::uintptr_t>(mapped);
            const std::uintptr_t start = (at + huge_page - 1) / huge_page * huge_page;
            if (start > at) munmap(mapped, start - at);
            if (const std::uintptr_t end = start + size; at + span > end)
                munmap(reinterpret_cast<void*>(end), at + span - end);
#if defined(MADV_HUGEPAGE)
            madvise(reinterpret_cast<void*>(start), size, MADV_HUGEPAGE);  // advice only: failure is harmless
#endif
            return reinterpret_cast<T*>(start);
#else
            void* p = std::aligned_alloc(huge_page, (bytes + huge_page - 1) / huge_page * huge_page);
            if (!p) throw std::bad_alloc();
            return static_cast<T*>(p);
#endif
        }
        void* p = std::aligned_alloc(line, (bytes + line - 1) / line * line);
        if (!p) throw std::bad_alloc();
        return static_cast<T*>(p);
    }
    void deallocate(T* p, [[maybe_unused]] std::size_t n) noexcept {
#if LBL_BUFFER_MAPPED
        if (n * sizeof(T) >= 2 * huge_page) {
            munmap(p, mapped_size(n * sizeof(T)));
            return;
        }
#endif
        std::free(p);
    }
    /// Buffer<T>(n) and resize(n) leave the values unset (default-initialised), for a parallel
    /// first touch (fill_parallel); a value given is stored as usual.
    template <class U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }

    template <class U>
    bool operator==(const BufferAllocator<U>&) const noexcept {
        return true;
    }

private:
#if LBL_BUFFER_MAPPED
    /// A large buffer's bytes in whole pages.
    static std::size_t mapped_size(std::size_t bytes) {
        const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
        return (bytes + page - 1) / page * page;
    }
#endif
};

template <class T>
using Buffer = std::vector<T, BufferAllocator<T>>;

/// Sets every value of a buffer, the threads each touching their part first: the pages of a
/// large buffer are then faulted in (and zeroed by the system) on every core at once.
template <class T>
void fill_parallel(Buffer<T>& buffer, T value) {
    const auto n = static_cast<std::ptrdiff_t>(buffer.size());
    T* data = buffer.data();
#pragma omp parallel for schedule(static) if (n >= (std::ptrdiff_t(1) << 20))
    for (std::ptrdiff_t k = 0; k < n; ++k) data[k] = value;
}

/// Makes room for n values in a std::vector about to be filled, backed by transparent huge pages
/// when large (as Buffer): for the per-site fields a lattice hands out, where first touching
/// 4 KiB pages can cost more than computing them.
template <class T, class A>
void reserve_huge(std::vector<T, A>& v, std::size_t n) {
    if (v.capacity() >= n) return;
    std::vector<T, A>().swap(v);
    v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::size_t huge_page = BufferAllocator<T>::huge_page;
    const auto begin = reinterpret_cast<std::uintptr_t>(v.data()), end = begin + n * sizeof(T);
    const std::uintptr_t first = (begin + huge_page - 1) / huge_page * huge_page, last = end / huge_page * huge_page;
    if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);  // advice only
#endif
}

}  // namespace lbl
