// JSON between compdisp (nlohmann::json) and Python objects, through the
// text form (Python's json module): dicts, lists, numbers, strings, None.
#pragma once

#include <pybind11/pybind11.h>

#include "core/config.h"

namespace compdisp::py_bind {
pybind11::object json_to_python(const Json& j);
Json python_to_json(const pybind11::handle& obj);
}  // namespace compdisp::py_bind
