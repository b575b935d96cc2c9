#include "displays/bitdepth/family.h"
#include "displays/hdr/family.h"
#include "displays/curved/family.h"
#include "displays/filmic/family.h"
#include "displays/lightfield/family.h"
#include "displays/multiplanar/family.h"
#include "displays/projector/family.h"
#include "displays/perceptual/family.h"
#include "displays/wall/family.h"
#include "framework/registry.h"
#include "displays/tonemap/family.h"
#include "framework/runner.h"

namespace compdisp {

void register_builtin_families() {
    static bool done = false;
    if (done) return;
    done = true;
    // One line per display family (docs/architecture.md, "Adding a family").
    register_family<bitdepth::Family>();
    register_family<hdr::Family>();
    register_family<tonemap::Family>();
    register_family<lightfield::Family>();
    register_family<multiplanar::Family>();
    register_family<curved::Family>();
    register_family<filmic::Family>();
    register_family<projector::Family>();
    register_family<perceptual::Family>();
    register_family<wall::Family>();
}

}  // namespace compdisp
