// One run of the wall: the server (rank 0) and the clients (ranks 1..N) over a
// Transport.
//
// Per frame the server (Garuda) culls the object BVH against the tile
// quadtree, sends each client the objects newly visible to it that it does
// not hold (serialized once), transform deltas of the animated objects it
// holds, and a frame message (the camera, the changes of its visible set);
// while the clients render it culls the next frame (pipelining). Each client
// updates its cache, renders its visible objects, evicts least-recently-used
// objects above its byte budget, reports ready with the ids it evicted (so the
// server never resends what a client holds and never assumes what it dropped)
// and swaps when the server releases the frame (the barrier). A client that
// stays silent past the timeout, or reports an error (a message refused by its
// checksum), stops the run with one message; the frames before it are kept.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "displays/wall/cull.h"
#include "displays/wall/params.h"
#include "displays/wall/protocol.h"
#include "render/scene.h"

namespace compdisp::wall {

struct ClientFrameStats {
    double receive_ms = 0;    // first message of the frame until its frame message
    double decode_ms = 0;     // checksums and object decoding
    double render_ms = 0;
    double wait_swap_ms = 0;  // ready until the swap
    std::uint64_t hits = 0, misses = 0, evictions = 0;
    std::uint64_t cache_bytes = 0, objects_held = 0, drawn = 0;
    std::int64_t swap_ns = 0;  // steady clock at the swap
};

struct ServerFrameStats {
    double cull_ms = 0, serialize_ms = 0, send_ms = 0, wait_ready_ms = 0, wait_result_ms = 0;
    std::vector<std::uint64_t> bytes_to;   // per client, this frame (every message of the protocol)
    std::uint64_t bytes = 0;               // sum
    std::vector<std::uint64_t> objects_sent;  // per client
    std::int64_t release_ns = 0;           // steady clock when the swap was released
};

struct FrameRecord {
    int index = 0;
    ServerFrameStats server;
    std::vector<ClientFrameStats> clients;
    std::vector<Image> tiles;  // linear RGB per tile (empty where the client renders nothing: no renderer)
    double swap_skew_ms = 0;   // latest − earliest client swap
};

struct SessionResult {
    std::vector<FrameRecord> frames;  // the frames completed
    std::optional<std::string> fault; // why the run stopped early
    std::uint64_t result_bytes = 0;   // tile images sent back for the simulation (not part of the protocol's cost)
    std::size_t visible_pairs = 0;    // (object, tile) pairs over all frames
};

struct ServerOptions {
    double timeout_s = 5;
    bool hierarchical_cull = true;  // false: brute force (the same sets)
};

// Rank 0's side. `frames`: the camera path; `boxes` of the static scene at t = 0.
SessionResult run_server(Transport& net, const WallJob& job, const render::Scene& scene,
                         const std::vector<FrameView>& frames, const ServerOptions& opt = {});

// Renders `scene` (world space) with `view_projection` into a w x h linear RGB image.
using TileRenderFn = std::function<Image(const render::Scene& scene, const Mat4& view_projection, int w, int h)>;

struct ClientOptions {
    int stall_at_frame = -1;  // tests: stop answering at this frame (a silent client)
    int kill_at_frame = -1;   // tests under mpirun: SIGKILL itself at this frame (a dead client)
    bool send_image = true;   // the tile image back to the server (for simulate)
};

// A client's side of one session: waits for the setup, serves frames until
// the server says bye. Returns false when the server says finish (MPI: the
// process ends) or the session ended on an error.
bool run_client(Transport& net, const TileRenderFn& render, const ClientOptions& opt = {});

// The whole run in one process: the server and one thread per client; the GL
// renders on the calling thread (the one whose context is current), fed by the clients.
struct InProcessOptions {
    ServerOptions server;
    std::vector<ClientOptions> clients;  // per client (defaults where missing)
    InProcessHub::Tamper tamper;
};
SessionResult run_in_process(const WallJob& job, const render::Scene& scene, const std::vector<FrameView>& frames,
                             const TileRenderFn& render, const InProcessOptions& opt = {});

}  // namespace compdisp::wall
