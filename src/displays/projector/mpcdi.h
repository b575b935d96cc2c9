// VESA MPCDI (Multiple Projection Common Data Interchange, v2.0), the 2D-media
// profile ("2d", geometry level 1): the form in which calibration tools hand
// warps and blend maps to media servers (docs/projector.md, "Interop").
//
// One display, one buffer (the canvas), one region per projector:
//   mpcdi.xml           <MPCDI profile="2d" geometry="1" version="2.0">
//                         <display><buffer id xResolution yResolution>
//                           <region id x y xsize ysize xResolution yResolution/>
//                         <files><fileset region="id">
//                           <geometryWarpFile><path/><interpolation>linear</interpolation>
//                           <alphaMap><path/><componentDepth>1</componentDepth><bitDepth>8</bitDepth>
//                                     <gammaEmbedded>γ</gammaEmbedded>
//                           <betaMap> (read and checked; no method computes one)
//   <region>_warp.pfm   3-channel float PFM: per grid node of the projector's
//                       frame, the (x, y) it shows, normalized to [0, 1] over the
//                       region (third channel 0); little-endian (scale -1), rows
//                       bottom to top as PFM defines
//   <region>_alpha.png  8-bit grey at the projector's resolution:
//                       code = 255 · α^(1/γ), γ recorded as gammaEmbedded
// Region x, y, xsize, ysize are fractions of the buffer (origin top left,
// y down). The grid has a node every 16 projector pixels plus the far edge;
// node (i, j) of an n x m grid sits at projector position
// (i · W / (n - 1), j · H / (m - 1)) (frame edges, pixel units).
//
// The reader takes a folder or a .mpcdi zip archive (the same files at its
// root) and checks every element, attribute, file and value it uses.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/quantize.h"
#include "displays/projector/model.h"

namespace compdisp::projector {

struct MpcdiRegion {
    std::string id;
    int width = 0, height = 0;  // xResolution, yResolution: the projector's pixels
    double x = 0, y = 0, xsize = 1, ysize = 1;  // on the buffer, fractions
    int grid_width = 0, grid_height = 0;
    std::vector<float> warp;  // grid_width x grid_height x 2: (x, y) over the region, top row first
    CodeImage alpha;          // 1 channel, width x height; empty: no alphaMap (α = 1)
    double alpha_gamma = 1.0; // gammaEmbedded
    CodeImage beta;           // 1 channel, when the file has a betaMap (not applied)
};

struct Mpcdi {
    int buffer_width = 0, buffer_height = 0;
    std::vector<MpcdiRegion> regions;
};

// Files by name (relative to the folder or the archive root) -> bytes.
using MpcdiFiles = std::map<std::string, std::string>;

// The files of an MPCDI folder (mpcdi.xml, each region's PFM and PNG).
MpcdiFiles encode_mpcdi(const Mpcdi& m);
// Those files as a zip archive (deflated; minizip), and back. `source` names
// the archive in errors; every entry's size is checked against the text limit
// before it is inflated.
std::string zip_archive(const MpcdiFiles& files);
MpcdiFiles unzip_archive(const std::string& bytes, const std::string& source);

// The reader on files held by name: `read(name)` gives a file's bytes or throws
// (a missing file). `source` (the folder or archive) prefixes file names in errors.
using MpcdiReadFn = std::function<std::string(const std::string& name)>;
Mpcdi parse_mpcdi(const MpcdiReadFn& read, const std::string& source);
// A folder holding mpcdi.xml, or a .mpcdi archive.
Mpcdi read_mpcdi(const std::filesystem::path& path);

// PFM (Portable Float Map): 3 channels, values top row first in memory.
std::string encode_pfm(int width, int height, const std::vector<float>& rgb);
struct Pfm {
    int width = 0, height = 0, channels = 0;
    std::vector<float> values;  // top row first
};
// Checks the header (PF / Pf, sizes within the image limit, a non-zero scale)
// and the data length; a negative scale is little-endian.
Pfm decode_pfm(const std::string& bytes, const std::string& name);

// The calibration of a setup as MPCDI: the estimated homographies (projector
// -> canvas), each projector's blend map in its own pixels (linear, 1 or 3
// channels: channel 0 is used) and the gamma to embed in it.
Mpcdi mpcdi_from_calibration(const Setup& s, const std::vector<Mat3>& to_canvas, const std::vector<Image>& alpha,
                             const std::vector<double>& gamma);

// An MPCDI calibration applied to a setup: per projector the homography fitted
// (least squares) to its warp grid, its blend map (linear, projector size) and
// embedded gamma. The regions must match the projectors (count, resolution);
// a warp that is no homography (more than `max_fit_px` canvas pixels off) is
// refused: the model's projectors are pinhole devices on a planar screen.
struct ImportedCalibration {
    std::string source;
    std::vector<Mat3> to_canvas;
    std::vector<Image> alpha;
    std::vector<double> gamma;
    std::vector<double> fit_rms_px;  // canvas pixels
};
ImportedCalibration import_calibration(const Mpcdi& m, const Setup& s, const std::string& source,
                                       double max_fit_px = 1.0);

}  // namespace compdisp::projector
