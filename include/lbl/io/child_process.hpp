#pragma once
// Work that may crash, hang or allocate without bound, run in a forked child
// process (POSIX) with a memory limit and a time limit, so that whatever it
// does becomes an exception in the caller. The child writes its results to a
// pipe and ends with _exit; the parent reads them, and a child that dies,
// overruns its time or stops short is reported, killed and reaped, never left
// behind as a zombie. The child runs only the thread that forked it: its work
// must not wait on other threads of the parent (OpenMP or TBB workers).
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

// Set by the sanitizers' runtime, absent (null) elsewhere: a fuzzer's death callback, which the child
// inherits, would save the input as the caller's crash when only the child failed.
extern "C" void __sanitizer_set_death_callback(void (*)(void)) __attribute__((weak));

namespace lbl::io::detail {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || defined(__SANITIZE_MEMORY__)
inline constexpr bool sanitized_build = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
inline constexpr bool sanitized_build = true;
#else
inline constexpr bool sanitized_build = false;
#endif
#else
inline constexpr bool sanitized_build = false;
#endif

struct ChildLimits {
    double seconds = 60.0;             ///< from the fork to the child's last byte
    std::uint64_t memory_bytes = 0;    ///< address space the child may add to what it inherits; 0: no limit
};

/// Why a child gave no complete answer: it died, overran its time or ended early.
struct ChildFailure : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// The child's end of the pipe.
class ChildWriter {
public:
    explicit ChildWriter(int fd) : fd_(fd) {}
    /// False when the parent has stopped reading.
    bool write(const void* data, std::size_t bytes) {
        const char* p = static_cast<const char*>(data);
        while (bytes > 0) {
            const ssize_t n = ::write(fd_, p, bytes);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) return false;
            p += n;
            bytes -= static_cast<std::size_t>(n);
        }
        return true;
    }
    template <class T>
    bool write_value(const T& value) {
        return write(&value, sizeof value);
    }

private:
    int fd_;
};

/// The parent's end: the child's process and pipe, read against a deadline.
class ChildReader {
public:
    ChildReader(pid_t pid, int fd, double seconds)
        : pid_(pid), fd_(fd), seconds_(seconds),
          deadline_(std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds))) {}
    ChildReader(const ChildReader&) = delete;
    ChildReader& operator=(const ChildReader&) = delete;
    ~ChildReader() {
        ::close(fd_);
        if (!reaped_) {
            ::kill(pid_, SIGKILL);
            (void)wait();
        }
    }

    /// Fills `bytes` bytes or throws ChildFailure saying why the child stopped.
    void read(void* data, std::size_t bytes) {
        char* p = static_cast<char*>(data);
        while (bytes > 0) {
            const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline_ - std::chrono::steady_clock::now());
            if (left.count() <= 0) {
                ::kill(pid_, SIGKILL);
                (void)wait();
                throw ChildFailure("it took longer than " + format_seconds() + " s");
            }
            pollfd fds{fd_, POLLIN, 0};
            const int ready = ::poll(&fds, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
            if (ready < 0 && errno != EINTR) throw ChildFailure(std::string("cannot wait for it: ") + std::strerror(errno));
            if (ready <= 0) continue;
            const ssize_t n = ::read(fd_, p, bytes);
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) throw ChildFailure(std::string("cannot read its answer: ") + std::strerror(errno));
            if (n == 0) throw ChildFailure(describe_end());
            p += n;
            bytes -= static_cast<std::size_t>(n);
        }
    }
    template <class T>
    T read_value() {
        T value;
        read(&value, sizeof value);
        return value;
    }
    /// Waits for the child to end after its complete answer.
    void finish() {
        ::close(fd_);
        fd_ = -1;
        (void)wait();
    }

private:
    int wait() {
        int status = 0;
        while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
        }
        reaped_ = true;
        return status;
    }
    std::string describe_end() {
        const int status = wait();
        if (WIFSIGNALED(status)) {
            const int sig = WTERMSIG(status);
            const char* name = ::strsignal(sig);
            return "it crashed (signal " + std::to_string(sig) + (name ? std::string(", ") + name : "") + ")";
        }
        if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
            return "it ended with status " + std::to_string(WEXITSTATUS(status));
        return "it ended before its answer was complete";
    }
    std::string format_seconds() const {
        char text[32];
        std::snprintf(text, sizeof text, "%g", seconds_);
        return text;
    }

    pid_t pid_;
    int fd_;
    double seconds_;
    std::chrono::steady_clock::time_point deadline_;
    bool reaped_ = false;
};

/// The child's address space now, from /proc (0 where it cannot be read): a
/// limit must be counted from it, as the child inherits all of the parent's.
inline std::uint64_t current_address_space_bytes() {
    const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
    if (fd < 0) return 0;
    char text[64] = {};
    const ssize_t n = ::read(fd, text, sizeof text - 1);
    ::close(fd);
    if (n <= 0) return 0;
    std::uint64_t pages = 0;
    for (const char* c = text; *c >= '0' && *c <= '9'; ++c) pages = pages * 10 + static_cast<std::uint64_t>(*c - '0');
    return pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

/// Runs child(ChildWriter&) in a forked process under `limits` and returns
/// parent(ChildReader&), which reads what the child writes. Throws
/// ChildFailure when the child crashes, overruns or stops short, and
/// std::runtime_error when no process can be started.
template <class Child, class Parent>
auto run_in_child(const ChildLimits& limits, Child&& child, Parent&& parent) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("cannot make a pipe: ") + std::strerror(errno));
    std::fflush(nullptr);  // the child must not write the parent's buffered output again
    const pid_t pid = ::fork();
    if (pid < 0) {
        const int error = errno;
        ::close(fds[0]);
        ::close(fds[1]);
        throw std::runtime_error(std::string("cannot start a process: ") + std::strerror(error));
    }
    if (pid == 0) {
        ::close(fds[0]);
        // A parent that stops reading ends the child, and so does a crash or
        // the alarm below, whatever handlers the parent installed (a crash
        // reporter would report the parent's crash).
        for (const int sig : {SIGPIPE, SIGALRM, SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL}) ::signal(sig, SIG_DFL);
        if (&__sanitizer_set_death_callback != nullptr) __sanitizer_set_death_callback(nullptr);
        rlimit no_core{0, 0};
        ::setrlimit(RLIMIT_CORE, &no_core);
        // The sanitizers reserve terabytes of address space up front.
        if (limits.memory_bytes > 0 && !sanitized_build) {
            const std::uint64_t now = current_address_space_bytes();
            if (now > 0) {
                rlimit memory{};
                ::getrlimit(RLIMIT_AS, &memory);
                memory.rlim_cur = std::min<rlim_t>(memory.rlim_max, static_cast<rlim_t>(now + limits.memory_bytes));
                ::setrlimit(RLIMIT_AS, &memory);
            }
        }
        // What OpenVDB or the C library prints of a damaged file is reported as the error.
        const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (null >= 0) {
            ::dup2(null, STDOUT_FILENO);
            ::dup2(null, STDERR_FILENO);
        }
        // A backstop should the parent be gone: SIGALRM ends the child.
        ::alarm(static_cast<unsigned>(limits.seconds) + 2);
        ChildWriter writer(fds[1]);
        try {
            child(writer);
        } catch (...) {
            ::_exit(1);
        }
        ::_exit(0);
    }
    ::close(fds[1]);
    ChildReader reader(pid, fds[0], limits.seconds);
    return parent(reader);
}

}  // namespace lbl::io::detail
