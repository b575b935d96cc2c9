// The viewer flags of the view-dependent families (multiplanar, curved):
// --eye, or --track with a file or a live UDP stream and the options that end
// its recording. Declared once here, read from RunRequest::extras.
#pragma once

#include <vector>

#include "core/config.h"
#include "framework/family.h"
#include "render/viewer.h"

namespace compdisp {

std::vector<FamilyFlag> viewer_flags();

// Parses --eye, loads a --track file or records a --track udp:// stream (its
// warnings go to stderr). UserError for both options at once, a bad eye, a bad
// file, a bad number, or a stream without an end.
render::ViewerOverride viewer_override(const Json& extras);

}  // namespace compdisp
