#pragma once
// Output files appear whole or not at all, and a run's outputs all together or
// none of them. A writer fills a temporary file beside its target; once every
// file of the set is written, each temporary is renamed over its target. A
// rename within one directory replaces the target in one step, so a reader, or
// a run stopped half-way, never sees a partial file; a failed write, or a failed
// rename, leaves every earlier file of those names as it was.
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#if defined(_WIN32)
#include <process.h>
#else
#include <fcntl.h>
#include <unistd.h>
#endif

namespace lbl::io {

namespace detail {

/// The characters temporary_name_for adds to a file's name: ".tmp-", a pid (Linux's are below
/// 2^22, 7 digits), "-" and a count (6 digits: a million outputs in one process).
inline constexpr std::size_t temporary_suffix_length = 5 + 7 + 1 + 6;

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

/// The file a write to `path` replaces: where its symbolic links lead (a link is kept and its
/// target written), else `path` itself. Throws std::runtime_error for a loop of links.
inline std::filesystem::path resolved_output(const std::string& path) {
    namespace fs = std::filesystem;
    fs::path p(path);
    std::error_code ec;
    for (int links = 0; fs::is_symlink(p, ec); ++links) {
        if (links == 40) throw std::runtime_error(path + ": cannot write: too many levels of symbolic links");
        const fs::path next = fs::read_symlink(p, ec);
        if (ec) throw std::runtime_error(path + ": cannot write: cannot read the link: " + ec.message());
        p = next.is_absolute() ? next : p.parent_path() / next;
    }
    return p;
}

}  // namespace detail

/// Why the non-empty `path` cannot be written, or "" when it can: the directory of the file it
/// replaces (resolved_output) is missing or not writable, or that file is a directory, not a
/// regular file, or write-protected. Write-protected: no write permission bit is set, or this
/// process may not write it (a superuser may write any file, but one marked read-only is not
/// replaced here).
inline std::string output_problem(const std::string& path) {
    namespace fs = std::filesystem;
    const fs::path target = detail::resolved_output(path);
    const std::string via = target == fs::path(path) ? "" : " (the link's target " + target.string() + ")";
    const fs::path directory = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(directory, ec)) {
        if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
            return path + ": cannot write: " + directory.string() + ": " + ec.message() + via;
        // Name the part of the path that is a file, where one is (a/b.png with a a file).
        for (fs::path p = directory; !p.empty(); p = p.parent_path()) {
            const fs::file_status s = fs::status(p, ec);
            if (fs::exists(s) && !fs::is_directory(s))
                return path + ": cannot write: " + p.string() + " is a file, not a directory" + via;
            if (p == p.parent_path()) break;
        }
        return path + ": cannot write: the directory " + directory.string() + " does not exist" + via;
    }
#if !defined(_WIN32)
    // A name past the file system's limit would fail only when written, after the work: the
    // temporary beside the file, whose name is longer, must fit too.
    const std::size_t length = target.filename().string().size();
    if (const long name_max = ::pathconf(directory.c_str(), _PC_NAME_MAX);
        name_max > 0 && length + detail::temporary_suffix_length > std::size_t(name_max))
        return path + ": cannot write: its name is " + std::to_string(length) + " characters; this file system takes " +
               std::to_string(name_max) + ", of which the temporary written beside it needs " +
               std::to_string(detail::temporary_suffix_length) + " more" + via;
#endif
    const fs::file_status status = fs::status(target, ec);
    if (fs::is_directory(status)) return path + ": cannot write: it is a directory" + via;
    if (fs::exists(status)) {
        if (!fs::is_regular_file(status)) return path + ": cannot write: it is not a regular file" + via;
        constexpr fs::perms writable = fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write;
#if defined(_WIN32)
        const bool may_write = true;
#else
        const bool may_write = ::access(target.c_str(), W_OK) == 0;
#endif
        if ((status.permissions() & writable) == fs::perms::none || !may_write)
            return path + ": cannot write: the file is write-protected" + via;
    }
#if !defined(_WIN32)
    if (::access(directory.c_str(), W_OK) != 0)
        return path + ": cannot write: the directory " + directory.string() + " is not writable";
    // Permissions do not tell all (root passes access(); /proc, /sys and read-only mounts still
    // refuse a new file): the temporary's own kind of name is made and removed.
    const std::string probe = detail::temporary_name_for(target.string());
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0)
        return path + ": cannot write: a file cannot be made in " + directory.string() + ": " + std::strerror(errno) +
               via;
    ::close(fd);
    ::unlink(probe.c_str());
#endif
    return {};
}

/// Whether write_atomically(path, ...) can succeed, asked before the work that produces the file:
/// throws std::runtime_error naming the path when it is empty, its directory is missing or not
/// writable, or the file it replaces is a directory, not a regular file, or write-protected.
inline void check_output_path(const std::string& path) {
    if (path.empty()) throw std::runtime_error("an output path is empty");
    if (const std::string problem = output_problem(path); !problem.empty()) throw std::runtime_error(problem);
}

/// The files of one run, which appear together or not at all. Each is checked when added (before
/// the work that makes it), written by its writer into a temporary beside it (write), and only
/// when every one is written are they moved into place (commit); the files they replace are kept
/// as hard links (copies where the file system has none) until every move has succeeded, and put
/// back if one fails. Until commit has succeeded the set owns its temporaries and the folders it
/// created: a failure, or a set destroyed without commit, removes them and leaves every target
/// as it was. A symbolic link among the targets is kept: the file it leads to is replaced.
class OutputSet {
public:
    /// What add does with a target whose folder does not exist.
    enum class Folders { must_exist, create };

    explicit OutputSet(Folders folders = Folders::must_exist) : folders_(folders) {}
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;
    ~OutputSet() { discard(); }

    /// Adds `path` to the set. Throws std::invalid_argument naming it when it is empty, was added
    /// before (under this or another name of the same file), its folder is missing (or cannot be
    /// created, with Folders::create) or not writable, or the file it replaces is a directory, not
    /// a regular file, or write-protected.
    void add(const std::string& path) {
        namespace fs = std::filesystem;
        if (path.empty()) throw std::invalid_argument("an output path is empty");
        if (folders_ == Folders::create) create_folders(path);
        if (const std::string problem = output_problem(path); !problem.empty()) throw std::invalid_argument(problem);
        const fs::path target = detail::resolved_output(path);
        auto canonical = [](const fs::path& p) {
            std::error_code ec;
            fs::path c = fs::weakly_canonical(p, ec);
            return ec ? p : c;
        };
        for (const Entry& e : entries_)
            if (canonical(e.target) == canonical(target)) throw std::invalid_argument(path + ": given for two outputs");
        entries_.push_back({path, target, detail::temporary_name_for(target.string()), false});
    }

    /// Calls write_to(temporary) for the added `path`: the writer fills that file. An exception
    /// from the writer goes on to the caller, its temporary removed; a writer that leaves no file
    /// is a std::runtime_error naming path.
    template <class Fn>
    void write(const std::string& path, Fn&& write_to) {
        Entry& e = entry(path);
        if (e.written) throw std::logic_error(path + ": written twice in one output set");
        try {
            std::forward<Fn>(write_to)(e.temporary.string());
        } catch (const std::exception& failure) {
            remove_quietly(e.temporary);
            // The writer names the file it was given; the user knows the file by its own name.
            const std::string temporary = e.temporary.string();
            std::string what = failure.what();
            bool renamed = false;
            for (auto at = what.find(temporary); at != std::string::npos; at = what.find(temporary, at + path.size())) {
                what.replace(at, temporary.size(), path);
                renamed = true;
            }
            if (!renamed) throw;
            if (dynamic_cast<const std::invalid_argument*>(&failure)) throw std::invalid_argument(what);
            throw std::runtime_error(what);
        } catch (...) {
            remove_quietly(e.temporary);
            throw;
        }
        std::error_code ec;
        if (!std::filesystem::exists(e.temporary, ec))
            throw std::runtime_error(path + ": cannot write: the writer produced no file");
        e.written = true;
    }

    /// Moves every written file into place, in the order added. Throws std::logic_error when one
    /// was never written (nothing moved), std::runtime_error when a file cannot be kept or moved,
    /// the targets then as they were.
    void commit() {
        namespace fs = std::filesystem;
        for (const Entry& e : entries_)
            if (!e.written) {
                discard();
                throw std::logic_error(e.name + ": added to an output set but never written");
            }
        // The files about to be replaced, kept under a second name until all moves are done.
        std::vector<fs::path> kept(entries_.size());
        std::error_code ec;
        for (std::size_t i = 0; i < entries_.size(); ++i) {
            const Entry& e = entries_[i];
            if (!fs::exists(fs::symlink_status(e.target, ec))) continue;
            const fs::path keep = detail::temporary_name_for(e.target.string());
            fs::create_hard_link(e.target, keep, ec);
            if (ec) fs::copy_file(e.target, keep, ec);
            if (ec) {
                const std::string message = e.name + ": cannot keep the file being replaced: " + ec.message();
                for (const fs::path& k : kept) remove_quietly(k);
                discard();
                throw std::runtime_error(message);
            }
            kept[i] = keep;
        }
        for (std::size_t i = 0; i < entries_.size(); ++i) {
            fs::rename(entries_[i].temporary, entries_[i].target, ec);
            if (!ec) continue;
            std::string message = entries_[i].name + ": cannot replace the file: " + ec.message();
            for (std::size_t j = i; j-- > 0;) {  // back as they were, the last moved first
                std::error_code undo;
                if (kept[j].empty()) fs::remove(entries_[j].target, undo);
                else fs::rename(kept[j], entries_[j].target, undo);
                if (undo) {
                    message += "; " + entries_[j].name + " could not be put back (" + undo.message() + ")";
                    if (!kept[j].empty()) message += ": the earlier file is " + kept[j].string();
                }
            }
            for (std::size_t j = i; j < kept.size(); ++j) remove_quietly(kept[j]);
            discard();
            throw std::runtime_error(message);
        }
        for (const fs::path& k : kept) remove_quietly(k);
        entries_.clear();
        created_.clear();
    }

    /// The paths added, in order, as given.
    [[nodiscard]] std::vector<std::string> paths() const {
        std::vector<std::string> out;
        for (const Entry& e : entries_) out.push_back(e.name);
        return out;
    }

private:
    struct Entry {
        std::string name;                 ///< as given
        std::filesystem::path target;     ///< the file replaced: name, its links followed
        std::filesystem::path temporary;  ///< beside target
        bool written;
    };

    Entry& entry(const std::string& path) {
        for (Entry& e : entries_)
            if (e.name == path) return e;
        throw std::logic_error(path + ": not added to the output set");
    }

    static void remove_quietly(const std::filesystem::path& p) {
        if (p.empty()) return;
        std::error_code ignored;
        std::filesystem::remove(p, ignored);
    }

    /// The missing folders above path, made and remembered (outermost first).
    void create_folders(const std::string& path) {
        namespace fs = std::filesystem;
        std::vector<fs::path> missing;
        std::error_code ec;
        for (fs::path p = fs::path(path).parent_path(); !p.empty() && !fs::exists(fs::symlink_status(p, ec));
             p = p.parent_path()) {
            missing.push_back(p);
            if (p == p.parent_path()) break;
        }
        for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
            fs::create_directory(*it, ec);
            if (ec)
                throw std::invalid_argument(path + ": cannot create the directory " + it->string() + ": " +
                                            ec.message());
            created_.push_back(*it);
        }
    }

    /// Temporaries removed, and the folders made for them where they are empty, innermost first.
    void discard() noexcept {
        for (const Entry& e : entries_) remove_quietly(e.temporary);
        entries_.clear();
        for (auto it = created_.rbegin(); it != created_.rend(); ++it) remove_quietly(*it);
        created_.clear();
    }

    Folders folders_;
    std::vector<Entry> entries_;
    std::vector<std::filesystem::path> created_;
};

/// Calls write_to_temp_path(temp_path) and, once it has returned, renames temp_path over path (a
/// one-file OutputSet). When the writer throws, or the rename fails, the temporary is removed and
/// the exception goes on to the caller; path is untouched. The directory of path must exist: a
/// missing one is an error (std::runtime_error naming it), not created, since it is more often a
/// mistyped name than a wish for a new folder; so is a folder that is not writable, or a target
/// that is a directory, not a regular file or write-protected. A symbolic link at path is kept,
/// and the file it leads to replaced.
template <class Fn>
void write_atomically(const std::string& path, Fn&& write_to_temp_path) {
    if (path.empty()) throw std::runtime_error("write_atomically: the output path is empty");
    OutputSet one;
    try {
        one.add(path);
    } catch (const std::invalid_argument& e) {
        throw std::runtime_error(e.what());
    }
    one.write(path, std::forward<Fn>(write_to_temp_path));
    one.commit();
}

}  // namespace lbl::io
