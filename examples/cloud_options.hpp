#pragma once
// lbl-cloud's flags (cloud_options.cpp), for the tool and for tests that parse as it does.
#include <CLI/CLI.hpp>

#include "cloud_parts.hpp"

namespace lbl::cloud {

/// Every flag of lbl-cloud, and --scene, a TOML file of the same settings (unknown or empty
/// settings refused), bound to `o`.
void add_options(CLI::App& app, Options& o);

}  // namespace lbl::cloud
