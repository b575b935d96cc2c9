// Upper bounds on sizes that come from input files (an image header's width x
// height x channels, a light field's view count, a scene's vertex count, a LUT's
// length, a text file's length). A damaged or hostile file can claim any size;
// every such size is checked here before anything is allocated for it, so the
// user gets one line naming the file and the size instead of std::bad_alloc.
// Each limit has a default (docs/hardening.md) and is raised or lowered with
// an environment variable COMPDISP_MAX_<NAME> (a positive integer).
#pragma once

#include <cstdint>
#include <string>

namespace compdisp {

enum class Limit {
    image_values,      // width x height x channels of one image (float32 each)
    text_bytes,        // one text input: a JSON description, a CSV track, a LUT
    lightfield_views,  // rows x cols of a light field
    mesh_vertices,     // vertices of one scene (loaded meshes and procedural shapes)
    lut_entries,       // values in a LUT / response-curve file
};

// The limit in force: the default, or the value of its environment variable.
// A malformed variable is a UserError naming it.
std::uint64_t input_limit(Limit which);

// The environment variable that overrides a limit ("COMPDISP_MAX_IMAGE_VALUES").
std::string limit_variable(Limit which);

// Throws UserError "FILE: WHAT: size over the limit ...; allowed: at most N (raise
// with VAR); found: CLAIMED" when `claimed` exceeds the limit.
void require_within_limit(Limit which, std::uint64_t claimed, const std::string& file, const std::string& what);

}  // namespace compdisp
