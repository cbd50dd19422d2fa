#pragma once
// The machine's memory, for refusing an allocation that cannot fit before it is tried.
#include <sys/resource.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lbl {

/// Physical memory in bytes; 0 where the system does not say.
inline double physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

namespace detail {

/// The first number of a file (a cgroup limit or use); infinity for "max" or a file that is not there.
inline double first_number(const std::string& path) {
    std::ifstream in(path);
    std::string word;
    if (!(in >> word) || word == "max") return std::numeric_limits<double>::infinity();
    try {
        return std::stod(word);
    } catch (const std::exception&) {
        return std::numeric_limits<double>::infinity();
    }
}

/// LBL_MEMORY_LIMIT from the environment in bytes ("8G", "512M", "2.5e9"; powers of 1024 for
/// k, M, G, T); infinity where it is not set.
inline double memory_limit_from_environment() {
    const char* text = std::getenv("LBL_MEMORY_LIMIT");
    if (!text || !*text) return std::numeric_limits<double>::infinity();
    const std::string value(text);
    std::size_t used = 0;
    double bytes = 0.0;
    try {
        bytes = std::stod(value, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    const std::string unit = value.substr(used);
    const double scale = unit.empty()                 ? 1.0
                         : unit == "k" || unit == "K" ? 0x1p10
                         : unit == "M"                ? 0x1p20
                         : unit == "G"                ? 0x1p30
                         : unit == "T"                ? 0x1p40
                                                      : 0.0;
    if (used == 0 || scale == 0.0 || !(bytes > 0.0) || !std::isfinite(bytes))
        throw std::invalid_argument("LBL_MEMORY_LIMIT=" + value +
                                    ": expected a positive number of bytes, optionally with k, M, G or T");
    return bytes * scale;
}

}  // namespace detail

/// What this process's memory cgroup still allows (limit less use); infinity without a limit.
/// Inside a container the cgroup's own folder is often the mount's root, so both are tried.
inline double cgroup_memory_left() {
    std::ifstream in("/proc/self/cgroup");
    std::string line, v2_path, v1_path;
    while (std::getline(in, line)) {
        const auto first = line.find(':'), second = line.find(':', first + 1);
        if (first == std::string::npos || second == std::string::npos) continue;
        const std::string controllers = line.substr(first + 1, second - first - 1), path = line.substr(second + 1);
        if (line.compare(0, first, "0") == 0 && controllers.empty()) v2_path = path;
        if (controllers == "memory" || controllers.find("memory,") == 0 ||
            controllers.find(",memory") != std::string::npos)
            v1_path = path;
    }
    double left = std::numeric_limits<double>::infinity();
    auto consider = [&](const std::string& folder, const char* limit_file, const char* usage_file) {
        const double limit = detail::first_number(folder + limit_file);
        // v1 reports "no limit" as a number near 2^63.
        if (!std::isfinite(limit) || limit >= 0x1p62) return;
        const double used = detail::first_number(folder + usage_file);
        left = std::min(left, std::max(0.0, limit - (std::isfinite(used) ? used : 0.0)));
    };
    for (const std::string& path : {v2_path, std::string("/")})
        consider("/sys/fs/cgroup" + (path == "/" ? std::string() : path), "/memory.max", "/memory.current");
    for (const std::string& path : {v1_path, std::string("/")})
        consider("/sys/fs/cgroup/memory" + (path == "/" ? std::string() : path), "/memory.limit_in_bytes",
                 "/memory.usage_in_bytes");
    return left;
}

/// "<key>: <n> kB" of a /proc file, in bytes; infinity where the key is missing.
inline double proc_kilobytes(const std::string& path, std::string_view key) {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line))
        if (line.compare(0, key.size(), key) == 0 && line.size() > key.size() && line[key.size()] == ':') {
            std::istringstream fields(line.substr(key.size() + 1));
            double kb = 0.0;
            if (fields >> kb) return kb * 1024.0;
        }
    return std::numeric_limits<double>::infinity();
}

/// What this machine has available to its processes together: MemAvailable, within what the
/// memory cgroup still allows; infinity where neither is known.
inline double machine_available_bytes() {
    return std::min(proc_kilobytes("/proc/meminfo", "MemAvailable"), cgroup_memory_left());
}

/// The memory this process holds resident now, in bytes (VmRSS); 0 where it cannot be read.
inline double resident_bytes() {
    const double rss = proc_kilobytes("/proc/self/status", "VmRSS");
    return std::isfinite(rss) ? rss : 0.0;
}

/// The address space this process has mapped now, in bytes (VmSize); 0 where it cannot be read.
inline double mapped_bytes() {
    const double mapped = proc_kilobytes("/proc/self/status", "VmSize");
    return std::isfinite(mapped) ? mapped : 0.0;
}

/// The address-space limit (RLIMIT_AS, `ulimit -v`) in bytes; none where none is set.
inline std::optional<double> address_space_limit() {
    rlimit limit{};
    if (::getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return std::nullopt;
    return static_cast<double>(limit.rlim_cur);
}

/// Memory this process can still allocate, in bytes: the least of the system's available memory
/// (MemAvailable: free memory and what the page cache can give back), what the memory cgroup still
/// allows, the address-space limit (RLIMIT_AS) less what is mapped, and LBL_MEMORY_LIMIT (a cap of
/// the user's, e.g. on a shared machine) less what is resident; physical memory where none of
/// them is known, and infinity where not even that is.
inline double available_memory_bytes() {
    double left = proc_kilobytes("/proc/meminfo", "MemAvailable");
    if (const double cap = detail::memory_limit_from_environment(); std::isfinite(cap))
        left = std::min(left, std::max(0.0, cap - resident_bytes()));
    left = std::min(left, cgroup_memory_left());
    if (const std::optional<double> limit = address_space_limit())
        left = std::min(left, std::max(0.0, *limit - mapped_bytes()));
    if (!std::isfinite(left) && physical_memory_bytes() > 0.0) left = physical_memory_bytes();
    return left;
}

/// Under an address-space limit what a process maps beyond what it allocates counts too: glibc's
/// malloc gives each thread an arena that reserves 64 MB (128 MB while it is made) at the
/// thread's first allocation, and each thread has its stack. So that such a limit measures what
/// is allocated, where one is set: large blocks mapped on their own, one arena for every thread
/// (threads that libraries start at load, OpenVDB's logging among them, otherwise map theirs at
/// any time), and the OpenMP threads started, their stacks mapped, before the memory is
/// measured. Without a limit, nothing.
inline void settle_address_space() {
    if (!address_space_limit()) return;
#if defined(__GLIBC__)
    ::mallopt(M_ARENA_MAX, 1);
    // Large blocks mapped and unmapped whole: glibc otherwise raises the threshold to the size of
    // a block once freed, up to 32 MB, and later blocks fragment the heap (up to 6 MB above the
    // estimate at 48^3).
    ::mallopt(M_MMAP_THRESHOLD, 256 * 1024);
#endif
#ifdef _OPENMP
    volatile int team = 0;  // a region with work in it: an empty one is optimised away
    int started = 0;
#pragma omp parallel reduction(+ : started)
    started += 1;
    team = started;
    (void)team;
#endif
}

/// The most memory this process has held resident so far, in bytes (getrusage).
inline double peak_resident_bytes() {
    rusage usage{};
    if (::getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
    return static_cast<double>(usage.ru_maxrss) * 1024.0;  // Linux reports kilobytes
}

/// "1.76 GB", "512 MB", "12 kB": a byte count for a message (powers of 1000).
inline std::string format_bytes(double bytes) {
    const char* unit[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
    int k = 0;
    while (bytes >= 1000.0 && k < 6) {
        bytes /= 1000.0;
        ++k;
    }
    char text[48];
    std::snprintf(text, sizeof text, k == 0 ? "%.0f %s" : "%.3g %s", bytes, unit[k]);
    return text;
}

/// A request for more memory than the process can have: refused before anything is allocated.
/// An invalid_argument, as the size asked for is the caller's input (exit status 2 in the tools).
class MemoryRefused : public std::invalid_argument {
public:
    MemoryRefused(const std::string& message, double needed, double available)
        : std::invalid_argument(message), needed_(needed), available_(available) {}
    [[nodiscard]] double needed() const { return needed_; }
    [[nodiscard]] double available() const { return available_; }

private:
    double needed_, available_;
};

/// Throws MemoryRefused "<what> needs <needed>, <available> available<hint>" when `needed` bytes
/// exceed `available` (by default what available_memory_bytes() reports).
inline void require_memory(std::string_view what, double needed, std::string_view hint = {},
                           double available = available_memory_bytes()) {
    if (needed <= available) return;  // a NaN need is refused
    std::string message(what);
    message += " needs " + format_bytes(needed) + ", and " + format_bytes(available) + " of memory is available";
    if (!hint.empty()) message += "; " + std::string(hint);
    throw MemoryRefused(message, needed, available);
}

}  // namespace lbl
