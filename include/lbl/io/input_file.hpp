#pragma once
// What every reader checks before it opens a file: that it exists and is a
// regular file (a FIFO or a device would pass an open and then block or never
// end), and its size, which a reader compares with every count and length it
// is given before it allocates or reads anything.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

#include "lbl/core/extents.hpp"

namespace lbl::io {

/// The size in bytes of the regular file at `path`; throws std::runtime_error starting with the
/// path and saying why it cannot be read otherwise.
inline std::uintmax_t regular_file_size(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (ec || !fs::exists(status)) throw std::runtime_error(path + ": cannot open the file: it does not exist");
    if (fs::is_directory(status)) throw std::runtime_error(path + ": cannot open the file: it is a directory");
    if (!fs::is_regular_file(status))
        throw std::runtime_error(path + ": cannot read it: not a regular file (a pipe, socket or device)");
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw std::runtime_error(path + ": cannot read its size: " + ec.message());
    return size;
}

/// Refuses a part of a volume of extents `e` that is empty or reaches outside it, naming the file
/// and the axis (the readers of parts of a volume, lbl/mpi/).
inline void require_part_of(const std::string& path, const Region& part, const Extents& e) {
    for (int a = 0; a < 3; ++a) {
        const long long begin = part.begin[std::size_t(a)], end = part.end[std::size_t(a)];
        if (begin < 0 || end > e[a] || begin >= end)
            throw std::invalid_argument(path + ": a part from " + std::to_string(begin) + " to " + std::to_string(end) +
                                        " along " + std::string(1, "xyz"[a]) + " of a volume of " +
                                        std::to_string(e[a]));
    }
}

}  // namespace lbl::io
