#pragma once
// What every lbl command-line tool does alike: flags that do not parse and
// parameters the library refuses both end with a message and exit status 2.
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string_view>

#include <CLI/CLI.hpp>

namespace lbl::tool {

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
