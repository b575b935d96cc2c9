#include <gtest/gtest.h>

#include "core/config.h"
#include "core/error.h"
#include "test_util.h"

using namespace compdisp;

namespace {
std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(Config, ReadsTypedFieldsWithCommentsAndDefaults) {
    const Config c = Config::parse(R"({
        // a panel
        "type": "bitdepth",
        "panel": { "bits": 8, "peak_nits": 250.5, /* block comment */ "eotf": "srgb" },
        "views": [ {"x": 1}, {"x": 2} ],
        "eye": [0, 0.5, 2]
    })", "d.json");
    const ConfigNode r = c.root();
    EXPECT_EQ(r.require_string("type"), "bitdepth");
    const ConfigNode panel = r.child("panel");
    EXPECT_EQ(panel.integer("bits", 6, 1, 16), 8);
    EXPECT_DOUBLE_EQ(panel.number("peak_nits", 100, Range::positive()), 250.5);
    EXPECT_EQ(panel.string("eotf", "gamma", {"srgb", "gamma"}), "srgb");
    EXPECT_EQ(panel.integer("refresh_hz", 60, 1, 1000), 60);  // default for a missing key
    const auto views = r.children("views");
    ASSERT_EQ(views.size(), 2u);
    EXPECT_EQ(views[0].integer("x", 0, 0, 9), 1);
    EXPECT_EQ(views[1].integer("x", 0, 0, 9), 2);
    EXPECT_EQ(r.numbers("eye", {}, 3), (std::vector<double>{0, 0.5, 2}));
    EXPECT_NO_THROW(c.require_all_keys_known());
    // A missing child object yields defaults.
    EXPECT_EQ(r.child("absent").integer("n", 3, 0, 9), 3);
}

TEST(Config, OutOfRangeNamesFileFieldRangeAndValue) {
    const Config c = Config::parse(R"({"panel": {"bits": 20}})", "display.json");
    EXPECT_EQ(error_of([&] { c.root().child("panel").integer("bits", 8, 1, 16); }),
              "display.json: /panel/bits: value out of range; allowed: an integer in [1, 16]; found: 20");
}

TEST(Config, WrongTypesAreErrors) {
    const Config c = Config::parse(R"({"a": "x", "b": 1.5, "c": [1, "y"], "d": 3, "e": "q"})", "f.json");
    const ConfigNode r = c.root();
    EXPECT_NE(error_of([&] { r.number("a", 0); }).find("/a: wrong type"), std::string::npos);
    EXPECT_NE(error_of([&] { r.integer("b", 0, 0, 9); }).find("/b: wrong type"), std::string::npos);
    EXPECT_NE(error_of([&] { r.numbers("c", {}, 2); }).find("/c/1: wrong type"), std::string::npos);
    EXPECT_NE(error_of([&] { r.child("d"); }).find("a JSON object"), std::string::npos);
    EXPECT_NE(error_of([&] { r.string("e", "", {"p", "r"}); }).find("allowed: one of p, r; found: \"q\""),
              std::string::npos);
    EXPECT_NE(error_of([&] { r.require_number("zz"); }).find("/zz: required key is missing"), std::string::npos);
    EXPECT_NE(error_of([&] { r.number("d", 0, Range::positive()); r.number("d", 0, {0, 2}); }).find("[0, 2]"),
              std::string::npos);
}

TEST(Config, UnknownKeysAreReportedWithTheKnownOnes) {
    const Config c = Config::parse(R"({"panel": {"bits": 8, "bitz": 6}})", "d.json");
    c.root().child("panel").integer("bits", 8, 1, 16);
    const std::string m = error_of([&] { c.require_all_keys_known(); });
    EXPECT_EQ(m, "d.json: /panel/bitz: unknown key; allowed: bits; found: bitz");
}

TEST(Config, SyntaxErrorsNameTheFileAndPosition) {
    const std::string m = error_of([] { Config::parse("{\"a\": 1,, }", "broken.json"); });
    EXPECT_NE(m.find("broken.json: invalid JSON"), std::string::npos);
    EXPECT_NE(m.find("line 1"), std::string::npos);
    EXPECT_NE(error_of([] { Config::parse("[1, 2]", "arr.json"); }).find("top level must be an object"),
              std::string::npos);
    EXPECT_NE(error_of([] { Config::load("/nonexistent/dir/x.json"); }).find("no such file"), std::string::npos);
}

// Found by fuzz_lightfield_manifest: nlohmann throws out_of_range (not
// parse_error) for a number beyond double, which escaped as an internal error.
TEST(Config, NumbersBeyondDoubleAreInvalidJsonNotAnInternalError) {
    const std::string m = error_of([] { Config::parse("{\"rows\": 11e308}", "big.json"); });
    EXPECT_NE(m.find("big.json: invalid JSON: number overflow parsing '11e308'"), std::string::npos) << m;
}

TEST(Config, FilePathsResolveAgainstTheConfigFolder) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    compdisp::test_util::write_bytes(dir / "c.json", R"({"psf": "psf.exr", "abs": "/x/y.png"})");
    const Config c = Config::load(dir / "c.json");
    EXPECT_EQ(c.root().file_path("psf"), dir / "psf.exr");
    EXPECT_EQ(c.root().file_path("abs"), std::filesystem::path("/x/y.png"));
}
