// Shared helpers for tests: a fresh temporary directory per test.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"

namespace compdisp::test_util {

inline std::filesystem::path fresh_temp_dir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::filesystem::path p = std::filesystem::temp_directory_path() /
                              (std::string("compdisp_test_") + info->test_suite_name() + "_" + info->name() + "_" +
                               std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
}

inline void write_bytes(const std::filesystem::path& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary);
    f << bytes;
}

inline std::string read_bytes(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// Files (not folders) below a directory, for "no partial output" checks.
inline int count_files(const std::filesystem::path& dir) {
    int n = 0;
    std::error_code ec;
    if (!std::filesystem::exists(dir, ec)) return 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
        if (e.is_regular_file()) ++n;
    return n;
}

// Runs f, which must throw a UserError; returns it (a test failure when it does not throw).
template <class F>
UserError expect_user_error(F&& f) {
    try {
        f();
    } catch (const UserError& e) {
        return e;
    }
    ADD_FAILURE() << "no UserError thrown";
    return UserError({}, "none");
}

}  // namespace compdisp::test_util
