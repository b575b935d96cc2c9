// compdisp: the command-line front end. Exit codes: 0 success; 2 bad input — a
// usage error, a UserError (file, field, allowed range) or a refusal of the file
// system (permission denied), one line each; 3 internal error; 128 + N when
// interrupted by signal N (core/interrupt.h).
#include <cstdio>
#include <filesystem>

#include "apps/compdisp/commands.h"
#include "core/console.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/parallel.h"
#include "displays/wall/mpi_transport.h"
#include "framework/registry.h"


int main(int argc, char** argv) {
    using namespace compdisp;
    catch_interrupts();  // before any thread starts: Ctrl-C removes the unfinished output
    // Under mpirun, ranks >= 1 of `compdisp wall` are the wall's tiles: they serve rank 0 and never run the CLI.
    if (const int rc = wall::mpi_entry(argc, argv); rc >= 0) return rc;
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
        std::fprintf(console(), "compdisp: error: usage: %s; see compdisp --help\n", what.c_str());
        return 2;
    } catch (const UserError& e) {
        std::fprintf(console(), "compdisp: error: %s\n", e.what());
        return 2;
    } catch (const std::filesystem::filesystem_error& e) {
        // The file system refused (permission denied, a path that is not a
        // folder, a full disk) somewhere that had no message of its own: the
        // environment, not compdisp, so bad input with the path and the reason.
        const std::string path = e.path1().empty() ? std::string("(file system)") : e.path1().string();
        std::fprintf(console(), "compdisp: error: %s: %s\n", path.c_str(), e.code().message().c_str());
        return 2;
    } catch (const InternalError& e) {
        std::fprintf(console(), "compdisp: %s\n", e.what());
        return 3;
    } catch (const std::exception& e) {
        std::fprintf(console(), "compdisp: internal error: %s\n", e.what());
        return 3;
    }
    return 0;
}
