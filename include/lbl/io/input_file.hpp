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

}  // namespace lbl::io
