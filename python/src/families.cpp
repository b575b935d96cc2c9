// compdisp.<family>: every registered display family, bound by bind_family<F>.
#include <pybind11/pybind11.h>

#include "bind_family.h"
#include <unistd.h>

#include <chrono>

#include <fmt/format.h>

#include "core/error.h"
#include "core/image_io.h"
#include "core/progress.h"

namespace compdisp::py_bind {

pybind11::object json_to_python(const Json& j) {
    return py::module_::import("json").attr("loads")(j.dump());
}

Json python_to_json(const pybind11::handle& obj) {
    const std::string text = py::module_::import("json").attr("dumps")(obj).cast<std::string>();
    return Json::parse(text);
}

Config description_config(const FamilyInfo& info, const py::object& description,
                          const std::vector<std::string>& overrides) {
    Config config = [&] {
        if (description.is_none()) {
            if (info.default_display.empty())
                throw_user_error("", "description", "a display description (dict or JSON file, \"type\": \"" + info.type + "\")",
                                 "None", "compdisp " + info.type + " needs a display description");
            return Config::parse(info.default_display, "built-in " + info.type + " display");
        }
        if (py::isinstance<py::dict>(description)) {
            Json j = python_to_json(description);
            if (!j.contains("type")) j["type"] = info.type;
            return Config::parse(j.dump(), "<dict>");
        }
        return Config::load(py::str(description).cast<std::string>());
    }();
    for (const auto& s : overrides) config.apply_override(s);
    const ConfigNode root = config.root();
    const std::string type = root.string("type", info.type);
    if (type != info.type)
        root.fail("type", "\"" + info.type + "\" (compdisp." + info.type + ")", "\"" + type + "\"",
                  "display description of another family");
    return config;
}

ContentRequest content_request(const std::optional<std::string>& path, const std::optional<std::string>& encoding) {
    ContentRequest r;
    if (path) r.path = *path;
    if (encoding) r.options.encoding = compdisp::parse_encoding(*encoding, "", "encoding");
    return r;
}

void run_family_cli(const std::string& type, const py::object& description, const std::optional<std::string>& input,
                    const std::filesystem::path& output, const std::optional<std::string>& method,
                    const std::vector<std::string>& overrides, const std::string& eval, bool compare_all, bool force) {
    const FamilyEntry* family = FamilyRegistry::instance().find(type);
    CD_ASSERT(family != nullptr, "family {} bound but not registered", type);
    RunRequest request;
    request.command = type;
    std::optional<std::filesystem::path> temp;  // a dict description, as a file for the runner (removed after)
    if (py::isinstance<py::dict>(description)) {
        Json j = python_to_json(description);
        if (!j.contains("type")) j["type"] = type;
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        temp = std::filesystem::temp_directory_path() / fmt::format("compdisp-python-{}-{}.json", ::getpid(), stamp);
        write_text_file(*temp, j.dump(2));
        request.display_file = temp;
    } else if (!description.is_none()) {
        request.display_file = py::str(description).cast<std::string>();
    }
    request.set = overrides;
    if (input) request.content.path = *input;
    request.method = method;
    request.compare_all = compare_all;
    request.eval = parse_eval_mode(eval, "eval");
    request.output = output;
    request.force = force;
    py::gil_scoped_release release;
    ProgressReporter progress(ProgressReporter::Style::quiet);
    try {
        execute(*family, request, progress, true);
    } catch (...) {
        if (temp) std::filesystem::remove(*temp);
        throw;
    }
    if (temp) std::filesystem::remove(*temp);
}

void bind_lightfield_extras(py::module_& parent);  // lightfield_extras.cpp

void bind_families(py::module_& m) {
    register_builtin_families();
    bind_family<bitdepth::Family>(m);
    bind_family<hdr::Family>(m);
    bind_family<tonemap::Family>(m);
    bind_family<lightfield::Family>(m);
    bind_family<multiplanar::Family>(m);
    bind_family<curved::Family>(m);
    bind_family<filmic::Family>(m);
    bind_family<projector::Family>(m);
    bind_family<perceptual::Family>(m);
    bind_family<wall::Family>(m);
    bind_lightfield_extras(m);
    py::list types;
    for (const auto& t : FamilyRegistry::instance().types()) types.append(t);
    m.attr("families") = types;
}

}  // namespace compdisp::py_bind
