// One template binds every display family to Python from the family contract
// (framework/family.h, the DisplayFamily concept): `compdisp.<type>` gets
// parse / set_method / label / comparison / validate / load / generate /
// simulate / evaluate / details / run, and the family's Params, Content,
// Signals and Perceived as opaque Python classes. Where those hold images,
// `images()` gives them as NumPy arrays (family_images.h).
#pragma once

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "framework/family.h"
#include "framework/registry.h"
#include "framework/runner.h"
#include "family_images.h"
#include "json_bridge.h"

namespace compdisp::py_bind {

namespace py = pybind11;

// A display description from Python: a dict (the JSON object itself), a path
// to a JSON file, or None for the family's built-in default; then each
// "PATH=VALUE" of `overrides` as --set does it.
Config description_config(const FamilyInfo& info, const py::object& description,
                          const std::vector<std::string>& overrides);

// Runs the CLI's runner (framework/runner.h, execute) for `type`: the same
// output directory, report.json and report.html as `compdisp <type>`.
void run_family_cli(const std::string& type, const py::object& description, const std::optional<std::string>& input,
                    const std::filesystem::path& output, const std::optional<std::string>& method,
                    const std::vector<std::string>& overrides, const std::string& eval, bool compare_all, bool force);

ContentRequest content_request(const std::optional<std::string>& path, const std::optional<std::string>& encoding);

template <DisplayFamily F>
void bind_family(py::module_& parent) {
    using Params = typename F::Params;
    using Content = typename F::Content;
    using Signals = typename F::Signals;
    using Perceived = typename F::Perceived;
    const FamilyInfo& info = F::info();
    py::module_ m = parent.def_submodule(info.type.c_str(), info.summary.c_str());

    std::string methods;
    for (const auto& mi : info.methods) methods += "\n  " + mi.name + ": " + mi.summary;
    m.attr("methods") = [&] {
        py::list l;
        for (const auto& mi : info.methods) l.append(mi.name);
        return l;
    }();
    m.attr("type") = info.type;

    py::class_<Params>(m, "Params", ("A parsed " + info.type + " display description (opaque).").c_str())
        .def_property_readonly("label", [](const Params& p) { return std::string(F::label(p)); },
                               "The method (and variant) name, as in report tables.")
        .def("__repr__", [type = info.type](const Params& p) {
            return "<compdisp." + type + ".Params " + std::string(F::label(p)) + ">";
        });
    py::class_<Content>(m, "Content", ("Content loaded for " + info.type + " (opaque; see images()).").c_str())
        .def("images", [](py::object self) { return images_of(self.cast<const Content&>(), self); },
             "The images this content holds, name -> read-only NumPy array (no copy).");
    py::class_<Signals>(m, "Signals", ("What a " + info.type + " display is driven with (opaque; see images()).").c_str())
        .def("images", [](py::object self) { return images_of(self.cast<const Signals&>(), self); },
             "The drive images, name -> read-only NumPy array (codes as uint16, values as float32; no copy).");
    py::class_<Perceived>(m, "Perceived", ("What the viewer of a " + info.type + " display sees (opaque; see images()).").c_str())
        .def("images", [](py::object self) { return images_of(self.cast<const Perceived&>(), self); },
             "The simulated images, name -> read-only float32 NumPy array (no copy).");

    m.def(
        "parse",
        [](const py::object& description, const std::vector<std::string>& overrides, const std::optional<std::string>& method) {
            const Config config = description_config(F::info(), description, overrides);
            Params p = F::parse(config.root());
            if (method) F::set_method(p, find_method(F::info(), *method, "", "method").name);
            F::validate(p);
            config.require_all_keys_known();
            return p;
        },
        py::arg("description") = py::none(), py::arg("overrides") = std::vector<std::string>{},
        py::arg("method") = py::none(),
        ("parse(description: dict | str | os.PathLike | None = None, overrides: list[str] = [], method: str | None = None)"
         " -> Params\n\nReads a display description (a dict, a JSON file, or None for the built-in default), applies"
         " each 'PATH=VALUE' override as --set does, chooses `method` as -m does, validates and refuses unknown keys."
         " Methods:" + methods).c_str());
    m.def(
        "set_method",
        [](const Params& p, const std::string& method) {
            Params out = p;
            F::set_method(out, find_method(F::info(), method, "", "method").name);
            F::validate(out);
            return out;
        },
        py::arg("params"), py::arg("method"),
        "set_method(params: Params, method: str) -> Params\n\nA copy of params with another method (its defaults), as -m.");
    m.def("label", [](const Params& p) { return std::string(F::label(p)); }, py::arg("params"),
          "label(params: Params) -> str\n\nThe method (and variant) name.");
    m.def("comparison", &F::comparison, py::arg("params"),
          "comparison(params: Params) -> list[Params]\n\nThe params of every method that --compare-all runs.");
    m.def("validate", &F::validate, py::arg("params"),
          "validate(params: Params) -> None\n\nChecks the params; raises compdisp.UserError.");
    m.def(
        "load",
        [](const std::optional<std::string>& path, const Params& p, const std::optional<std::string>& encoding) {
            return F::load(content_request(path, encoding), p);
        },
        py::arg("path") = py::none(), py::arg("params"), py::arg("encoding") = py::none(),
        ("load(path: str | None, params: Params, encoding: str | None = None) -> Content\n\nLoads INPUT as the CLI"
         " does (None: the family's built-in content); encoding as --encoding. " + info.input).c_str());
    m.def("generate", &F::generate, py::arg("content"), py::arg("params"), py::call_guard<py::gil_scoped_release>(),
          "generate(content: Content, params: Params) -> Signals\n\nThe image-generation algorithm: what the hardware shows.");
    m.def("simulate", &F::simulate, py::arg("signals"), py::arg("params"), py::call_guard<py::gil_scoped_release>(),
          "simulate(signals: Signals, params: Params) -> Perceived\n\nPhysical aggregation and the viewer.");
    m.def(
        "evaluate",
        [](const Perceived& q, const Content& c, const Params& p, const std::string& eval) {
            Metrics metrics;
            {
                py::gil_scoped_release release;
                metrics = F::evaluate(q, c, p, parse_eval_mode(eval, "eval"));
            }
            return json_to_python(metrics);
        },
        py::arg("perceived"), py::arg("content"), py::arg("params"), py::arg("eval") = "full",
        "evaluate(perceived: Perceived, content: Content, params: Params, eval: str = 'full') -> dict\n\n"
        "The metrics against the intent, as report.json has them ('fast' skips the slowest).");
    m.def("details", [](const Signals& s, const Params& p) { return json_to_python(F::details(s, p)); },
          py::arg("signals"), py::arg("params"),
          "details(signals: Signals, params: Params) -> dict\n\nWhat generate derived (solver history, timings, ...).");
    m.def(
        "run",
        [type = info.type](const py::object& description, const std::optional<std::string>& input,
                           const std::filesystem::path& output, const std::optional<std::string>& method,
                           const std::vector<std::string>& overrides, const std::string& eval, bool compare_all,
                           bool force) {
            run_family_cli(type, description, input, output, method, overrides, eval, compare_all, force);
        },
        py::arg("description") = py::none(), py::arg("input") = py::none(), py::kw_only(), py::arg("output"),
        py::arg("method") = py::none(), py::arg("overrides") = std::vector<std::string>{}, py::arg("eval") = "full",
        py::arg("compare_all") = false, py::arg("force") = false,
        ("run(description=None, input=None, *, output, method=None, overrides=[], eval='full', compare_all=False,"
         " force=False) -> None\n\nThe whole CLI run (compdisp " + info.type + "): signals/, perceived/, report.json,"
         " report.html in `output`.").c_str());
}

}  // namespace compdisp::py_bind
