// The compositor of core/composite/compositor.hpp on OpenGL ES 3: layers, pyramid and blend as render passes.
#pragma once

#include "core/base/error_text.hpp"
#include "core/composite/compositor.hpp"
#include "platform/egl/egl_context.hpp"

#include <GLES3/gl3.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace moodcam::composite {

// Every pass draws into textures of the whole frame's size (one per pyramid level), with the
// viewport set to the region's size at that level: the region moves and resizes every frame
// without any allocation. Region pixel (x, y) is window pixel (x, y) of every pass (no y flip),
// and textures hold row 0 of the frame first, so texelFetch(frame, (x, y)) is frame pixel (x, y).
// Colour channels stay in the frame's B, G, R order throughout.
//
// Passes per frame, with G_l and R_l RGBA16F:
//   layers     → G_0 = (D, M): face mesh (depth tested), then the mouth fan behind it
//   down       → G_l+1 = 2×2 mean of G_l, l = 0 .. L−2
//   top        → R_L−1 = M_L−1 ⊙ D_L−1
//   collapse   → R_l = M_l ⊙ (D_l − up(D_l+1)) + up(R_l+1), l = L−2 .. 1
//   output     → clamp(S + fade·R_0, 0, 1) into RGBA8 (R_0 computed in place), read back
// Bilinear taps (S(q) and up()) are texelFetch with float weights, as the CPU reference computes
// them, rather than the texture unit's filter, whose weight precision varies between GPUs.
class GlesCompositor final : public Compositor
{
public:
	// context: the one to draw with; null opens one (platform) in configure().
	explicit GlesCompositor(std::unique_ptr<EglContext> context = nullptr, EglPlatform platform = EglPlatform::Auto);
	~GlesCompositor() override;
	GlesCompositor(const GlesCompositor &) = delete;
	GlesCompositor &operator=(const GlesCompositor &) = delete;

	const char *name() const noexcept override { return "gles"; }
	// Opens the context if needed, makes it current on this thread, compiles the programs and
	// allocates every texture, framebuffer and staging buffer. compose() must then be called on
	// the same thread.
	Status configure(const CompositorSettings &settings) override;
	// No heap, except once per model: the first frame of a new topology (FaceLayers::triangles)
	// builds the GL vertex list and its buffers.
	bool compose(const FaceLayers &layers, ImageView frame) noexcept override;
	const char *lastError() const noexcept override { return error_.c_str(); }

	const EglContext *context() const noexcept { return context_.get(); }

private:
	struct Program {
		GLuint id = 0;
		// Uniform locations, -1 where the program has no such uniform.
		GLint targetCamera = -1, viewportPx = -1, depth = -1, lighting = -1, sourceCamera = -1, sampleBounds = -1,
		      regionOrigin = -1, coarseSize = -1, fade = -1, mouthAmount = -1, mouthOrigin = -1, mouthAxis = -1, mouthUpper = -1,
		      mouthLower = -1, teethPx = -1, teethColour = -1, cavityColour = -1, tongueColour = -1;
	};
	struct Level {
		int width = 0, height = 0; // allocated: the frame's size at this level
		GLuint gauss = 0, gaussFbo = 0; // G_l
		GLuint blend = 0, blendFbo = 0; // R_l (unused at level 0)
	};
	// One GL vertex per distinct (model vertex, UV) corner of the triangles.
	struct Topology {
		const render::Triangle *triangles = nullptr;
		std::size_t triangleCount = 0;
		const render::Triangle *triangleUvs = nullptr;
		std::size_t triangleUvCount = 0, uvCount = 0, vertexCount = 0;
		std::array<std::size_t, kMaxHoles> holeSizes {};
		// Each hole's fan in fanData_: first vertex and count (c, m_0 .. m_n−1, m_0), 0: no fan.
		std::array<GLint, kMaxHoles> fanFirst {};
		std::array<GLsizei, kMaxHoles> fanCount {};
		std::vector<int> vertex, uv; // per GL vertex: model vertex, UV index (-1: uv (0, 0))
		GLsizei indexCount = 0;
	};

	Status createPrograms();
	Status createTargets();
	void destroyGl() noexcept;
	bool prepareTopology(const FaceLayers &layers) noexcept;
	bool uploadAppearance(const fit::Appearance &appearance, unsigned generation) noexcept;
	bool uploadFrame(const ImageView &frame, const PixelRect &window) noexcept;
	PixelRect gatherVertices(const FaceLayers &layers) noexcept;
	void drawLayers(const FaceLayers &layers, const PixelRect &window) noexcept;
	static void setMouthUniforms(const Program &p, const MouthInterior &m, float amount) noexcept;
	void drawPyramid(const FaceLayers &layers, float fade) noexcept;
	bool checkGl(const char *stage) noexcept;

	std::unique_ptr<EglContext> context_;
	EglPlatform platform_;
	CompositorSettings settings_;
	bool configured_ = false;
	ErrorText error_;

	Program face_, fan_, down_, top_, collapse_, output_, outputTop_;
	GLuint frameTexture_ = 0, albedoTexture_ = 0, depthBuffer_ = 0;
	GLuint outputBuffer_ = 0, outputFbo_ = 0;
	GLuint faceVao_ = 0, faceVertices_ = 0, faceIndices_ = 0;
	GLuint fanVao_ = 0, fanVertices_ = 0, passVao_ = 0;
	std::array<Level, 8> levels_ {};

	Topology topology_;
	std::vector<float> vertexData_; // per GL vertex: target P, n, source P, n, uv (14 floats)
	std::vector<float> fanData_; // per fan vertex: target xy (region px), source xy (frame px); hole after hole
	std::vector<std::uint8_t> readback_; // RGBA of the region, frame-sized
	int albedoSize_ = 0;
	const fit::Appearance *appearance_ = nullptr;
	unsigned appearanceGeneration_ = 0;
	std::array<float, 27> lighting_ {}; // band-scaled SH lighting as 9 BGR triples
	float depthA_ = 1.0f, depthB_ = 0.0f; // clip z = a·z + b of the face pass
	bool faceInFront_ = false; // some target vertex in front of the camera
};

} // namespace moodcam::composite
