#include "core/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <vector>

#include "core/error.h"

namespace compdisp {

namespace {

// Every module's table starts with its version.
struct TableHead {
    int abi;
};

}  // namespace

const void* load_module(const ModuleSpec& spec, int abi, const void* (*call_entry)(void* entry)) {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv(spec.env); env && *env) candidates.emplace_back(env);
    candidates.emplace_back(spec.build_path);
    candidates.emplace_back(spec.install_path);
    std::string tried;
    for (const std::string& path : candidates) {
        void* lib = ::dlopen(path.c_str(), RTLD_NOW | (spec.global ? RTLD_GLOBAL : RTLD_LOCAL));
        if (!lib) {
            const char* why = ::dlerror();
            tried += (tried.empty() ? "" : "; ") + (why ? std::string(why) : path);
            continue;
        }
        void* entry = ::dlsym(lib, spec.entry);
        const void* table = entry ? call_entry(entry) : nullptr;
        if (table && static_cast<const TableHead*>(table)->abi == abi) return table;  // kept loaded
        tried += (tried.empty() ? "" : "; ") + path + ": not a compdisp module of this version";
        ::dlclose(lib);
    }
    throw_file_error(spec.file, std::string("cannot load ") + spec.what + ": " + tried + " (set " + spec.env +
                                    " to its path)");
}

}  // namespace compdisp
