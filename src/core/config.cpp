#include "core/config.h"

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/image_io.h"

namespace compdisp {

namespace fs = std::filesystem;

struct Config::State {
    std::string source;
    fs::path directory;
    Json doc;
    std::set<std::string> known;  // JSON pointers that a reader asked for
    std::set<std::string> overridden;  // JSON pointers set with --set
};

std::string Range::describe() const {
    auto num = [](double v) {
        if (std::isinf(v)) return std::string(v > 0 ? "inf" : "-inf");
        return fmt::format("{}", v);
    };
    return fmt::format("{}{}, {}]", lo_open ? "(" : "[", num(lo), num(hi));
}

std::string describe_json_value(const Json& v) {
    std::string s = v.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

Config Config::parse(const std::string& text, const std::string& source_name) {
    Config c;
    c.state_ = std::make_shared<State>();
    c.state_->source = source_name;
    c.state_->directory = fs::path(source_name).parent_path();
    try {
        c.state_->doc = Json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
    } catch (const Json::exception& e) {
        // Json::exception, not only parse_error: a number beyond double ("1e400")
        // is an out_of_range thrown by the parser (found by fuzz_lightfield_manifest).
        // nlohmann's message carries the line and column; keep it after ours.
        std::string what = e.what();
        auto pos = what.find("parse error");
        if (pos == std::string::npos && (pos = what.find("] ")) != std::string::npos) pos += 2;  // "[json.exception...] "
        throw_file_error(source_name, "invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
    }
    if (!c.state_->doc.is_object())
        throw_user_error(source_name, "/", "a JSON object", describe_json_value(c.state_->doc),
                         "top level must be an object");
    return c;
}

Config Config::load(const fs::path& path) { return parse(read_text_file(path), path.string()); }

ConfigNode Config::root() const { return ConfigNode(state_, &state_->doc, ""); }
const std::string& Config::source() const { return state_->source; }
const fs::path& Config::directory() const { return state_->directory; }
const Json& Config::json() const { return state_->doc; }

namespace {
void find_unknown(const Json& node, const std::string& pointer, const std::set<std::string>& known,
                  const std::string& source) {
    if (!node.is_object()) return;
    for (auto it = node.begin(); it != node.end(); ++it) {
        const std::string p = pointer + "/" + it.key();
        if (!known.count(p)) {
            std::string siblings;
            for (const auto& kp : known) {
                // Known keys directly under `pointer`.
                if (kp.rfind(pointer + "/", 0) == 0 && kp.find('/', pointer.size() + 1) == std::string::npos)
                    siblings += (siblings.empty() ? "" : ", ") + kp.substr(pointer.size() + 1);
            }
            throw_user_error(source, p, siblings.empty() ? "no keys here" : siblings, it.key(), "unknown key");
        }
        if (it->is_object()) find_unknown(*it, p, known, source);
        if (it->is_array())
            for (std::size_t i = 0; i < it->size(); ++i)
                find_unknown((*it)[i], p + "/" + std::to_string(i), known, source);
    }
}
}  // namespace

void Config::apply_override(const std::string& assignment) {
    const auto eq = assignment.find('=');
    const std::string allowed = "PATH=VALUE with PATH a JSON pointer such as /panel/bits";
    if (eq == std::string::npos || eq == 0 || assignment[0] != '/')
        throw_user_error("", "--set", allowed, "\"" + assignment + "\"", "bad override");
    const std::string pointer = assignment.substr(0, eq), text = assignment.substr(eq + 1);
    Json value;
    try {
        value = Json::parse(text);
    } catch (const Json::parse_error&) {
        value = text;  // a bare word: a string
    }
    Json::json_pointer ptr;
    try {
        ptr = Json::json_pointer(pointer);
    } catch (const Json::exception&) {
        throw_user_error("", "--set", allowed, "\"" + pointer + "\"", "bad JSON pointer");
    }
    // Objects on the way are created; arrays are entered by index; a scalar on
    // the way is not replaced silently.
    Json* node = &state_->doc;
    std::string walked, rest = pointer.substr(1);
    for (auto slash = rest.find('/'); slash != std::string::npos; slash = rest.find('/')) {
        const std::string key = rest.substr(0, slash);
        walked += "/" + key;
        if (node->is_array()) {
            const bool index = !key.empty() && key.find_first_not_of("0123456789") == std::string::npos &&
                               std::stoull(key) < node->size();
            if (!index)
                throw_user_error(state_->source, walked, fmt::format("an index in [0, {}]", int(node->size()) - 1),
                                 key, "--set: no such array element");
            node = &(*node)[std::stoull(key)];
        } else {
            Json& next = (*node)[key];
            if (next.is_null()) next = Json::object();
            node = &next;
        }
        if (!node->is_object() && !node->is_array())
            throw_user_error(state_->source, walked, "an object or array (to set " + pointer + " in)",
                             describe_json_value(*node), "--set cannot descend here");
        rest = rest.substr(slash + 1);
    }
    state_->doc[ptr] = value;
    state_->overridden.insert(pointer);
}

void Config::require_all_keys_known() const {
    try {
        find_unknown(state_->doc, "", state_->known, state_->source);
    } catch (const UserError& e) {
        if (!state_->overridden.count(e.where().field)) throw;
        UserError::Where w = e.where();
        w.file += " (--set " + w.field + ")";
        throw UserError(w, e.problem());
    }
}

const std::string& ConfigNode::source() const { return state_->source; }

void ConfigNode::fail(const std::string& key, const std::string& allowed, const std::string& found,
                      const std::string& problem) const {
    const std::string field = key.empty() ? path() : path_of(key);
    const bool from_flag = state_->overridden.count(field) > 0;
    throw_user_error(from_flag ? state_->source + " (--set " + field + ")" : state_->source, field, allowed, found,
                     problem);
}

bool ConfigNode::has(const std::string& key) const { return node_ && node_->contains(key); }

const Json* ConfigNode::lookup(const std::string& key) const {
    state_->known.insert(path_of(key));
    if (!node_) return nullptr;
    auto it = node_->find(key);
    return it == node_->end() ? nullptr : &*it;
}

const Json& ConfigNode::require(const std::string& key, const char* expected) const {
    const Json* v = lookup(key);
    if (!v) fail(key, expected, "nothing", "required key is missing");
    return *v;
}

namespace {
double checked_number(const ConfigNode& n, const std::string& key, const Json& v, Range allowed) {
    if (!v.is_number()) n.fail(key, "a number in " + allowed.describe(), describe_json_value(v), "wrong type");
    const double d = v.get<double>();
    if (!allowed.contains(d)) n.fail(key, allowed.describe(), describe_json_value(v), "value out of range");
    return d;
}
int checked_integer(const ConfigNode& n, const std::string& key, const Json& v, int lo, int hi) {
    const std::string allowed = fmt::format("an integer in [{}, {}]", lo, hi);
    const bool integral = v.is_number_integer() || (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>());
    if (!integral) n.fail(key, allowed, describe_json_value(v), "wrong type");
    const double d = v.get<double>();
    if (d < lo || d > hi) n.fail(key, allowed, describe_json_value(v), "value out of range");
    return static_cast<int>(d);
}
std::string checked_string(const ConfigNode& n, const std::string& key, const Json& v,
                           const std::vector<std::string>& choices) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    if (!v.is_string()) n.fail(key, choices.empty() ? "a string" : "one of " + list, describe_json_value(v), "wrong type");
    std::string s = v.get<std::string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), s) == choices.end())
        n.fail(key, "one of " + list, describe_json_value(v), "unknown value");
    return s;
}
}  // namespace

double ConfigNode::number(const std::string& key, double fallback, Range allowed) const {
    const Json* v = lookup(key);
    return v ? checked_number(*this, key, *v, allowed) : fallback;
}
double ConfigNode::require_number(const std::string& key, Range allowed) const {
    return checked_number(*this, key, require(key, "a number"), allowed);
}
int ConfigNode::integer(const std::string& key, int fallback, int lo, int hi) const {
    const Json* v = lookup(key);
    return v ? checked_integer(*this, key, *v, lo, hi) : fallback;
}
int ConfigNode::require_integer(const std::string& key, int lo, int hi) const {
    return checked_integer(*this, key, require(key, "an integer"), lo, hi);
}
bool ConfigNode::boolean(const std::string& key, bool fallback) const {
    const Json* v = lookup(key);
    if (!v) return fallback;
    if (!v->is_boolean()) fail(key, "true or false", describe_json_value(*v), "wrong type");
    return v->get<bool>();
}
std::string ConfigNode::string(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& choices) const {
    const Json* v = lookup(key);
    return v ? checked_string(*this, key, *v, choices) : fallback;
}
std::string ConfigNode::require_string(const std::string& key, const std::vector<std::string>& choices) const {
    return checked_string(*this, key, require(key, "a string"), choices);
}

std::vector<double> ConfigNode::numbers(const std::string& key, std::vector<double> fallback, std::size_t size,
                                        Range allowed) const {
    const Json* v = lookup(key);
    if (!v) return fallback;
    const std::string shape = size ? fmt::format("an array of {} numbers in {}", size, allowed.describe())
                                   : "a non-empty array of numbers in " + allowed.describe();
    if (!v->is_array() || (size && v->size() != size) || v->empty())
        fail(key, shape, describe_json_value(*v), "wrong type or length");
    std::vector<double> out;
    for (std::size_t i = 0; i < v->size(); ++i) {
        const Json& e = (*v)[i];
        const std::string k = key + "/" + std::to_string(i);
        if (!e.is_number()) fail(k, shape, describe_json_value(e), "wrong type");
        if (!allowed.contains(e.get<double>())) fail(k, allowed.describe(), describe_json_value(e), "value out of range");
        out.push_back(e.get<double>());
    }
    return out;
}

fs::path ConfigNode::file_path(const std::string& key) const {
    const fs::path p = require_string(key);
    return p.is_absolute() ? p : state_->directory / p;
}

ConfigNode ConfigNode::child(const std::string& key) const {
    const Json* v = lookup(key);
    if (v && !v->is_object()) fail(key, "a JSON object", describe_json_value(*v), "wrong type");
    return ConfigNode(state_, v, path_of(key));
}

std::vector<ConfigNode> ConfigNode::children(const std::string& key) const {
    const Json* v = lookup(key);
    std::vector<ConfigNode> out;
    if (!v) return out;
    if (!v->is_array()) fail(key, "an array of objects", describe_json_value(*v), "wrong type");
    for (std::size_t i = 0; i < v->size(); ++i) {
        const std::string p = path_of(key) + "/" + std::to_string(i);
        if (!(*v)[i].is_object())
            throw_user_error(state_->source, p, "a JSON object", describe_json_value((*v)[i]), "wrong type");
        out.push_back(ConfigNode(state_, &(*v)[i], p));
    }
    return out;
}

}  // namespace compdisp
