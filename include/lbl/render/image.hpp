#pragma once
// Rendered images: linear RGB radiance, tone mapped to 8-bit sRGB PNG or kept
// linear in PFM. Files are written under a temporary name in the target's
// folder and renamed into place (io::write_atomically), so a reader never sees
// a half-written image.
#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/system_memory.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/io/atomic_file.hpp"

// stb_image_write is header-only: compiled here with internal linkage, so every
// translation unit gets its own private copy and no one has to provide the
// implementation. Where the including code already has its own stb_image_write
// declarations, those (and the implementation it links) are used instead.
#ifndef INCLUDE_STB_IMAGE_WRITE_H
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wunused-variable"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO  // we write through our own stream, never by file name
#include <stb/stb_image_write.h>
#undef STB_IMAGE_WRITE_IMPLEMENTATION
#undef STB_IMAGE_WRITE_STATIC
#undef STBI_WRITE_NO_STDIO
#pragma GCC diagnostic pop
#endif

namespace lbl::render {

/// Linear radiance, 3 floats per pixel, row 0 at the top: rgb[(row * width + column) * 3 + channel].
struct Image {
    int width = 0, height = 0;
    std::vector<float> rgb;

    /// What a w x h image holds while it is made and written: its floats and the 8-bit copy a PNG
    /// is made from.
    static constexpr double bytes_per_pixel = 3.0 * sizeof(float) + 3.0;
    [[nodiscard]] static double bytes(long long w, long long h) { return double(w) * double(h) * bytes_per_pixel; }

    /// A w x h image, every value 0; refused (MemoryRefused) where its floats cannot fit (its 8-bit
    /// copy comes later, once what it was made from is gone: render::rendering_bytes_per_pixel).
    [[nodiscard]] static Image blank(int w, int h) {
        require_positive("image width", w);
        require_positive("image height", h);
        require_memory_for(w, h, 0.0, available_memory_bytes(), 3.0 * sizeof(float));
        return {w, h, std::vector<float>(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0.0f)};
    }

    /// Throws MemoryRefused when a w x h image of `per_pixel` bytes a pixel (its own, or what
    /// making it holds: render::rendering_bytes_per_pixel), plus `other` bytes held beside it, does
    /// not fit in the memory available, naming the largest image of its proportions that does.
    static void require_memory_for(long long w, long long h, double other = 0.0,
                                   double available = available_memory_bytes(), double per_pixel = bytes_per_pixel) {
        const double pixels = double(w) * double(h);
        const double need = pixels * per_pixel + other;
        if (need <= available) return;
        const double scale = available > other ? std::sqrt((available - other) / (pixels * per_pixel)) : 0.0;
        const long long fw = std::max(0LL, static_cast<long long>(double(w) * scale)),
                        fh = std::max(0LL, static_cast<long long>(double(h) * scale));
        // An image too thin to keep its proportions below a pixel: the widest (tallest) at its height (width).
        const double room = available > other ? (available - other) / per_pixel : 0.0;  // pixels that fit
        std::string hint = "not even a one-pixel image fits";
        if (fw > 0 && fh > 0)
            hint = "the largest image of its proportions that fits is " + std::to_string(fw) + " x " +
                   std::to_string(fh);
        else if (double(h) <= room)
            hint = "the widest image of its height that fits is " +
                   std::to_string(static_cast<long long>(room / double(h))) + " x " + std::to_string(h);
        else if (double(w) <= room)
            hint = "the tallest image of its width that fits is " + std::to_string(w) + " x " +
                   std::to_string(static_cast<long long>(room / double(w)));
        require_memory("a " + std::to_string(w) + " x " + std::to_string(h) + " image", need, hint, available);
    }

    [[nodiscard]] std::size_t pixels() const {
        return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    }
    [[nodiscard]] std::size_t index(int row, int column, int channel) const {
        const auto pixel = static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                           static_cast<std::size_t>(column);
        return pixel * 3 + static_cast<std::size_t>(channel);
    }
    [[nodiscard]] float& at(int row, int column, int channel) { return rgb[index(row, column, channel)]; }
    [[nodiscard]] float at(int row, int column, int channel) const { return rgb[index(row, column, channel)]; }

    void validate() const {
        require_positive("image width", width);
        require_positive("image height", height);
        if (rgb.size() != pixels() * 3)
            throw std::invalid_argument("image of " + std::to_string(width) + " x " + std::to_string(height) + " has " +
                                        std::to_string(rgb.size()) + " values; expected " +
                                        std::to_string(pixels() * 3));
    }
};

/// filmic: the ACES fit of Narkowicz (2015), a toe and a soft shoulder;
/// reinhard: x / (1 + x); clamp: the radiance as it is, cut at 1.
enum class ToneCurve { filmic, reinhard, clamp };

struct ToneMap {
    double exposure = 1.0;  ///< multiplies the linear radiance before the curve
    ToneCurve curve = ToneCurve::filmic;

    void validate() const { require_in_range("exposure", exposure, Range{0.0, infinity, Bound::closed, Bound::open}); }
};

/// The curve alone: linear radiance (>= 0) to display-linear [0, 1].
[[nodiscard]] inline double tone_curve(double x, ToneCurve curve) {
    if (!(x > 0.0)) return 0.0;  // negatives and NaN show as black
    switch (curve) {
        case ToneCurve::filmic: {
            if (std::isinf(x)) return 1.0;
            const double y = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
            return std::clamp(y, 0.0, 1.0);
        }
        case ToneCurve::reinhard: return std::isinf(x) ? 1.0 : x / (1.0 + x);
        case ToneCurve::clamp: return std::min(x, 1.0);
    }
    return 0.0;
}

/// The sRGB transfer function (IEC 61966-2-1) on [0, 1].
[[nodiscard]] inline double srgb_encode(double linear) {
    const double v = std::clamp(linear, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

/// Exposure, curve, sRGB, rounded to 8 bits: 3 bytes per pixel, row 0 at the top.
[[nodiscard]] inline std::vector<std::uint8_t> tone_map(const Image& image, const ToneMap& tone = {}) {
    image.validate();
    tone.validate();
    std::vector<std::uint8_t> out(image.rgb.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
        const double display = srgb_encode(tone_curve(tone.exposure * double(image.rgb[i]), tone.curve));
        out[i] = static_cast<std::uint8_t>(std::lround(display * 255.0));
    }
    return out;
}

namespace detail {

/// Writes through fn into a temporary beside path, renamed over path once the
/// stream is closed without error; a failure throws std::runtime_error naming path.
inline void write_stream_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& fn) {
    const std::string target = path.string();
    io::write_atomically(target, [&](const std::string& temporary) {
        auto fail = [&](const std::string& why) {
            return std::runtime_error(target + ": cannot write the file (" + why + ")");
        };
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) throw fail(std::strerror(errno));
        // A stream that fails writes nothing more: errno still holds the failed write's reason
        // (a full disk, ENOSPC; a file past ulimit -f, EFBIG) when the stream reports it.
        errno = 0;
        try {
            fn(out);
        } catch (const std::exception& e) {
            throw fail(e.what());
        }
        const int written = out ? 0 : errno;
        out.close();
        if (!out) throw fail(std::strerror(written ? written : errno ? errno : EIO));
    });
}

}  // namespace detail

/// 8-bit sRGB PNG through the tone map.
inline void write_png(const std::filesystem::path& path, const Image& image, const ToneMap& tone = {}) {
    const std::vector<std::uint8_t> bytes = tone_map(image, tone);
    detail::write_stream_atomically(path, [&](std::ostream& out) {
        auto sink = [](void* context, void* data, int size) {
            static_cast<std::ostream*>(context)->write(static_cast<const char*>(data), size);
        };
        if (!stbi_write_png_to_func(sink, &out, image.width, image.height, 3, bytes.data(), image.width * 3))
            throw std::runtime_error("PNG encoding failed");
    });
}

/// Linear float PFM ("PF", 3 channels, scale -1: little-endian), rows stored bottom to top as the format requires.
inline void write_pfm(const std::filesystem::path& path, const Image& image) {
    image.validate();
    detail::write_stream_atomically(path, [&](std::ostream& out) {
        out << "PF\n" << image.width << ' ' << image.height << "\n-1\n";
        const std::size_t row_values = static_cast<std::size_t>(image.width) * 3;
        std::vector<char> row(row_values * 4);
        for (int r = image.height - 1; r >= 0; --r) {
            const float* src = image.rgb.data() + static_cast<std::size_t>(r) * row_values;
            for (std::size_t i = 0; i < row_values; ++i) {
                const auto bits = std::bit_cast<std::uint32_t>(src[i]);
                for (int b = 0; b < 4; ++b) row[i * 4 + static_cast<std::size_t>(b)] = char(bits >> (8 * b) & 0xff);
            }
            out.write(row.data(), static_cast<std::streamsize>(row.size()));
        }
    });
}

/// Reads a PFM ("PF" colour or "Pf" grey, either byte order) into row-0-at-top
/// linear RGB; grey is copied to all three channels.
[[nodiscard]] inline Image read_pfm(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot open the file");
    auto fail = [&](const std::string& what) { return std::runtime_error(path.string() + ": " + what); };
    std::string magic;
    long long width = 0, height = 0;
    double scale = 0;
    if (!(in >> magic) || (magic != "PF" && magic != "Pf")) throw fail("not a PFM image (no 'PF' or 'Pf' header)");
    if (!(in >> width >> height >> scale)) throw fail("the PFM header is truncated or malformed");
    if (width <= 0 || height <= 0 || width > (1 << 20) || height > (1 << 20))
        throw fail("image size " + std::to_string(width) + " x " + std::to_string(height) + " is not supported");
    if (scale == 0 || !std::isfinite(scale)) throw fail("PFM scale " + format_value(scale) + " is not a byte order");
    in.get();  // the single whitespace character that ends the header
    const int channels = magic == "PF" ? 3 : 1;
    const bool little = scale < 0;
    Image image = Image::blank(static_cast<int>(width), static_cast<int>(height));
    const std::size_t row_values = static_cast<std::size_t>(width) * static_cast<std::size_t>(channels);
    std::vector<unsigned char> row(row_values * 4);
    for (long long r = height - 1; r >= 0; --r) {
        if (!in.read(reinterpret_cast<char*>(row.data()), static_cast<std::streamsize>(row.size())))
            throw fail("the PFM data is truncated");
        float* dst = image.rgb.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(width) * 3;
        for (std::size_t i = 0; i < row_values; ++i) {
            const unsigned char* b = row.data() + i * 4;
            const std::uint32_t bits = little ? (std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 |
                                                 std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24)
                                              : (std::uint32_t(b[3]) | std::uint32_t(b[2]) << 8 |
                                                 std::uint32_t(b[1]) << 16 | std::uint32_t(b[0]) << 24);
            const float v = std::bit_cast<float>(bits);
            if (channels == 3) dst[i] = v;
            else dst[i * 3] = dst[i * 3 + 1] = dst[i * 3 + 2] = v;
        }
    }
    return image;
}

}  // namespace lbl::render
