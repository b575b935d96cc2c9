// compdisp.lightfield beyond the generic verbs: Signals made from layer
// patterns computed in Python, so that a method written in Python is scored
// by compdisp's own simulation and metrics (docs/python.md, the walkthrough).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include "displays/lightfield/family.h"
#include "displays/lightfield/methods.h"
#include "numpy_image.h"

namespace compdisp::py_bind {

namespace py = pybind11;
using LF = lightfield::Family;

void bind_lightfield_extras(py::module_& parent) {
    py::module_ m = parent.attr("lightfield").cast<py::module_>();
    m.def(
        "layer_shape",
        [](const LF::Content& c, const LF::Params& p) {
            const lightfield::LightFieldDisplay d = lightfield::resolve(p, c);
            return py::make_tuple(lightfield::layer_height(d, c.lf->height()), lightfield::layer_width(d, c.lf->width()),
                                  c.lf->channels(), int(d.depths_mm.size()), d.frames);
        },
        py::arg("content"), py::arg("params"),
        "layer_shape(content: Content, params: Params) -> tuple[int, int, int, int, int]\n\n"
        "(height, width, channels, layers, frames) of the layer patterns the display takes for this content.");
    m.def(
        "signals_from_layers",
        [](const LF::Content& c, const LF::Params& p, const std::vector<FloatArray>& layers, double brightness) {
            const lightfield::LightFieldDisplay d = lightfield::resolve(p, c);
            if (d.directional_backlight)
                throw py::value_error("signals_from_layers: displays with a uniform backlight only (this one is directional)");
            const int K = int(d.depths_mm.size()), M = d.frames;
            const int W = lightfield::layer_width(d, c.lf->width()), H = lightfield::layer_height(d, c.lf->height());
            const int C = c.lf->channels();
            if (int(layers.size()) != K * M)
                throw py::value_error(fmt::format("layers: {} layers x {} frames = {} arrays, frame-major ([m * {} + k]); "
                                                  "found {}", K, M, K * M, K, layers.size()));
            if (!(brightness > 0 && brightness <= 1))
                throw py::value_error(fmt::format("brightness: (0, 1]; found {}", brightness));
            lightfield::Solution s;
            s.frames = M;
            s.layers = K;
            s.brightness = brightness;
            for (std::size_t i = 0; i < layers.size(); ++i) {
                Image img = to_image(layers[i], Encoding::linear, "layers");
                if (img.width() != W || img.height() != H || img.channels() != C)
                    throw py::value_error(fmt::format("layers[{}]: {} x {} x {} (height, width, channels; layer_shape()); "
                                                      "found {} x {} x {}", i, H, W, C, img.height(), img.width(),
                                                      img.channels()));
                require_finite(img, fmt::format("layers[{}]", i));
                s.values.push_back(std::move(img));
            }
            lightfield::quantize_solution(d, s);  // codes at the layers' bits and response, as generate does
            return LF::Signals{std::move(s), d, c.lf};
        },
        py::arg("content"), py::arg("params"), py::arg("layers"), py::arg("brightness") = 1.0,
        "signals_from_layers(content: Content, params: Params, layers: list[numpy.ndarray], brightness: float = 1.0) "
        "-> Signals\n\nSignals from layer patterns computed elsewhere (values in [0, 1]: transmittance for attenuating "
        "layers, rotation / (pi/2) for polarization layers), frame-major, each of layer_shape(); quantized to the "
        "display's bits and response like generate's. simulate() and evaluate() then score them; `brightness` is the "
        "beta the layers aim at (the target is beta times the light field).");
}

}  // namespace compdisp::py_bind
