// compdisp: the command-line front end. Exit codes: 0 success, 2 bad input —
// a usage error or a UserError (file, field, allowed range), one line either
// way — 3 internal error.
#include <cstdio>

#include "apps/compdisp/commands.h"
#include "core/error.h"
#include "core/parallel.h"
#include "framework/registry.h"


int main(int argc, char** argv) {
    using namespace compdisp;
    register_builtin_families();

    CLI::App app{"compdisp: computational displays - generate drive signals, simulate what a viewer sees, evaluate it.",
                 "compdisp"};
    app.set_version_flag("--version", std::string("compdisp ") + COMPDISP_VERSION);
    app.require_subcommand(1);
    app.fallthrough();
    cli::GlobalOptions global;
    app.add_flag("-q,--quiet", global.quiet, "No progress output");
    app.add_flag("--log-json", global.log_json,
                 "Progress as one JSON line per event on stderr: stage, fraction, elapsed_s (and frame, frames)");
    app.add_option("--threads", global.threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
    app.parse_complete_callback([&] { set_thread_count(global.threads); });

    cli::add_info_command(app, global);
    cli::add_compare_command(app, global);
    cli::add_run_command(app, global);
    cli::add_demo_command(app, global);
    cli::add_list_command(app, global);
    cli::add_family_commands(app, global);
    cli::add_track_send_command(app, global);
    cli::add_view_command(app, global);
    cli::add_video_command(app, global);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        std::string what = e.what();
        while (!what.empty() && (what.back() == '\n' || what.back() == ' ')) what.pop_back();
        std::fprintf(stderr, "compdisp: error: usage: %s; see compdisp --help\n", what.c_str());
        return 2;
    } catch (const UserError& e) {
        std::fprintf(stderr, "compdisp: error: %s\n", e.what());
        return 2;
    } catch (const InternalError& e) {
        std::fprintf(stderr, "compdisp: %s\n", e.what());
        return 3;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "compdisp: internal error: %s\n", e.what());
        return 3;
    }
    return 0;
}
