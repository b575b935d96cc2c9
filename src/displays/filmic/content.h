// What the filmic stack takes: scene-linear RGB with depth (and, optionally,
// screen-space motion vectors), from an EXR file or rendered from the
// built-in scene by the double-precision ray caster; and the physically
// correct depth of field of that scene (the accumulation reference).
//
// EXR channel names (docs/filmic.md, "Inputs"), first match wins:
//   colour  R G B | rgba.R … | ViewLayer.Combined.R … | RenderLayer.Combined.R … | <any>.Combined.R …
//   depth   Z | depth.Z | ViewLayer.Depth.Z | RenderLayer.Depth.Z | <any>.Depth.Z | depth.R | depth
//   motion  motion.u/v | forward.u/v | ViewLayer.Vector.X/Y | RenderLayer.Vector.X/Y | <any>.Vector.X/Y
// or separate files (content.depth_file, content.motion_file) with one depth
// channel, or two motion channels (by those names, else the first two).
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/image_io.h"
#include "displays/filmic/params.h"
#include "render/scene.h"

namespace compdisp::filmic {

// A named-channel view of a multi-channel image file (core/image_io.h's
// ChannelImage: path, size, names, interleaved values).
struct ChannelFile : ChannelImage {
    int find(const std::string& name) const;  // index or -1
    Image channels(const std::vector<int>& which) const;  // 1 or 3 of them as an Image
    std::string listing() const;  // "R, G, B, A" for messages
};
ChannelFile read_channels(const std::filesystem::path& path);
// Writes a multi-channel float EXR with these channel names (atomically, as
// every compdisp write): test inputs in Blender's or Nuke's layout.
void write_channels(const ChannelFile& f);

// The channel indices of colour / depth / motion in a file, or empty.
std::optional<std::array<int, 3>> find_color(const ChannelFile& f);
std::optional<int> find_depth(const ChannelFile& f);
std::optional<std::array<int, 2>> find_motion(const ChannelFile& f);

// The built-in scene: a street of boxes and spheres from 1.5 m to 30 m with
// small bright lamps (albedo far above 1: HDR highlights for flare and bokeh),
// in metres, the camera at the origin looking down −z. `night` dims the
// ambient light and brightens the lamps.
render::Scene builtin_street(bool night = false);

// One frame rendered by the ray caster through the thin lens's pinhole
// (the lens centre), the field of view of the focused lens (lens.h).
struct RenderedFrame {
    Image color;  // scene-linear RGB
    Image depth;  // metres along the optical axis (1 channel); 1e4 where nothing is hit
};
RenderedFrame render_pinhole(const render::Scene& scene, const CameraParams& cam, int width, int height);

// The physically correct depth of field: the scene rendered through `samples`
// points of the aperture polygon (the same pattern as the gather's, radius
// f / 2N), every ray aimed at the pixel's point on the focal plane, averaged
// with the points' area shares.
Image render_accumulation(const render::Scene& scene, const CameraParams& cam, const DofParams& dof, int width,
                          int height, int samples);

// The exact motion vectors of a camera trucking `truck_m` metres per frame to
// its right over a scene of this depth: (-f_px·s/z, 0, 0) pixels per frame.
Image truck_motion(const Image& depth_m, const CameraParams& cam, double truck_m);
// The temporal-supersampling reference of that motion: the scene rendered
// through the pinhole moved by truck_m·t for every sub-frame time t, averaged.
Image render_truck_reference(const render::Scene& scene, const CameraParams& cam, int width, int height,
                             double truck_m, const std::vector<double>& times);

// The content of one run.
struct FilmicContent {
    Image color;   // scene-linear RGB
    Image depth;   // metres (1 channel), empty when the input has none
    Image motion;  // pixels per frame, (u, v, 0), empty when none
    std::string label;
    std::shared_ptr<const render::Scene> scene;  // the built-in scene (ground truth available), else null

    // The accumulation reference for (camera, aperture, samples), computed once and
    // shared by every method of a comparison.
    const Image& reference(const CameraParams& cam, const DofParams& dof, int samples) const;
    // The temporal reference of the built-in camera truck for a shutter open for
    // `extent` content frames, `subframes` renderings, computed once likewise.
    const Image& motion_reference(const CameraParams& cam, double truck_m, double extent, int subframes) const;

private:
    struct Cache {
        std::mutex mutex;
        std::string key;
        Image image;
    };
    std::shared_ptr<Cache> cache_ = std::make_shared<Cache>();
    std::shared_ptr<Cache> motion_cache_ = std::make_shared<Cache>();
};

// INPUT (an EXR with the channels above, or any image for colour only) with
// the description's content options; refuses a missing depth when depth of
// field needs it and motion vectors of another size.
FilmicContent load_content_file(const std::filesystem::path& path, const FilmicParams& p);
FilmicContent builtin_content(const FilmicParams& p, bool night = false);

}  // namespace compdisp::filmic
