#include "displays/projector/splash.h"

#include <cmath>

#include <fmt/format.h>

#include "core/config.h"
#include "core/error.h"

namespace compdisp::projector {

namespace {

struct Reader {
    std::string source;

    [[noreturn]] void fail(const std::string& path, const std::string& allowed, const Json* v, const std::string& problem) const {
        throw_user_error(source, path, allowed, v ? describe_json_value(*v) : "nothing", problem);
    }
    template <std::size_t N>
    std::array<double, N> vec(const Json& obj, const std::string& path, const char* key, const std::array<double, N>* fallback,
                              double lo, double hi) const {
        const std::string where = path + "/" + key;
        const std::string allowed = fmt::format("an array of {} numbers in [{}, {}]", N, lo, hi);
        if (!obj.contains(key)) {
            if (!fallback) fail(where, allowed, nullptr, "missing");
            return *fallback;
        }
        const Json& v = obj[key];
        if (!v.is_array() || v.size() != N) fail(where, allowed, &v, "wrong shape");
        std::array<double, N> out{};
        for (std::size_t i = 0; i < N; ++i) {
            if (!v[i].is_number() || !std::isfinite(v[i].get<double>()) || v[i].get<double>() < lo || v[i].get<double>() > hi)
                fail(where + "/" + std::to_string(i), allowed, &v[i], "value out of range");
            out[i] = v[i].get<double>();
        }
        return out;
    }

    SplashCamera camera(const Json& obj, const std::string& path, const std::string& name) const {
        SplashCamera c;
        c.name = name, c.path = path;
        const auto size = vec<2>(obj, path, "size", nullptr, 16, 8192);
        if (size[0] != std::floor(size[0]) || size[1] != std::floor(size[1]))
            fail(path + "/size", "two integers from 16 to 8192", &obj["size"], "not integers");
        c.width = int(size[0]), c.height = int(size[1]);
        c.eye = vec<3>(obj, path, "eye", nullptr, -1e4, 1e4);
        c.target = vec<3>(obj, path, "target", nullptr, -1e4, 1e4);
        const std::array<double, 3> up{0, 0, 1};
        c.up = vec<3>(obj, path, "up", &up, -1e4, 1e4);
        const std::array<double, 2> centred{0.5, 0.5};
        c.principal = vec<2>(obj, path, "principalPoint", &centred, -1, 2);
        if (obj.contains("fov")) {
            const Json& f = obj["fov"];
            if (!f.is_number() || !(f.get<double>() > 0.1 && f.get<double>() < 179))
                fail(path + "/fov", "a vertical field of view in degrees, (0.1, 179)", &f, "value out of range");
            c.fov_deg = f.get<double>();
        }
        double d2 = 0, n2 = 0;
        for (int k = 0; k < 3; ++k) d2 += (c.target[k] - c.eye[k]) * (c.target[k] - c.eye[k]), n2 += c.up[k] * c.up[k];
        if (!(d2 > 1e-12)) fail(path + "/target", "a target apart from the eye", &obj["target"], "degenerate pose");
        if (!(n2 > 1e-12)) fail(path + "/up", "a non-zero up vector", &obj["up"], "degenerate pose");
        return c;
    }

    void objects(const Json& objs, const std::string& path, std::vector<SplashCamera>& out) const {
        if (!objs.is_object()) fail(path, "an object of Splash objects", &objs, "wrong type");
        for (const auto& [name, obj] : objs.items()) {
            if (!obj.is_object() || !obj.contains("type") || !obj["type"].is_string()) continue;
            if (obj["type"].get<std::string>() == "camera") out.push_back(camera(obj, path + "/" + name, name));
            if (out.size() > 16) fail(path, "at most 16 cameras (the family's projector limit)", nullptr, "too many cameras");
        }
    }
};

}  // namespace

std::vector<SplashCamera> parse_splash(const std::string& text, const std::string& source) {
    const Reader r{source};
    Json root;
    try {
        root = Json::parse(text, nullptr, true, true);
    } catch (const Json::parse_error& e) {
        throw_user_error(source, "", "a Splash configuration (JSON)", e.what(), "malformed JSON");
    }
    if (!root.is_object() || !root.contains("scenes")) r.fail("/scenes", "a Splash configuration with \"scenes\"", nullptr, "missing");
    const Json& scenes = root["scenes"];
    std::vector<SplashCamera> out;
    if (scenes.is_array()) {
        // Splash 0.7 and before: [{"name": "local", ...}], the objects under root["local"].
        for (std::size_t i = 0; i < scenes.size(); ++i) {
            const Json& sc = scenes[i];
            if (!sc.is_object() || !sc.contains("name") || !sc["name"].is_string())
                r.fail(fmt::format("/scenes/{}/name", i), "a scene name (string)", sc.is_object() && sc.contains("name") ? &sc["name"] : nullptr, "missing");
            const std::string name = sc["name"].get<std::string>();
            if (root.contains(name)) r.objects(root[name], "/" + name, out);
        }
    } else if (scenes.is_object()) {
        // Newer files: {"local": {"objects": {...}, ...}}.
        for (const auto& [name, sc] : scenes.items())
            if (sc.is_object() && sc.contains("objects")) r.objects(sc["objects"], "/scenes/" + name + "/objects", out);
    } else {
        r.fail("/scenes", "an array or an object of scenes", &scenes, "wrong type");
    }
    if (out.empty()) r.fail("/scenes", "at least one object of \"type\": \"camera\" (a projector)", nullptr, "no camera");
    return out;
}

std::array<double, 4> splash_intrinsics(const SplashCamera& c) {
    const double f = 0.5 * c.height / std::tan(0.5 * c.fov_deg * M_PI / 180.0);
    return {f, f, c.principal[0] * c.width, c.principal[1] * c.height};
}

}  // namespace compdisp::projector
