// The one command-line grammar, flag by flag, on every family: --help lists
// the methods, -m / --set / --eval / -o / unknown flags are checked the same
// way everywhere (exit 2, one line, no output), and --eval none either writes
// only the signals or, for a family not yet on the contract, says so.
#include <sstream>

#include "cli_util.h"

using namespace compdisp::test_util::family_cli;
namespace fs = std::filesystem;

namespace {

const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/";

struct FamilyCase {
    std::string type;
    std::string display;  // -d argument ("" : the family's default display)
    std::string bad_set;  // a --set that parse refuses
    std::string bad_set_message;
    bool eval_none;       // on the contract: --eval none writes signals only
};

const std::vector<FamilyCase>& families() {
    static const std::vector<FamilyCase> cases = {
        {"bitdepth", "", "/panel/bits=40", "(--set /panel/bits): /panel/bits: value out of range", true},
        {"hdr", kExamples + "hdr/sim2_hdr47.json", "/lcd/bits=0", "(--set /lcd/bits): /lcd/bits: value out of range",
         true},
        {"tonemap", "", "/display/bits=17", "(--set /display/bits): /display/bits: value out of range", true},
        {"lightfield", "", "/method=\"holographic\"", "/method: unknown light field display method", true},
        {"multiplanar", kExamples + "multiplanar/cube.json", "/panel_bits=0",
         "(--set /panel_bits): /panel_bits: value out of range", true},
        {"curved", kExamples + "curved/sphere_outside.json", "/surface/radius=-1",
         "(--set /surface/radius): /surface/radius: value out of range", true},
        {"filmic", kExamples + "filmic/game_default.json", "/camera/f_number=0",
         "(--set /camera/f_number): /camera/f_number: value out of range", true},
        {"projector", "", "/screen/width=8", "(--set /screen/width): /screen/width: value out of range", true},
        {"perceptual", "", "/panel/bits=0", "(--set /panel/bits): /panel/bits: value out of range", true},
        {"wall", "", "/grid/rows=0", "(--set /grid/rows): /grid/rows: value out of range", true},
    };
    return cases;
}

std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) out.push_back(line);
    return out;
}

std::string with_display(const FamilyCase& f) { return f.type + (f.display.empty() ? "" : " -d " + f.display); }

}  // namespace

TEST(Grammar, ListNamesEveryFamilyAndItsMethods) {
    const Result r = run("list");
    ASSERT_EQ(r.code, 0) << r.out;
    const auto listed = lines(r.out);
    ASSERT_EQ(listed.size(), families().size()) << r.out;
    for (const auto& f : families()) {
        EXPECT_TRUE(contains(r.out, f.type + "  ")) << f.type;
        const Result m = run("list methods " + f.type);
        ASSERT_EQ(m.code, 0) << m.out;
        const auto methods = lines(m.out);
        EXPECT_GE(methods.size(), 1u) << f.type;
        // --help lists each method with its one line.
        const Result help = run(f.type + " --help");
        ASSERT_EQ(help.code, 0) << help.out;
        for (const auto& line : methods) {
            const std::string name = line.substr(0, line.find("  "));
            EXPECT_TRUE(contains(help.out, name + ": ")) << f.type << " --help lacks " << name;
        }
        for (const char* flag : {"--display", "--output", "--method", "--compare-all", "--set", "--eval", "--force",
                                 "--encoding", "--fit", "--negative", "--scene-fit"})
            EXPECT_TRUE(contains(help.out, flag)) << f.type << " --help lacks " << flag;
    }
    EXPECT_TRUE(contains(run("list demo-sections").out, "metrics"));
    EXPECT_TRUE(contains(run("list presets").out, "lcd_office  tonemap"));
    EXPECT_TRUE(contains(run("list metrics").out, "psnr"));
    const Result bad = run("list everything");
    EXPECT_EQ(bad.code, 2) << bad.out;
    EXPECT_TRUE(contains(bad.out, "list: nothing of that kind to list; allowed: families, methods FAMILY")) << bad.out;
}

TEST(Grammar, EveryFlagIsCheckedTheSameWayOnEveryFamily) {
    const auto dir = fresh_temp_dir();
    const auto out = dir / "out";
    for (const auto& f : families()) {
        const std::string cmd = with_display(f);
        const std::vector<BadInputCase> cases = {
            {cmd + " -m no_such_method", "-m/--method: unknown " + f.type + " method; allowed: "},
            {cmd + " --eval slow", "--eval: unknown evaluation mode; allowed: one of full, fast, none; found: \"slow\""},
            {cmd + " --set no_pointer", "--set: bad override; allowed: PATH=VALUE"},
            {cmd + " --set " + f.bad_set, f.bad_set_message},
            {cmd + " --fit stretch", "--fit"},
            {cmd + " --encoding gamma:-1", "--encoding"},
            {cmd + " --negative ignore", "--negative"},
            {cmd + " --scene-fit maybe", "--scene-fit"},
            {cmd + " --no-such-flag", "compdisp: error: usage: "},
        };
        expect_bad_inputs(cases, out);
        // -o is required, with the same one-line error.
        const Result no_out = run(cmd);
        EXPECT_EQ(no_out.code, 2) << f.type << ": " << no_out.out;
        EXPECT_TRUE(contains(no_out.out, "-o/--output: compdisp " + f.type + " needs -o DIR")) << no_out.out;
        // `run` takes the same options for a description of this family.
        if (!f.display.empty()) {
            const Result r = run("run " + f.display + " --set " + f.bad_set + " -o " + out.string());
            EXPECT_EQ(r.code, 2) << r.out;
            EXPECT_TRUE(contains(r.out, f.bad_set_message)) << r.out;
            EXPECT_FALSE(fs::exists(out));
        }
    }
}

TEST(Grammar, EvalNoneWritesSignalsOnlyOrIsRefusedClearly) {
    const auto dir = fresh_temp_dir();
    for (const auto& f : families()) {
        const auto out = dir / f.type;
        const Result r = run(with_display(f) + " --eval none -o " + out.string());
        if (f.eval_none) {
            ASSERT_EQ(r.code, 0) << f.type << ": " << r.out;
            EXPECT_FALSE(fs::is_empty(out / "signals")) << f.type;
            EXPECT_TRUE(fs::is_empty(out / "perceived")) << f.type;  // no simulation
            EXPECT_EQ(report(out)["eval"], "none");
        } else {
            EXPECT_EQ(r.code, 2) << f.type << ": " << r.out;
            EXPECT_TRUE(contains(r.out, "--eval: not supported by this family yet")) << r.out;
            EXPECT_FALSE(fs::exists(out));
        }
    }
}

// A --set of a field that no reader asks for is an unknown key, named with the flag.
TEST(Grammar, SetOfAnUnknownFieldIsRefusedBeforeAnyWork) {
    const auto dir = fresh_temp_dir();
    const Result r = run("tonemap --set /display/peak_nitz=300 -o " + (dir / "o").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "(--set /display/peak_nitz): /display/peak_nitz: unknown key; allowed: ")) << r.out;
    EXPECT_FALSE(fs::exists(dir / "o"));
    // And a --set through a scalar is refused rather than replacing it.
    const Result s = run("tonemap --set /type/x=1 -o " + (dir / "o").string());
    EXPECT_EQ(s.code, 2) << s.out;
    EXPECT_TRUE(contains(s.out, "--set cannot descend here")) << s.out;
}
