// lbl-cloud: lights a cloud end to end. A generated cloud (or a .vdb / .vol
// volume) on a lattice, the sun and sky as inflow, the lattice iterated to
// steady state, then a picture of it and, on request, the light field as an
// OpenVDB file. Every setting is a flag; a scene file (TOML) holds the same
// settings under the same names, and flags given on the command line win.
// This file parses the flags (cloud_options.cpp); cloud_run.cpp does the work.
#include <CLI/CLI.hpp>

#include "cloud_options.hpp"
#include "tool.hpp"

int main(int argc, char** argv) {
    CLI::App app{"lbl-cloud: lights a cloud with the lattice and renders it"};
    lbl::cloud::Options o;
    lbl::cloud::add_options(app, o);
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-cloud", [&] { return lbl::cloud::run(o); });
}
