// Shared by the harnesses: a private scratch folder, small input limits (so a
// claimed size over them is refused quickly instead of exhausting the fuzzer's
// memory), and the one rule of every harness — a UserError is the parser doing
// its job; any other exception escapes and libFuzzer reports it as a crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/error.h"

namespace compdisp::fuzz {

// A folder of its own for this process, created on first use.
const std::filesystem::path& scratch_dir();

// Writes the bytes to scratch_dir()/name and returns the path.
std::filesystem::path write_scratch(const std::string& name, const std::uint8_t* data, std::size_t size);

// Lowers every COMPDISP_MAX_* limit that is not already set, to sizes a fuzzer
// can allocate many times a second. LLVMFuzzerInitialize (fuzz_util.cpp) calls
// it for every harness, then setup().
void use_small_limits();

// A harness's own one-time set-up; the default (weak) one does nothing.
void setup();

// Runs `f`, swallowing UserError (a refused input) only.
template <class F>
void expect_user_errors_only(F&& f) {
    try {
        f();
    } catch (const UserError&) {
    }
}

}  // namespace compdisp::fuzz
