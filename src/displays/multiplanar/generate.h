// Generating facet images for an eye position, two ways:
//  (a) multi-pass: one render pass per facet with its Kooima off-axis projection;
//  (b) single pass (Harish & Narayanan, TVCG 2013): triangles binned to facets
//      on the CPU in parallel (frustum culling per facet through a cube map of
//      directions around the eye, and small-primitive culling: a triangle that
//      covers no pixel centre of a facet is not drawn there), one draw per
//      material and block of up to 16 facets (a multi-draw with one indexed
//      sub-draw per facet's bin, its baseInstance naming the facet and its
//      viewport) whose vertex stage pre-warps each vertex by the facet's
//      homography from a virtual camera's image plane into the facet's, its
//      tile of a quilt image the viewport and scissor (viewport arrays; clip
//      distances where the driver has no viewport index in the vertex stage),
//      and a depth-correcting fragment stage (the fragment writes the facet's
//      own depth z_f = d·a_f along its view ray).
// Both write the same quilt layout, so their pixels compare directly.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/image.h"
#include "displays/multiplanar/facets.h"
#include "render/context.h"
#include "render/framebuffer.h"
#include "render/scene.h"
#include "render/scene_renderer.h"

namespace compdisp::multiplanar {

// Which facets the eye sees from the front (lit); throws UserError naming
// `file`/`field` when the eye is on a facet's plane (within `tolerance` of the
// facet size) or in front of none of them.
std::vector<bool> visible_facets(const std::vector<Facet>& facets, const Vec3& eye, const std::string& file,
                                 const std::string& field, double tolerance = 1e-6);

// Tiles of facets packed into quilt images (shelf packing, rows of tiles).
struct QuiltTile {
    int facet = 0;
    int quilt = 0;
    Rect rect;  // GL window coordinates (origin bottom-left) inside the quilt
};
struct QuiltLayout {
    std::vector<std::pair<int, int>> sizes;  // per quilt: width, height
    std::vector<QuiltTile> tiles;            // one per facet, in facet order
};
QuiltLayout layout_quilts(const std::vector<Facet>& facets, int max_size);

// The (triangle, facet) pairs whose facet frustum the triangle may touch.
// Pairs are ordered by triangle (so material groups stay contiguous) and, per
// triangle, by facet. `lit` selects the facets; ids are facet indices.
struct Bins {
    std::vector<std::uint32_t> triangle;  // triangle index into the WorldScene
    std::vector<std::uint32_t> facet;     // facet index
    std::size_t size() const { return triangle.size(); }
};
// `cull_small`: also drop pairs whose triangle covers no pixel centre of the
// facet (small-primitive culling; such a triangle produces no fragment there).
Bins bin_triangles(const render::WorldScene& scene, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                   const Vec3& eye, double near_z, bool cull_small = true);
// The same pairs in chunks of `grain` consecutive triangles (chunk c holds
// triangles [c·grain, (c+1)·grain)), as the parallel binning produces them.
constexpr std::size_t kBinGrain = 4096;
// `chunks` is reused (its vectors keep their capacity from frame to frame).
void bin_triangle_chunks(const render::WorldScene& scene, const std::vector<Facet>& facets,
                         const std::vector<bool>& lit, const Vec3& eye, double near_z, std::size_t grain,
                         std::vector<Bins>& chunks, bool cull_small = true);

struct FrameTiming {
    double binning_ms = 0;  // CPU, single pass only
    double sort_ms = 0;     // CPU, single pass: counting the bins per (quilt, material, facet)
    double upload_ms = 0;   // CPU->GPU: the bins scattered into the mapped index buffer, the draw commands
    double gpu_ms = 0;      // GPU timestamps around the draws
    double wall_ms = 0;     // everything, until the GPU finished (glFinish)
    std::size_t passes = 0;           // draw passes (facets for multi-pass, 1 per quilt for single)
    std::size_t triangles_drawn = 0;  // triangles submitted (x facets for multi-pass)
};

// Where the single pass gets each fragment's facet depth: the source's
// depth-correcting fragment stage (z_f = d·a_f per fragment, written to
// gl_FragDepth, which turns early depth testing off), or per vertex (the
// facet's clip z is linear in its w, so the pre-warp can carry it exactly,
// keeping early depth tests).
enum class DepthCorrection { fragment, vertex };

// The quilts' render target formats (both methods draw into the same quilts).
struct QuiltFormat {
    render::ColorFormat color = render::ColorFormat::rgba32f;
    render::DepthFormat depth = render::DepthFormat::float32;
};

class FacetRenderer {
public:
    FacetRenderer(render::GlContext& gl, std::vector<Facet> facets, const render::WorldScene& scene, double near_z,
                  double far_z, QuiltFormat format = {});
    ~FacetRenderer();
    FacetRenderer(const FacetRenderer&) = delete;
    FacetRenderer& operator=(const FacetRenderer&) = delete;

    // A new frame of the same (animated) scene.
    void update_scene(const render::WorldScene& scene);

    FrameTiming render_multi_pass(const Vec3& eye, const std::vector<bool>& lit);
    FrameTiming render_single_pass(const Vec3& eye, const std::vector<bool>& lit,
                                   DepthCorrection depth = DepthCorrection::fragment);

    // Per facet, linear RGB; pixels outside the facet polygon and unlit facets are black.
    std::vector<Image> read_facets(const std::vector<bool>& lit) const;
    Image read_quilt(int quilt) const;
    const QuiltLayout& layout() const { return layout_; }
    const std::vector<Facet>& facets() const { return facets_; }
    // Small-primitive culling in the single pass's binning (on by default; the
    // benchmark turns it off to show what it saves).
    void set_cull_small_triangles(bool on) { cull_small_triangles_ = on; }
    // Benchmark only: the single pass does everything but its draw calls
    // (binning, sort, upload, clears), to separate the CPU side from the GL's.
    void set_single_pass_draws(bool on) { single_pass_draws_ = on; }
    // The single pass selects each facet's tile by viewport arrays where the
    // driver lets the vertex stage choose the viewport (default), else it maps
    // into the tile itself and clips with clip distances; tests compare the two.
    void set_viewport_arrays(bool on) { use_viewport_arrays_ = on; }
    bool viewport_arrays_available() const { return viewports_per_block_ > 0; }
    // The quilt textures (for simulation: facets drawn as textured polygons).
    GLuint quilt_texture(int quilt) const { return quilts_[quilt].color_texture(); }

private:
    void clear_quilts();
    render::GlContext& gl_;
    std::vector<Facet> facets_;
    const render::WorldScene* scene_;
    double near_, far_;
    QuiltLayout layout_;
    std::vector<render::Framebuffer> quilts_;
    std::unique_ptr<render::SceneRenderer> renderer_;
    render::ShaderProgram multi_program_;
    render::ShaderProgram single_programs_[2][2];  // [viewport arrays][vertex depth]
    int viewports_per_block_ = 0;                  // 0: no viewport index from the vertex stage on this driver
    bool use_viewport_arrays_ = true;
    GLuint bin_pairs_ = 0, facet_data_ = 0, bin_vao_ = 0, indirect_ = 0, instance_data_ = 0;
    std::size_t bin_capacity_ = 0;
    bool cull_small_triangles_ = true;
    bool single_pass_draws_ = true;
    std::uint32_t* bin_mapped_ = nullptr;  // bin_pairs_, persistently mapped
    std::vector<Bins> chunk_scratch_;      // per-frame scratch, kept to avoid reallocation
    std::vector<std::vector<std::uint32_t>> group_scratch_;
};

}  // namespace compdisp::multiplanar
