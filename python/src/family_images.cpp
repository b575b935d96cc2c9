#include "family_images.h"

namespace compdisp::py_bind {

py::dict images_of(const bitdepth::Content& c, py::handle owner) {
    ImageDict d(owner);
    d.add_all("frame", c.frames);
    return d.take();
}
py::dict images_of(const bitdepth::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    d.add_all("subframe", s.subframes);
    return d.take();
}
py::dict images_of(const bitdepth::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    for (std::size_t f = 0; f < q.frames.size(); ++f) {
        const std::string p = "frame" + std::to_string(f) + "_";
        d.add(p + "time_average", q.frames[f].time_average);
        d.add(p + "percept", q.frames[f].percept);
        d.add(p + "pursuit", q.frames[f].pursuit);
    }
    return d.take();
}

py::dict images_of(const hdr::Family::Content& c, py::handle owner) {
    ImageDict d(owner);
    if (c.frames) d.add_all("frame", *c.frames);
    return d.take();
}
py::dict images_of(const hdr::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    for (std::size_t f = 0; s.frames && f < s.frames->size(); ++f) d.add("lcd" + std::to_string(f), s.frame(f).fused.lcd);
    return d.take();
}
py::dict images_of(const hdr::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    for (std::size_t f = 0; q.frames && f < q.frame_count(); ++f) d.add("luminance" + std::to_string(f), q.luminance(f));
    return d.take();
}

py::dict images_of(const tonemap::Family::Content& c, py::handle owner) {
    ImageDict d(owner);
    d.add("scene", c.scene);
    return d.take();
}
py::dict images_of(const tonemap::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    d.add("codes", s.codes);
    return d.take();
}
py::dict images_of(const tonemap::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    d.add("appearance", q.appearance);
    return d.take();
}

py::dict images_of(const lightfield::Family::Content& c, py::handle owner) {
    ImageDict d(owner);
    if (c.lf) d.add_all("view", c.lf->views());
    return d.take();
}
py::dict images_of(const lightfield::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    d.add_all("layer", s.solution.values);        // [frame * layers + layer]
    d.add_all("layer_codes", s.solution.codes);
    d.add_all("backlight", s.solution.backlight);
    return d.take();
}
py::dict images_of(const lightfield::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    d.add_all("view", q.views.views);
    d.add_all("novel", q.novel.views);
    return d.take();
}

py::dict images_of(const multiplanar::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    for (std::size_t f = 0; f < s.frames.size(); ++f) d.add_all("frame" + std::to_string(f) + "_facet", s.frames[f].facets);
    return d.take();
}
py::dict images_of(const multiplanar::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    d.add("viewer", q.viewer);
    d.add("mask", q.mask);
    d.add("ground_truth", q.ground_truth);
    d.add_all("shown", q.shown);
    return d.take();
}

py::dict images_of(const curved::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    d.add_all("texture", s.textures);
    return d.take();
}
py::dict images_of(const curved::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    d.add("shown", q.shown);
    d.add("reference", q.reference);
    d.add("viewer", q.viewer);
    d.add("mask", q.mask);
    d.add("ground_truth", q.ground_truth);
    return d.take();
}

py::dict images_of(const filmic::Family::Content& c, py::handle owner) {
    ImageDict d(owner);
    d.add("color", c.color);
    d.add("depth", c.depth);
    d.add("motion", c.motion);
    return d.take();
}
py::dict images_of(const filmic::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    d.add("codes", s.result.codes);
    d.add("display", s.result.display);
    d.add("optical", s.result.optical);
    return d.take();
}
py::dict images_of(const filmic::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    d.add("appearance", q.appearance);
    d.add("optical", q.optical);
    return d.take();
}

py::dict images_of(const projector::Family::Content& c, py::handle owner) {
    ImageDict d(owner);
    d.add("image", c.image);
    return d.take();
}
py::dict images_of(const projector::Family::Signals& s, py::handle owner) {
    ImageDict d(owner);
    d.add_all("drive", s.drives);
    d.add_all("alpha", s.alpha);
    d.add("attenuation", s.attenuation);
    return d.take();
}
py::dict images_of(const projector::Family::Perceived& q, py::handle owner) {
    ImageDict d(owner);
    d.add("viewer", q.viewer);
    d.add("camera", q.camera);
    return d.take();
}

}  // namespace compdisp::py_bind
