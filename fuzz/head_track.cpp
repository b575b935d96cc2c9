// Head-track files (render::HeadTrack::load): the first byte picks CSV or JSON,
// the rest is the file. A loaded track is also interpolated and predicted.
#include "fuzz_util.h"
#include "render/head_track.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace compdisp;
    if (size == 0) return 0;
    const char* name = (data[0] & 1) ? "track.json" : "track.csv";
    const auto path = fuzz::write_scratch(name, data + 1, size - 1);
    fuzz::expect_user_errors_only([&] {
        const render::HeadTrack track = render::HeadTrack::load(path);
        if (track.empty()) return;
        (void)track.eye_at(0.5 * (track.start() + track.end()));
        (void)track.predict(track.end(), 0.02);
    });
    return 0;
}
