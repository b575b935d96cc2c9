// Enum values selectable by name in a display description: one table of
// {value, name} per enum, and the three lookups every family needs (the list of
// names, the name of a value, the value of a name with a UserError listing the
// allowed names).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "core/error.h"

namespace compdisp {

template <class E>
struct Named {
    E value;
    const char* name;
};

template <class E>
std::vector<std::string> names_of(std::span<const Named<E>> table) {
    std::vector<std::string> v;
    for (const auto& e : table) v.emplace_back(e.name);
    return v;
}

template <class E>
std::string name_of(std::span<const Named<E>> table, E value) {
    for (const auto& e : table)
        if (e.value == value) return e.name;
    return "?";
}

// Throws UserError(file, field, "a, b, c", name, what) for a name not in the table.
template <class E>
E value_of(std::span<const Named<E>> table, const std::string& name, const std::string& file, const std::string& field,
           const std::string& what) {
    for (const auto& e : table)
        if (name == e.name) return e.value;
    std::string list;
    for (const auto& e : table) list += (list.empty() ? "" : ", ") + std::string(e.name);
    throw_user_error(file, field, list, name, what);
}

}  // namespace compdisp
