// Determinism across thread counts (issue 20): every family's drive signals
// are the same bytes at --threads 1 and --threads 2. The contract promises it
// for the signals (what the hardware shows): parallel loops split pixels or
// rows, and reductions that feed a signal (solver norms, LED refinement) are
// summed in a fixed order. Timings are the one exception: JSON keys
// "timing_ms" and "*_ms" are dropped before comparing.
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_util.h"

using namespace compdisp::test_util::family_cli;
namespace fs = std::filesystem;

namespace {

const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/";

// Each file under `root` by its relative path: its bytes, JSON without timings.
std::map<std::string, std::string> signal_files(const fs::path& root) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        if (!e.is_regular_file()) continue;
        std::string bytes = read_bytes(e.path());
        if (e.path().extension() == ".json") {
            nlohmann::json j = nlohmann::json::parse(bytes);
            // Timings differ from run to run by nature.
            std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& v) {
                if (!v.is_object()) {
                    if (v.is_array())
                        for (auto& x : v) strip(x);
                    return;
                }
                for (auto it = v.begin(); it != v.end();) {
                    const std::string k = it.key();
                    if (k == "timing_ms" || k.ends_with("_ms")) it = v.erase(it);
                    else strip(*it++);
                }
            };
            strip(j);
            bytes = j.dump();
        }
        files[fs::relative(e.path(), root).string()] = std::move(bytes);
    }
    return files;
}

struct FamilyRun {
    std::string name, args;
    bool gl = false;  // renders through llvmpipe (run without the exit-time leak check: cli_util.h)
    std::string display_json = "";  // written beside the output and passed as -d, if given
};

class ThreadDeterminism : public ::testing::TestWithParam<FamilyRun> {};

}  // namespace

TEST_P(ThreadDeterminism, SignalsAreTheSameBytesAtOneAndTwoThreads) {
    const FamilyRun& f = GetParam();
    const auto dir = fresh_temp_dir("threads", f.name);
    std::map<std::string, std::string> signals[2];
    const std::string display =
        f.display_json.empty() ? "" : " -d " + write_text(dir, "display.json", f.display_json).string();
    for (int threads : {1, 2}) {
        const fs::path out = dir / ("t" + std::to_string(threads));
        const std::string cmd =
            "-q --threads " + std::to_string(threads) + " " + f.args + display + " --eval none -o " + out.string();
        const Result r = f.gl ? run_cli_gl(cmd) : run_cli(cmd);
        ASSERT_EQ(r.code, 0) << cmd << "\n" << r.out;
        signals[threads - 1] = signal_files(out / "signals");
    }
    ASSERT_FALSE(signals[0].empty());
    ASSERT_EQ(signals[0].size(), signals[1].size());
    for (const auto& [name, bytes] : signals[0]) {
        ASSERT_TRUE(signals[1].count(name)) << name;
        EXPECT_TRUE(bytes == signals[1].at(name)) << f.name << ": " << name << " differs between 1 and 2 threads";
    }
    fs::remove_all(dir);
}

// Every registered family (FamilyCoverage below checks the list is complete),
// each on a small case of a method with parallel work.
const std::vector<FamilyRun> kRuns = {
    {"bitdepth", "bitdepth -d " + kExamples + "bitdepth/error_diffusion.json"},
    {"hdr", "hdr -d " + kExamples + "hdr/sim2_hdr47.json"},
    {"tonemap", "tonemap"},
    {"lightfield", "lightfield -d " + kExamples + "lightfield/tensor.json"},
    {"multiplanar", "multiplanar -d " + kExamples + "multiplanar/cube.json", true},
    // A quarter of the example's texture: the tessellation and the per-texel
    // reference still run in parallel (257 s under the sanitizers at full size).
    {"curved",
     "curved -d " + kExamples + "curved/sphere_outside.json --set /texture/width=256 --set /texture/height=128 "
     "--set /simulate/image_size=128",
     true},
    {"filmic", "filmic"},
    // Apparent resolution: the projected-gradient solve of 3 sub-frames on a 96x54 panel.
    {"perceptual",
     "perceptual -d " + kExamples + "perceptual/apparent_resolution_text.json --set /panel/width=96 --set /panel/height=54 "
     "--set /apparent_resolution/iterations=10"},
    // The 2x2 monitor wall at half its pixels: four in-process tile ranks rendering a 400-object city.
    {"wall",
     "wall -d " + kExamples + "wall/monitors_2x2.json --set /grid/tile_width=160 --set /grid/tile_height=100", true},
    // Gray-code calibration of one keystoned projector, small.
    {"projector", "projector", false,
     R"({"type": "projector", "method": "calibration", "screen": {"width": 160, "height": 100},
         "projectors": [{"width": 128, "height": 96, "corners": [[4, 2], [150, 6], [156, 96], [2, 98]]}],
         "camera": {"width": 200, "height": 130, "corners": [[5, 8], [190, 4], [196, 126], [2, 120]], "noise": 0.01}})"},
};

INSTANTIATE_TEST_SUITE_P(EveryFamily, ThreadDeterminism, ::testing::ValuesIn(kRuns),
                         [](const auto& run) { return run.param.name; });

TEST(ThreadDeterminismCoverage, EveryRegisteredFamilyIsCovered) {
    const Result r = run_cli("list families");
    ASSERT_EQ(r.code, 0) << r.out;
    for (const auto& f : kRuns) EXPECT_TRUE(contains(r.out, f.name)) << f.name;
    // Each line of the listing starts with a family's name.
    std::istringstream lines(r.out);
    std::string line;
    while (std::getline(lines, line)) {
        const std::string name = line.substr(0, line.find_first_of(" \t"));
        if (name.empty()) continue;
        bool covered = false;
        for (const auto& f : kRuns) covered = covered || f.name == name;
        EXPECT_TRUE(covered) << "family " << name << " has no thread-determinism case";
    }
}
