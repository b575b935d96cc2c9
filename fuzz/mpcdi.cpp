// The MPCDI reader (projector::parse_mpcdi, then import_calibration against a
// setup of the file's own regions): the XML and the warp PFM, or a whole
// .mpcdi zip archive. An input that starts with "PK" is an archive; any other
// is mpcdi.xml, optionally followed by "\n%%PFM%%\n" and the bytes served
// for every .pfm the XML names (a .png it names gets a fixed 4x4 grey map).
#include <string>

#include "core/image_io.h"
#include "displays/projector/mpcdi.h"
#include "fuzz_util.h"

namespace {

using namespace compdisp;
using namespace compdisp::projector;

void use(const Mpcdi& m) {
    // A setup whose canvas and projectors are the file's: the fit and the map decoding run.
    Setup s;
    s.source = "setup.json";
    s.screen.width = m.buffer_width, s.screen.height = m.buffer_height;
    for (const MpcdiRegion& r : m.regions) {
        ProjectorSpec p;
        p.width = r.width, p.height = r.height;
        s.projectors.push_back(p);
    }
    (void)import_calibration(m, s, "fuzz.mpcdi");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const std::string png = encode_png_bytes(CodeImage(4, 4, 1, 8));
    const std::string in(reinterpret_cast<const char*>(data), size);
    fuzz::expect_user_errors_only([&] {
        if (in.rfind("PK", 0) == 0) {
            const MpcdiFiles files = unzip_archive(in, "fuzz.mpcdi");
            use(parse_mpcdi(
                [&](const std::string& name) {
                    const auto it = files.find(name);
                    if (it == files.end()) throw_file_error("fuzz.mpcdi:" + name, "no such file in the archive");
                    return it->second;
                },
                "fuzz.mpcdi"));
            return;
        }
        const std::string sep = "\n%%PFM%%\n";
        const std::size_t at = in.find(sep);
        const std::string xml = in.substr(0, at), pfm = at == std::string::npos ? "" : in.substr(at + sep.size());
        use(parse_mpcdi(
            [&](const std::string& name) {
                if (name == "mpcdi.xml") return xml;
                if (name.size() > 4 && name.substr(name.size() - 4) == ".pfm") return pfm;
                if (name.size() > 4 && name.substr(name.size() - 4) == ".png") return png;
                throw_file_error("fuzz/" + name, "no such file");
            },
            "fuzz"));
    });
    return 0;
}
