#pragma once
// The machine's memory, for refusing an allocation that cannot fit before it is tried.
#include <unistd.h>

namespace lbl {

/// Physical memory in bytes; 0 where the system does not say.
inline double physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

}  // namespace lbl
