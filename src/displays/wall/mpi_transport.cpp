#include "displays/wall/mpi_transport.h"
#include "core/console.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"
#include "core/module_loader.h"
#include "displays/wall/mpi_plugin.h"
#include "displays/wall/renderer.h"
#include "displays/wall/session.h"

namespace compdisp::wall {

namespace {

using Clock = std::chrono::steady_clock;

const CompdispWallMpiApi& load_plugin() {
    // global: OpenMPI's own components dlopen later and need libmpi's symbols.
    static const ModuleSpec spec{"compdisp_wall_mpi.so", "COMPDISP_WALL_MPI_PLUGIN", COMPDISP_WALL_MPI_PLUGIN_BUILD_PATH,
                                 COMPDISP_WALL_MPI_PLUGIN_INSTALL_PATH, "compdisp_wall_mpi_api",
                                 "the wall's MPI module (is OpenMPI installed? apt-get install openmpi-bin "
                                 "libopenmpi-dev)",
                                 true};
    return module_api<CompdispWallMpiApi>(spec, kCompdispWallMpiAbi);
}

class MpiTransport final : public Transport {
public:
    MpiTransport() : api_(load_plugin()) {
        if (api_.init(&rank_, &size_) != 0)
            throw_user_error("", "mpirun", "a working MPI (mpirun -np N compdisp wall ...)", "MPI_Init failed",
                             "cannot start MPI");
    }
    bool abort_at_exit = false;
    ~MpiTransport() override {
        if (abort_at_exit) {
            // MPI_Finalize would wait for the lost rank, and mpirun with recovery enabled does not end
            // an MPI_Abort'ed job: tell the live clients to leave at once (finish, 1), then leave too.
            for (int r = 1; r < size_; ++r) {
                try {
                    send(r, encode_message(MsgType::finish, 0, Bytes{1}), 1);
                } catch (const std::exception&) {
                }
            }
            std::fflush(stdout);
            std::fflush(stderr);
            std::_Exit(2);
        }
        if (rank_ == 0)
            for (int r = 1; r < size_; ++r) {
                try {
                    send(r, encode_message(MsgType::finish, 0, {}), 2);
                } catch (const std::exception&) {
                }
            }
        api_.finalize();
    }
    int rank() const override { return rank_; }
    int size() const override { return size_; }
    void send(int to, const Bytes& bytes, double timeout_s) override {
        void* request = nullptr;
        if (api_.isend(to, bytes.data(), bytes.size(), &request) != 0)
            throw TransportError(fmt::format("MPI could not send to rank {}", to));
        const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
        for (;;) {
            int done = 0;
            if (api_.test(request, &done) != 0) throw TransportError(fmt::format("MPI send to rank {} failed", to));
            if (done) return;
            if (Clock::now() > deadline) {
                api_.cancel(request);
                throw TransportError(fmt::format("rank {} did not take a message within {} s", to, timeout_s));
            }
            std::this_thread::sleep_for(std::chrono::microseconds(50));
        }
    }
    std::optional<Envelope> receive(double timeout_s) override {
        const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
        for (;;) {
            int found = 0, from = -1;
            std::size_t size = 0;
            if (api_.iprobe(&from, &size, &found) == 0 && found) {
                Envelope e;
                e.from = from;
                e.bytes.resize(size);
                if (api_.recv(from, e.bytes.data(), size) != 0) throw TransportError("MPI receive failed");
                return e;
            }
            if (Clock::now() > deadline) return std::nullopt;
            // Short naps: a waiting rank must not starve the others on an oversubscribed machine.
            std::this_thread::sleep_for(std::chrono::microseconds(50));
        }
    }

private:
    const CompdispWallMpiApi& api_;
    int rank_ = 0, size_ = 1;
};

std::unique_ptr<MpiTransport>& instance() {
    static std::unique_ptr<MpiTransport> t;
    return t;
}

}  // namespace

bool under_mpirun() {
    const char* s = std::getenv("OMPI_COMM_WORLD_SIZE");
    return (s && *s) || std::getenv("PMIX_RANK") != nullptr;
}

int mpirun_rank() {
    if (!under_mpirun()) return -1;
    if (const char* r = std::getenv("OMPI_COMM_WORLD_RANK")) return std::atoi(r);
    if (const char* r = std::getenv("PMIX_RANK")) return std::atoi(r);
    return -1;
}

Transport& mpi_transport() {
    auto& t = instance();
    if (!t) t = std::make_unique<MpiTransport>();
    return *t;
}

void abort_mpi_at_exit() {
    if (instance()) instance()->abort_at_exit = true;
}

namespace {

bool is_wall_command(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        if (argv[i][0] == '-') {
            // Global options with a value come before the command.
            if (std::strcmp(argv[i], "--threads") == 0) ++i;
            continue;
        }
        return std::strcmp(argv[i], "wall") == 0 || std::strcmp(argv[i], "run") == 0;
    }
    return false;
}

int mpi_client_main();

}  // namespace

int mpi_entry(int argc, char** argv) {
    const int rank = mpirun_rank();
    if (rank < 0 || !is_wall_command(argc, argv)) return -1;
    if (rank >= 1) return mpi_client_main();
    try {
        (void)mpi_transport();
    } catch (const UserError& e) {
        std::fprintf(console(), "compdisp: error: %s\n", e.what());
        return 2;
    }
    return -1;
}

namespace {

int mpi_client_main() {
    try {
        // The GL context first: MPI_Init waits for every rank, so the server's first frame does not
        // count a client's start-up against its timeout.
        std::unique_ptr<render::GlContext> gl;
        std::unique_ptr<GlTileRenderer> renderer;
        std::string gl_error;
        try {
            gl = render::create_headless_context();
            renderer = std::make_unique<GlTileRenderer>(*gl);
        } catch (const std::exception& e) {
            gl_error = e.what();
        }
        Transport& net = mpi_transport();
        const TileRenderFn render = [&](const render::Scene& s, const Mat4& vp, int w, int h) {
            if (!renderer) throw std::runtime_error("no OpenGL context on this rank: " + gl_error);
            return renderer->render(s, vp, w, h);
        };
        ClientOptions opt;
        // Tests: COMPDISP_WALL_TEST_KILL=RANK:FRAME kills that rank at that frame.
        if (const char* kill = std::getenv("COMPDISP_WALL_TEST_KILL"); kill && std::atoi(kill) == net.rank())
            if (const char* colon = std::strchr(kill, ':')) opt.kill_at_frame = std::atoi(colon + 1);
        while (run_client(net, render, opt)) {
        }
        renderer.reset();
        gl.reset();
        instance().reset();
        return 0;
    } catch (const UserError& e) {
        std::fprintf(console(), "compdisp: error: rank %d: %s\n", mpirun_rank(), e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(console(), "compdisp: rank %d: %s\n", mpirun_rank(), e.what());
        return 3;
    }
}

}  // namespace

}  // namespace compdisp::wall
