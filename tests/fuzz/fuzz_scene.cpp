// Fuzzes lbl-cloud's scene-file parser: the input is the file given to --scene, parsed by the
// tool's own app (cloud_options.cpp) as lbl-cloud parses it. A file CLI11 refuses (a parse error,
// which the tool reports with exit status 2) is an expected outcome; anything else that escapes
// would end lbl-cloud without a message.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include <CLI/CLI.hpp>

#include "cloud_options.hpp"
#include "tool.hpp"

namespace {

// One file per process, rewritten for each input (CLI11 reads a scene file by path), removed at exit.
struct SceneFile {
    std::string path =
        (std::filesystem::temp_directory_path() / ("lbl-fuzz-scene-" + std::to_string(::getpid()) + ".toml")).string();
    ~SceneFile() {
        std::error_code ignored;
        std::filesystem::remove(path, ignored);
    }
};

const std::string& scene_path() {
    static const SceneFile file;
    return file.path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    {
        std::ofstream out(scene_path(), std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
        if (!out) std::abort();  // the harness's own failure, not the parser's
    }
    CLI::App app{"lbl-cloud"};
    lbl::cloud::Options options;
    lbl::cloud::add_options(app, options);
    lbl::tool::read_integers_as_decimal(app);  // as lbl::tool::parse
    const char* argv[] = {"lbl-cloud", "--scene", scene_path().c_str()};
    try {
        app.parse(3, argv);
    } catch (const CLI::ParseError&) {
        return 0;  // refused: lbl-cloud prints the message and exits with status 2
    }
    return 0;
}
