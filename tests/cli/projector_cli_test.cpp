// The projector CLI end to end: every example runs (at a quarter size), the
// outputs are where docs/projector.md says, and each bad input is one line,
// exit 2, no output directory.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using namespace compdisp::test_util::family_cli;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("projector", name); }

// An example rewritten at `k` times its size (canvas, projectors, camera, corners).
nlohmann::json scaled(const fs::path& file, double k) {
    std::ifstream in(file);
    auto j = nlohmann::json::parse(in, nullptr, true, true);
    auto scale_int = [k](nlohmann::json& o, const char* key) {
        if (o.contains(key)) o[key] = std::max(16, int(o[key].get<int>() * k));
    };
    auto scale_corners = [k](nlohmann::json& o) {
        if (o.contains("corners"))
            for (auto& p : o["corners"]) p = {p[0].get<double>() * k, p[1].get<double>() * k};
    };
    scale_int(j["screen"], "width"), scale_int(j["screen"], "height");
    for (auto& p : j["projectors"]) scale_int(p, "width"), scale_int(p, "height"), scale_corners(p);
    scale_int(j["camera"], "width"), scale_int(j["camera"], "height"), scale_corners(j["camera"]);
    if (j["screen"].contains("reflectance") && j["screen"]["reflectance"].is_string() &&
        j["screen"]["reflectance"].get<std::string>().rfind("builtin:", 0) != 0)
        ADD_FAILURE() << "examples use built-in reflectances so that they scale";
    return j;
}

// An example that imports a file (a Splash configuration, an MPCDI archive)
// keeps its size (the file fixes the projectors' resolutions); its paths are
// made absolute so that it runs from the test's folder.
bool imports_a_file(const nlohmann::json& j) {
    return j["projectors"].is_object() || (j.contains("calibration") && j["calibration"].contains("mpcdi"));
}
nlohmann::json prepared(const fs::path& file) {
    std::ifstream in(file);
    auto j = nlohmann::json::parse(in, nullptr, true, true);
    if (!imports_a_file(j)) return scaled(file, 0.25);
    if (j["projectors"].is_object()) j["projectors"]["splash"] = (file.parent_path() / j["projectors"]["splash"].get<std::string>()).string();
    if (j.contains("calibration")) j["calibration"]["mpcdi"] = (file.parent_path() / j["calibration"]["mpcdi"].get<std::string>()).string();
    return j;
}

std::string edit(std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? text : text.replace(at, from.size(), to);
}
}  // namespace

TEST(ProjectorCli, EveryExampleRunsAndWritesItsOutputs) {
    const fs::path dir = temp_dir("examples");
    int n = 0;
    for (const auto& entry : fs::directory_iterator(fs::path(COMPDISP_SOURCE_DIR) / "examples/projector")) {
        if (entry.path().extension() != ".json") continue;
        const fs::path small = write_text(dir, entry.path().filename().string(), prepared(entry.path()).dump());
        const fs::path out = dir / ("out_" + entry.path().stem().string());
        const auto r = run("run " + small.string() + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << entry.path() << ": " << r.out;
        EXPECT_TRUE(fs::exists(out / "signals/projector_0.png")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "signals/calibration.json")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "perceived/camera.png")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "perceived/viewer.exr")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "report.html")) << entry.path();
        const auto m = first_section_data(out)["metrics"];
        EXPECT_LE(m["calibration_rms_px"].get<double>(), 0.5) << entry.path();
        ++n;
    }
    EXPECT_GE(n, 6);
    fs::remove_all(dir);
}

TEST(ProjectorCli, MpcdiExportedByOneRunCalibratesAnother) {
    const fs::path dir = temp_dir("mpcdi");
    auto wall = scaled(fs::path(COMPDISP_SOURCE_DIR) / "examples/projector/wall.json", 0.25);
    const fs::path setup = write_text(dir, "wall.json", wall.dump());
    auto r = run("run " + setup.string() + " --eval fast -o " + (dir / "a").string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (const char* f : {"mpcdi/mpcdi.xml", "mpcdi/projector0_warp.pfm", "mpcdi/projector1_alpha.png", "calibration.mpcdi"})
        EXPECT_TRUE(fs::exists(dir / "a/signals" / f)) << f;
    EXPECT_NE(read_bytes(dir / "a/signals/mpcdi/mpcdi.xml").find(R"(<MPCDI profile="2d" geometry="1" version="2.0">)"),
              std::string::npos);
    // The archive, and the folder: the same calibration played back.
    for (const char* source : {"calibration.mpcdi", "mpcdi"}) {
        wall["calibration"] = {{"mpcdi", (dir / "a/signals" / source).string()}};
        const fs::path again = write_text(dir, "again.json", wall.dump());
        const fs::path out = dir / (std::string("b_") + source);
        r = run("run " + again.string() + " --eval fast -o " + out.string());
        ASSERT_EQ(r.code, 0) << r.out;
        const auto a = first_section_data(dir / "a"), b = first_section_data(out);
        EXPECT_EQ(b["details"]["captures"].get<int>(), 0) << source;  // no structured light
        EXPECT_NEAR(b["metrics"]["viewer_psnr_db"].get<double>(), a["metrics"]["viewer_psnr_db"].get<double>(), 0.2) << source;
        EXPECT_NEAR(b["metrics"]["seam_pu21_max"].get<double>(), a["metrics"]["seam_pu21_max"].get<double>(), 0.1) << source;
    }
    fs::remove_all(dir);
}

TEST(ProjectorCli, BadInteropFilesAreOneClearLine) {
    const fs::path dir = temp_dir("bad_interop");
    const fs::path out = dir / "out";
    const fs::path ex = fs::path(COMPDISP_SOURCE_DIR) / "examples/projector";
    // An MPCDI folder copied from the example's archive: edited, or short of a file.
    const auto wall = prepared(ex / "wall_mpcdi.json");
    ASSERT_EQ(run("run " + write_text(dir, "w.json", wall.dump()).string() + " --eval none -o " + (dir / "a").string()).code, 0);
    const std::string xml = read_bytes(dir / "a/signals/mpcdi/mpcdi.xml");
    auto folder = [&](const std::string& name, const std::string& text, const char* drop = nullptr) {
        fs::create_directories(dir / name);
        for (const auto& e : fs::directory_iterator(dir / "a/signals/mpcdi")) fs::copy_file(e.path(), dir / name / e.path().filename());
        write_bytes(dir / name / "mpcdi.xml", text);
        if (drop) fs::remove(dir / name / drop);
        auto j = wall;
        j["calibration"]["mpcdi"] = (dir / name).string();
        return write_text(dir, name + ".json", j.dump()).string();
    };
    const std::string outside = folder("outside", edit(xml, R"(region id="projector1" x="0.4)", R"(region id="projector1" x="0.9)"));
    const std::string profile = folder("profile", edit(xml, R"(profile="2d")", R"(profile="sl")"));
    const std::string missing = folder("missing", xml, "projector0_alpha.png");
    // A Splash camera without an eye.
    std::string splash = read_bytes(ex / "interop/splash_two_projectors.json");
    splash = edit(splash, R"("eye": [2.42, 0.72, -2.1], )", "");
    write_bytes(dir / "noeye.json", splash);
    auto sj = prepared(ex / "splash_wall.json");
    sj["projectors"]["splash"] = (dir / "noeye.json").string();
    const fs::path noeye = write_text(dir, "splash.json", sj.dump());
    const std::vector<BadInputCase> cases = {
        {"run " + outside, "outside/mpcdi.xml: /MPCDI/display/buffer/region[2]@xsize: region outside the buffer; allowed: x + xsize <= 1"},
        {"run " + profile, "profile/mpcdi.xml: /MPCDI@profile: unsupported profile; allowed: \"2d\""},
        {"run " + missing, "missing/projector0_alpha.png: no such file"},
        {"run " + noeye.string(), "noeye.json: /local/proj_right/eye: missing; allowed: an array of 3 numbers"},
    };
    expect_bad_inputs(cases, out);
    fs::remove_all(dir);
}

TEST(ProjectorCli, CompareAllRunsEveryMethod) {
    const fs::path dir = temp_dir("compare");
    const fs::path setup = write_text(dir, "wall.json", scaled(fs::path(COMPDISP_SOURCE_DIR) / "examples/projector/wall.json", 0.25).dump());
    const auto r = run("projector -d " + setup.string() + " --compare-all --eval fast -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto cmp = first_section_data(dir / "out")["comparison"];
    for (const char* m : {"calibration", "blending", "compensation", "convergence", "defocus"}) EXPECT_TRUE(cmp.contains(m)) << m;
    EXPECT_LT(cmp["blending"]["metrics"]["seam_pu21_max"].get<double>(),
              cmp["calibration"]["metrics"]["seam_pu21_max"].get<double>());
    fs::remove_all(dir);
}

TEST(ProjectorCli, BadInputIsOneClearLine) {
    const fs::path dir = temp_dir("bad");
    const fs::path out = dir / "out";
    const std::string head = R"({"type": "projector", "screen": {"width": 64, "height": 48)";
    const std::string ok_projector = R"({"width": 64, "height": 48, "corners": [[0,0],[64,0],[64,48],[0,48]]})";
    const fs::path off = write_text(dir, "off.json", head + R"(}, "projectors": [{"width": 32, "height": 24, "corners": [[100,0],[140,0],[140,30],[100,30]]}]})");
    const fs::path singular = write_text(dir, "singular.json", head + R"(}, "projectors": [{"width": 32, "height": 24, "homography": [1,2,3,2,4,6,1,2,3]}]})");
    const fs::path psf = write_text(dir, "psf.json", head + R"(}, "projectors": [{"width": 32, "height": 24, "corners": [[0,0],[64,0],[64,48],[0,48]], "defocus_sigma": 20}]})");
    // A reflectance image of the wrong size: the canvas is 64x48, the file 16x16.
    std::string pgm = "P2\n16 16\n255\n";
    for (int i = 0; i < 256; ++i) pgm += "128\n";
    write_bytes(dir / "tiny.pgm", pgm);
    const fs::path refl = write_text(dir, "refl.json", head + R"(, "reflectance": "tiny.pgm"}, "projectors": [)" + ok_projector + "]}");
    const std::vector<BadInputCase> cases = {
        {"run " + off.string(), "/projectors/0/corners: projector does not overlap the canvas"},
        {"run " + singular.string(), "/projectors/0/homography: singular homography"},
        {"run " + psf.string(), "/projectors/0/defocus_sigma: value out of range"},
        {"run " + refl.string(), "reflectance image of the wrong size"},
    };
    expect_bad_inputs(cases, out);
    fs::remove_all(dir);
}
