#pragma once
// Output files appear whole or not at all: the writer fills a temporary file
// beside the target, which is then renamed over it. A rename within one
// directory replaces the target in one step, so a reader, or a run stopped
// half-way, never sees a partial file, and a failed write leaves an earlier
// file of that name as it was.
#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#if defined(_WIN32)
#include <process.h>
#else
#include <unistd.h>
#endif

namespace lbl::io {

namespace detail {

/// A name no other process, and no other call in this one, uses at the same time.
inline std::string temporary_name_for(const std::string& path) {
    static std::atomic<unsigned long> calls{0};
#if defined(_WIN32)
    const long pid = _getpid();
#else
    const long pid = static_cast<long>(::getpid());
#endif
    return path + ".tmp-" + std::to_string(pid) + "-" + std::to_string(calls++);
}

/// The directory the non-empty `path` is written in, once it exists and `path` is not a
/// directory itself; otherwise throws std::runtime_error naming the path.
inline std::filesystem::path output_directory(const std::string& path) {
    namespace fs = std::filesystem;
    const fs::path target(path);
    const fs::path directory = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(directory, ec))
        throw std::runtime_error(path + ": cannot write: the directory " + directory.string() + " does not exist");
    if (fs::is_directory(target, ec)) throw std::runtime_error(path + ": cannot write: it is a directory");
    return directory;
}

}  // namespace detail

/// Whether write_atomically(path, ...) can succeed, asked before the work that produces the file:
/// throws std::runtime_error naming the path when its directory is missing or not writable, or
/// the path is a directory.
inline void check_output_path(const std::string& path) {
    if (path.empty()) throw std::runtime_error("an output path is empty");
    const std::filesystem::path directory = detail::output_directory(path);
#if !defined(_WIN32)
    if (::access(directory.c_str(), W_OK) != 0)
        throw std::runtime_error(path + ": cannot write: the directory " + directory.string() + " is not writable");
#endif
}

/// Calls write_to_temp_path(temp_path) and, once it has returned, renames
/// temp_path over path. When the writer throws, or the rename fails, the
/// temporary is removed and the exception goes on to the caller; path is
/// untouched. The directory of path must exist: a missing one is an error
/// (std::runtime_error naming it), not created, since it is more often a
/// mistyped name than a wish for a new folder.
template <class Fn>
void write_atomically(const std::string& path, Fn&& write_to_temp_path) {
    namespace fs = std::filesystem;
    if (path.empty()) throw std::runtime_error("write_atomically: the output path is empty");
    const fs::path target(path);
    (void)detail::output_directory(path);
    std::error_code ec;

    const std::string temp = detail::temporary_name_for(path);
    auto remove_temp = [&] {
        std::error_code ignored;
        fs::remove(temp, ignored);
    };
    try {
        std::forward<Fn>(write_to_temp_path)(temp);
    } catch (...) {
        remove_temp();
        throw;
    }
    if (!fs::exists(temp, ec)) throw std::runtime_error(path + ": cannot write: the writer produced no file");
    fs::rename(temp, target, ec);
    if (ec) {
        remove_temp();
        throw std::runtime_error(path + ": cannot replace the file: " + ec.message());
    }
}

}  // namespace lbl::io
