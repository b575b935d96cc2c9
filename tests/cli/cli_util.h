// Runs the compdisp binary for CLI tests: exit code and stdout+stderr together;
// and the helpers the families' CLI tests share.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../core/test_util.h"

namespace compdisp::test_util {

struct CliResult {
    int code = -1;
    std::string out;
};

// `env`: assignments for the shell to put before the command ("" for none).
inline CliResult run_cli(const std::string& args, const std::string& env = "") {
    CliResult r;
    std::FILE* p = popen((env + std::string(COMPDISP_BIN) + " " + args + " 2>&1").c_str(), "r");
    if (!p) return r;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int status = pclose(p);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

// Commands that render through software GL run without the sanitizers'
// exit-time leak check: LeakSanitizer stops every thread with ptrace at exit,
// and with llvmpipe's rasterizer threads alive its tracer sometimes crashes
// ("Tracer caught signal 11", the dodecahedron example in MultiplanarCli,
// about 2 runs in 3 under ASan since the single pass flushes every 16 facets).
// That is a failure of the checker, not a leak; the GL code is still
// leak-checked in-process by render_tests, multiplanar_tests and curved_tests.
inline CliResult run_cli_gl(const std::string& args) {
    return run_cli(args, "ASAN_OPTIONS=\"${ASAN_OPTIONS}:detect_leaks=0\" ");
}

inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A fresh, empty directory: <tmp>/compdisp_<prefix>_<name>_<pid>.
inline std::filesystem::path fresh_temp_dir(const std::string& prefix, const std::string& name) {
    const std::filesystem::path p =
        std::filesystem::temp_directory_path() / ("compdisp_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
}

inline std::filesystem::path write_text(const std::filesystem::path& dir, const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
}

// The data of the first section of an output directory's report.json.
inline nlohmann::json first_section_data(const std::filesystem::path& out) {
    std::ifstream in(out / "report.json");
    return nlohmann::json::parse(in)["sections"][0]["data"];
}

// Bad input: exit code 2, one line naming every part, and no output directory.
inline void expect_bad_input(const std::string& args, const std::filesystem::path& out,
                             const std::vector<std::string>& parts) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.code, 2) << r.out;
    for (const auto& p : parts) EXPECT_TRUE(contains(r.out, p)) << "missing '" << p << "' in: " << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_FALSE(std::filesystem::exists(out)) << "partial output left behind";
}

// What the family CLI tests share: the binary run quietly (-q: no progress
// lines in the output they search) and the report.json it writes.
namespace family_cli {
using Result = CliResult;
using test_util::contains;
using test_util::expect_bad_input;
using test_util::first_section_data;
using test_util::fresh_temp_dir;
using test_util::read_bytes;
using test_util::run_cli;
using test_util::run_cli_gl;
using test_util::write_bytes;
using test_util::write_text;
inline Result run(const std::string& args) { return run_cli("-q " + args); }
inline nlohmann::json report(const std::filesystem::path& out) {
    std::ifstream in(out / "report.json");
    return nlohmann::json::parse(in);
}

// Bad-input cases of one command each: `args` (the output option is added)
// must exit with 2, print `expect`, and leave no output directory `out`.
struct BadInputCase {
    std::string args, expect;
};
inline void expect_bad_inputs(const std::vector<BadInputCase>& cases, const std::filesystem::path& out) {
    for (const auto& c : cases) {
        const Result r = run(c.args + " -o " + out.string());
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.out;
        EXPECT_TRUE(contains(r.out, c.expect)) << "expected: " << c.expect << "\ngot: " << r.out;
        EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
    }
}
}  // namespace family_cli

}  // namespace compdisp::test_util
