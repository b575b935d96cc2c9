// JSON display descriptions (comments allowed) read field by field into typed
// params structs. Every read names its field, so a wrong type, an out-of-range
// value or an unknown key becomes one message with the file, the JSON path, the
// allowed range and the value found.
#pragma once

#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace compdisp {

using Json = nlohmann::json;

// A closed interval [lo, hi] of allowed values.
struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false;  // (lo, ...] when true
    bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
    std::string describe() const;
    static Range at_least(double lo) { return {lo}; }
    static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true}; }
};

class ConfigNode;

// One parsed JSON file, plus which keys have been read (for the unknown-key check).
class Config {
public:
    static Config load(const std::filesystem::path& path);
    static Config parse(const std::string& text, const std::string& source_name);

    ConfigNode root() const;
    const std::string& source() const;
    const std::filesystem::path& directory() const;  // for resolving relative paths in the file
    const Json& json() const;

    // Command-line overrides `--set PATH=VALUE`: PATH is a JSON pointer into the
    // description ("/panel/bits"), VALUE a JSON value (`6`, `true`, `[1,2]`,
    // `"x"`) or else a plain string. Missing objects on the way are created. An
    // error about an overridden field names the --set flag beside the file.
    void apply_override(const std::string& assignment);

    // Throws UserError for the first key that no reader asked for, listing the known keys beside it.
    void require_all_keys_known() const;

private:
    struct State;
    std::shared_ptr<State> state_;
    friend class ConfigNode;
};

// A JSON object inside a Config. Getters with a default accept a missing key;
// `require_*` getters make the key mandatory.
class ConfigNode {
public:
    const std::string& source() const;
    std::string path() const { return pointer_.empty() ? "/" : pointer_; }
    std::string path_of(const std::string& key) const { return pointer_ + "/" + key; }
    bool has(const std::string& key) const;

    double number(const std::string& key, double fallback, Range allowed = {}) const;
    double require_number(const std::string& key, Range allowed = {}) const;
    int integer(const std::string& key, int fallback, int lo, int hi) const;
    int require_integer(const std::string& key, int lo, int hi) const;
    bool boolean(const std::string& key, bool fallback) const;
    std::string string(const std::string& key, const std::string& fallback,
                       const std::vector<std::string>& choices = {}) const;
    std::string require_string(const std::string& key, const std::vector<std::string>& choices = {}) const;
    // A fixed-size numeric array such as [x, y, z]; size 0 accepts any length >= 1.
    std::vector<double> numbers(const std::string& key, std::vector<double> fallback, std::size_t size = 0,
                                Range allowed = {}) const;
    std::filesystem::path file_path(const std::string& key) const;  // resolved against the config's folder

    // The raw JSON value (null when missing), for shapes the typed getters do not cover.
    const Json* raw(const std::string& key) const { return lookup(key); }

    // A nested object (an empty one when the key is missing, so its defaults apply).
    ConfigNode child(const std::string& key) const;
    // An array of objects.
    std::vector<ConfigNode> children(const std::string& key) const;

    [[noreturn]] void fail(const std::string& key, const std::string& allowed, const std::string& found,
                           const std::string& problem) const;

private:
    friend class Config;
    ConfigNode(std::shared_ptr<Config::State> state, const Json* node, std::string pointer)
        : state_(std::move(state)), node_(node), pointer_(std::move(pointer)) {}
    const Json* lookup(const std::string& key) const;  // marks the key as known
    const Json& require(const std::string& key, const char* expected) const;

    std::shared_ptr<Config::State> state_;
    const Json* node_;  // null for a missing child
    std::string pointer_;
};

// The JSON text of a value, shortened for messages.
std::string describe_json_value(const Json& v);

}  // namespace compdisp
