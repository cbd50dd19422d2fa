// libFuzzer target for the OpenVDB reader: the bytes become a .vdb file that
// read_vdb reads. A refusal (std::runtime_error naming the file) is a correct
// answer; a crash, a leak, a hang or any other exception is a finding. OpenVDB
// itself reads in a child process, which libFuzzer neither sees nor covers:
// what is fuzzed here is lbl's own checking of the file, and that whatever the
// child does comes back as an error.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <lbl/io/openvdb.hpp>

namespace {
const std::string& input_path() {
    static const std::string path = [] {
        const char* dir = std::getenv("TMPDIR");
        return std::string(dir && *dir ? dir : "/tmp") + "/lbl-fuzz-vdb-" + std::to_string(::getpid()) + ".vdb";
    }();
    return path;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string& path = input_path();
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
        if (!out) std::abort();
    }
    try {
        const lbl::io::GridVolume volume = lbl::io::read_vdb(path);
        if (volume.values.size() != volume.extents.sites()) std::abort();
    } catch (const std::runtime_error& e) {
        if (std::string(e.what()).rfind(path + ": ", 0) != 0) std::abort();  // every refusal names the file
    }
    return 0;
}
