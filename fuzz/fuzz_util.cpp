#include "fuzz_util.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>

namespace compdisp::fuzz {

namespace fs = std::filesystem;

const fs::path& scratch_dir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("compdisp-fuzz-" + std::to_string(::getpid()));
        fs::create_directories(d);
        std::atexit([] {  // libFuzzer ends with exit(); a crash keeps the folder for its inputs' files
            std::error_code ec;
            fs::remove_all(scratch_dir(), ec);
        });
        return d;
    }();
    return dir;
}

fs::path write_scratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
    const fs::path p = scratch_dir() / name;
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return p;
}

void use_small_limits() {
    // overwrite = 0: a longer run may set its own.
    ::setenv("COMPDISP_MAX_IMAGE_VALUES", "262144", 0);  // 512 x 512 x 1: 1 MiB of float
    ::setenv("COMPDISP_MAX_TEXT_BYTES", "1048576", 0);
    ::setenv("COMPDISP_MAX_LIGHTFIELD_VIEWS", "64", 0);
    ::setenv("COMPDISP_MAX_MESH_VERTICES", "1000000", 0);
    ::setenv("COMPDISP_MAX_LUT_ENTRIES", "65536", 0);
}

[[gnu::weak]] void setup() {}

}  // namespace compdisp::fuzz

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    compdisp::fuzz::use_small_limits();
    compdisp::fuzz::setup();
    return 0;
}
