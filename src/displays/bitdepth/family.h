// The `bitdepth` display family on the contract of src/framework/family.h:
// N-bit content shown on an M-bit panel by mixing panel codes in space and
// time (docs/bitdepth.md).
//
//   generate  N-bit content frames + BitDepthDisplay -> the panel's sub-frames
//             (M-bit codes, K per content frame, in display order)
//   simulate  sub-frames + display + viewer -> what the observer perceives of
//             each content frame (temporal integration, pursuit, the eye's blur)
//   evaluate  perceived + N-bit target -> the metrics of metric_columns()
//
// Memory: Signals hold every sub-frame of the content (frames x K code images)
// and Perceived, per content frame, the K sub-frames' light plus three float
// images: about F·P·(K·(2 + 4) + 12) bytes for F frames of P values. A
// sequence INPUT (a folder or a %0Nd pattern) is streamed (framework/runner.h,
// run_sequence), one content frame at a time, so memory is that of one frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/image.h"
#include "core/quantize.h"
#include "displays/bitdepth/evaluate.h"
#include "displays/bitdepth/mixing.h"
#include "displays/bitdepth/params.h"
#include "framework/family.h"

namespace compdisp::bitdepth {

struct Family {
    using Params = BitDepthDisplay;
    using Content = bitdepth::Content;
    // What the panel shows: sub-frame i (i = frame * K + k) is on screen from
    // i / refresh_hz for 1 / refresh_hz seconds.
    struct Signals {
        std::vector<CodeImage> subframes;  // panel_bits codes, the content's shape, display order
        int subframes_per_frame = 1;       // K
        double refresh_hz = 0;
        double generate_ms = 0;            // set_frame + generate, all sub-frames (ms_per_subframe)
        bool ramp = false;                 // the content was a ramp (details() gives its profile)
        int frames() const { return subframes_per_frame ? int(subframes.size()) / subframes_per_frame : 0; }
        double start_s(std::size_t i) const { return double(i) / refresh_hz; }
    };
    // What the observer sees of one content frame.
    struct FramePercept {
        std::vector<Image> light;  // cd/m² of each of the K sub-frames (for flicker)
        Image time_average;        // their plain mean, no blur (Talbot-Plateau)
        Image percept;             // the observer's filter and the eye's blur, gaze fixed
        Image pursuit;             // the same while pursuing at observer.pursuit_px_per_frame
    };
    struct Perceived {
        std::vector<FramePercept> frames;
    };
    // A streamed sequence's state (framework/family.h, HasStream): the
    // generator with its tables, built once per run.
    struct Stream {
        std::shared_ptr<SubframeGenerator> generator;
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   set_method: a method other than the description's own starts from its default parameters.
    //   comparison: every method, each with its defaults (the description's own keeps its parameters).
    //   load: an image, a folder of frames or a frame pattern quantized to N-bit codes;
    //     without one, the built-in full ramp (16 rows).
    //   evaluate: full: every metric of metric_columns() but ms_per_subframe (a property of
    //     generate: details() and the report). fast: skips csf_noise, flicker and
    //     pursuit_error_lsb (the CSF filtering, the flicker spectrum and the two
    //     pursuit integrations, most of evaluate's time).
    //   write: signals/subframe_NNNNN.png (NNNNN = frame * K + sub-frame); with a
    //     simulation perceived/frame_NNNNN.exr (cd/m²) and .png (sRGB preview).
    //   details: ms_per_subframe, subframes_per_frame, generate_ms; ramps: the profile of
    //     the first frame's time-averaged light along the ramp, in N-bit codes.
    //   demo_cases: 10- and 12-bit ramps and the smooth gradient on an 8- and a 6-bit panel.
    COMPDISP_FAMILY_VERBS;

    // One frame of a sequence (a folder or a %0Nd pattern), streamed.
    static Content load_frame(const ContentRequest& frame, const Params& p) { return load(frame, p); }
    static Stream start_stream(const Params& p);
    // generate with `content`'s first frame as content frame `index` of the sequence.
    static Signals generate_next(const Content& content, const Params& p, Stream& stream, std::size_t index);
};

}  // namespace compdisp::bitdepth
