#pragma once
// A one-line progress bar on a terminal: redrawn in place, at most a few times
// a second, and silent when the stream is not a terminal (logs, pipes, CI).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace lbl {

class ProgressBar {
public:
    /// enabled: draw at all; by default only when `stream` is a terminal.
    explicit ProgressBar(std::FILE* stream = stderr, int enabled = -1)
        : stream_(stream), enabled_(enabled < 0 ? ::isatty(::fileno(stream)) != 0 : enabled != 0) {}
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;
    ~ProgressBar() { finish(); }

    [[nodiscard]] bool enabled() const { return enabled_; }

    /// fraction in [0, 1] (NaN: unknown); text follows the bar.
    void update(double fraction, const std::string& text) {
        if (!enabled_) return;
        const auto now = std::chrono::steady_clock::now();
        if (drawn_ && now - last_ < std::chrono::milliseconds(200)) return;
        last_ = now;
        drawn_ = true;
        constexpr int width = 24;
        std::string bar(width, ' ');
        if (std::isfinite(fraction)) {
            const int filled = static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * width));
            for (int i = 0; i < filled; ++i) bar[static_cast<std::size_t>(i)] = '#';
        }
        std::fprintf(stream_, "\r[%s] %s\033[K", bar.c_str(), text.c_str());
        std::fflush(stream_);
    }

    /// Ends the line, if one was drawn.
    void finish() {
        if (!drawn_) return;
        std::fputc('\n', stream_);
        std::fflush(stream_);
        drawn_ = false;
    }

private:
    std::FILE* stream_;
    bool enabled_;
    bool drawn_ = false;
    std::chrono::steady_clock::time_point last_{};
};

/// "12 s", "3 min 20 s", "1 h 05 min".
inline std::string format_duration(double seconds) {
    if (!std::isfinite(seconds) || seconds < 0) return "?";
    char b[32];
    if (seconds < 60) std::snprintf(b, sizeof b, "%.0f s", seconds);
    else if (seconds < 3600) std::snprintf(b, sizeof b, "%d min %02d s", int(seconds / 60), int(seconds) % 60);
    else std::snprintf(b, sizeof b, "%d h %02d min", int(seconds / 3600), int(seconds / 60) % 60);
    return b;
}

}  // namespace lbl
