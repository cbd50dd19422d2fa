#pragma once
// What every lbl command-line tool does alike: flags that do not parse and
// parameters the library refuses both end with a message and exit status 2.
#include <algorithm>
#include <cstdio>
#include <istream>
#include <memory>
#include <string>
#include <vector>
#include <optional>
#include <stdexcept>
#include <string_view>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <CLI/CLI.hpp>

#include <lbl/core/validate.hpp>

namespace lbl::tool {

/// --threads: 0 keeps OpenMP's default; more than 4096 is refused (an absurd count makes the
/// OpenMP runtime fail inside its own thread creation, not with a message).
inline void set_threads(int threads) {
    require_in_range("--threads", threads, Range{0.0, 4096.0});
#ifdef _OPENMP
    if (threads > 0) omp_set_num_threads(threads);
#endif
}

/// A scene file (TOML) whose every setting has a value: `sigma-s =` is refused by name, not read
/// as an empty string that a number's conversion turns into 0.
class SceneFileFormat : public CLI::ConfigTOML {
public:
    std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
        std::vector<CLI::ConfigItem> items = CLI::ConfigTOML::from_config(input);
        for (const CLI::ConfigItem& item : items) {
            if (item.name == "++" || item.name == "--") continue;  // a section's start and end
            const bool empty = std::all_of(item.inputs.begin(), item.inputs.end(),
                                           [](const std::string& v) { return v.empty(); });
            if (empty) throw CLI::ConversionError("the scene file sets " + item.fullname() + " to nothing");
        }
        return items;
    }
};

/// Parses the flags. Returns the exit status when the tool should stop now (help: 0, bad flags: 2).
inline std::optional<int> parse(CLI::App& app, int argc, char** argv) {
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return 2;
    }
    return std::nullopt;
}

/// Runs the tool's body. An invalid parameter is printed as "<tool>: error: ..." with exit
/// status 2; any other failure (no GL, a shader the driver rejects) the same way with status 1.
template <class Body>
int run(std::string_view name, Body&& body) {
    try {
        return body();
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "%.*s: error: %s\n", static_cast<int>(name.size()), name.data(), e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%.*s: error: %s\n", static_cast<int>(name.size()), name.data(), e.what());
        return 1;
    }
}

}  // namespace lbl::tool
