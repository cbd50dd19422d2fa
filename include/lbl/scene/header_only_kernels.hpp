#pragma once
// Every kernel of one backend, instantiated in the including file: the kernel
// table of a program that does not use lbl_add_kernels (cmake/lblKernels.cmake).
// It costs that file the compile time of all of them; include the backend's
// scene_backend.hpp first.
#include <array>
#include <cstddef>
#include <span>
#include <utility>

#include "lbl/scene/compiled_kernel.hpp"
#include "lbl/scene/kernel.hpp"

namespace lbl::scene {

namespace detail {

template <BackendKind B>
constexpr std::size_t kernel_count() {
    std::size_t n = 0;
    for (const KernelKey& k : all_kernel_keys) n += k.backend == B;
    return n;
}

template <BackendKind B>
constexpr std::array<KernelKey, kernel_count<B>()> backend_keys() {
    std::array<KernelKey, kernel_count<B>()> keys{};
    std::size_t n = 0;
    for (const KernelKey& k : all_kernel_keys)
        if (k.backend == B) keys[n++] = k;
    return keys;
}

template <BackendKind B, std::size_t... I>
constexpr auto header_only_entries(std::index_sequence<I...>) {
    constexpr auto keys = backend_keys<B>();
    return std::array<KernelEntry, sizeof...(I)>{KernelEntry{keys[I], &make_kernel<keys[I]>}...};
}

}  // namespace detail

/// The kernel table of backend B: every kernel of kernel_list.inc, compiled in the including file.
template <BackendKind B>
KernelTable header_only_kernels() {
    static constexpr auto entries = detail::header_only_entries<B>(
        std::make_index_sequence<detail::kernel_count<B>()>{});
    return KernelTable(&analysis::von_neumann_matrix<Eigen::MatrixXd>, {std::span<const KernelEntry>(entries)},
                       cpu::kernel_isas);
}

}  // namespace lbl::scene
