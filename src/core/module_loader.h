// Optional components as modules loaded on first use (OpenImageIO, FFmpeg,
// OpenMPI): each is a MODULE library exporting one C function that returns
// its table of entry points, whose first field `int abi` is the table's
// version. Linking them into the program would cost every process their
// start-up (OpenImageIO's ~250 libraries: 0.3-0.5 s), used or not.
#pragma once

#include <mutex>
#include <string>

namespace compdisp {

struct ModuleSpec {
    const char* file;          // "compdisp_oiio.so", for messages
    const char* env;           // a variable naming the file, tried first
    const char* build_path;    // the copy in the build tree that built the program
    const char* install_path;  // the installed copy
    const char* entry;         // the exported function that returns the table
    const char* what;          // what the module gives, for the error
    bool global = false;       // RTLD_GLOBAL: the module's libraries dlopen components of their own (OpenMPI)
};

// The table of the first candidate ($env, build, install) whose entry point
// returns a table of version `abi`; that library stays loaded. Otherwise a
// file error naming each candidate and why it was refused. `call_entry` calls
// the resolved entry point through its exact type (UBSan's function check
// refuses a call through another function type).
const void* load_module(const ModuleSpec& spec, int abi, const void* (*call_entry)(void* entry));

// load_module once per process for an API table type (a failure is retried
// on the next call).
template <class Api>
const Api& module_api(const ModuleSpec& spec, int abi) {
    static std::once_flag once;
    static const Api* api = nullptr;
    std::call_once(once, [&] {
        api = static_cast<const Api*>(load_module(spec, abi, [](void* entry) -> const void* {
            return reinterpret_cast<const Api* (*)()>(entry)();
        }));
    });
    return *api;
}

}  // namespace compdisp
