// GLES 3 passes of the composition: the face and mouth layers, the Gaussian and Laplacian pyramids, the blend.
#include "platform/gles/gles_compositor.hpp"

#include "platform/gles/gl_program.hpp"

#include "core/render/spherical_harmonics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <unordered_map>

namespace moodcam::composite {

namespace {

// Texture units, the same in every program.
constexpr GLint kFrameUnit = 0;
constexpr GLint kAlbedoUnit = 1;
constexpr GLint kGaussUnit = 2; // G_l
constexpr GLint kCoarseGaussUnit = 3; // G_l+1
constexpr GLint kCoarseBlendUnit = 4; // R_l+1

constexpr int kFloatsPerVertex = 15; // target P, n, source P, n (3 each), uv (2), mouth lining (1)
constexpr int kFloatsPerFanVertex = 4; // target xy, source xy
// The CPU rasterizer skips triangles at or behind this depth; vertices there take no part in
// the depth range or the sampled window either.
constexpr float kNearZ = 1e-3f;

// The length of each hole loop (what the fans' buffer layout depends on).
std::array<std::size_t, kMaxHoles> holeSizes(const FaceLayers &layers) noexcept
{
	std::array<std::size_t, kMaxHoles> sizes {};
	for (int h = 0; h < kMaxHoles; ++h)
		sizes[h] = layers.holes[h].size();
	return sizes;
}

const char *glErrorName(GLenum error) noexcept
{
	switch (error) {
	case GL_INVALID_ENUM:
		return "GL_INVALID_ENUM";
	case GL_INVALID_VALUE:
		return "GL_INVALID_VALUE";
	case GL_INVALID_OPERATION:
		return "GL_INVALID_OPERATION";
	case GL_INVALID_FRAMEBUFFER_OPERATION:
		return "GL_INVALID_FRAMEBUFFER_OPERATION";
	case GL_OUT_OF_MEMORY:
		return "GL_OUT_OF_MEMORY";
	default:
		return "an unknown GL error";
	}
}

constexpr const char *kHeader = R"(#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
)";

// A triangle over the whole viewport; the fragment shaders address texels by gl_FragCoord.
constexpr const char *kPassVertex = R"(
void main()
{
	gl_Position = vec4(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0, 0.0, 1.0);
}
)";

// The target mesh through the region's pinhole: window x = f·X/Z + cx − region.x + ½, so pixel
// (x, y) of the region, centred at (x, y) in render::Camera's convention, is window pixel (x, y).
// w = Z makes every varying perspective-correct: vSourcePosition interpolates to Σ λ_i P_i.
constexpr const char *kFaceVertex = R"(
uniform vec3 uTargetCamera; // focal, principal point in window pixels
uniform vec2 uViewportPx;
uniform vec2 uDepth; // clip z = uDepth.x·Z + uDepth.y
layout(location = 0) in vec3 aTargetPosition;
layout(location = 1) in vec3 aTargetNormal;
layout(location = 2) in vec3 aSourcePosition;
layout(location = 3) in vec3 aSourceNormal;
layout(location = 4) in vec2 aUv;
layout(location = 5) in float aLining;
out vec3 vSourcePosition;
out vec3 vTargetNormal;
out vec3 vSourceNormal;
out vec2 vUv;
out float vLining;
void main()
{
	vec3 p = aTargetPosition;
	vec2 windowTimesZ = uTargetCamera.x * p.xy + uTargetCamera.yz * p.z;
	gl_Position = vec4(2.0 * windowTimesZ / uViewportPx - p.z, uDepth.x * p.z + uDepth.y, p.z);
	vSourcePosition = aSourcePosition;
	vTargetNormal = aTargetNormal;
	vSourceNormal = aSourceNormal;
	vUv = aUv;
	vLining = aLining;
}
)";

// The mouth fan in 2D: w = 1, so the source position interpolates affinely (GLES has no
// noperspective).
constexpr const char *kFanVertex = R"(
uniform vec2 uViewportPx;
layout(location = 0) in vec2 aTarget; // region pixels
layout(location = 1) in vec2 aSource; // frame pixels
out vec2 vSource;
void main()
{
	gl_Position = vec4(2.0 * (aTarget + 0.5) / uViewportPx - 1.0, 0.0, 1.0);
	vSource = aSource;
}
)";

// S: the frame (B, G, R in .rgb), of which the window uSampleBounds has been uploaded this frame.
constexpr const char *kFrameSampling = R"(
uniform sampler2D uFrame;
uniform vec4 uSampleBounds; // first and last pixel of the uploaded window: x0, y0, x1, y1
uniform ivec2 uRegionOrigin;
// Bilinear at q (frame pixels, centres at integers), clamped to the edge pixels.
vec3 sampleFrame(vec2 q)
{
	q = clamp(q, uSampleBounds.xy, uSampleBounds.zw);
	ivec2 last = ivec2(uSampleBounds.zw);
	ivec2 i0 = min(ivec2(q), last);
	ivec2 i1 = min(i0 + 1, last);
	vec2 f = q - vec2(i0);
	vec3 a = texelFetch(uFrame, i0, 0).rgb;
	vec3 b = texelFetch(uFrame, ivec2(i1.x, i0.y), 0).rgb;
	vec3 c = texelFetch(uFrame, ivec2(i0.x, i1.y), 0).rgb;
	vec3 d = texelFetch(uFrame, i1, 0).rgb;
	vec3 top = a + f.x * (b - a);
	vec3 bottom = c + f.x * (d - c);
	return top + f.y * (bottom - top);
}
vec3 framePixel()
{
	return texelFetch(uFrame, ivec2(gl_FragCoord.xy) + uRegionOrigin, 0).rgb;
}
)";

// Step 2b (composite::MouthInterior, composite::mouthInteriorAt): the drawn inside of an opened
// mouth, mixed into C by uMouthAmount·w where w is the fragment's share of the mouth.
constexpr const char *kMouthInterior = R"(
uniform float uMouthAmount;
uniform vec2 uMouthOrigin;
uniform vec2 uMouthAxis;
uniform vec2 uMouthUpper[5];
uniform vec2 uMouthLower[5];
uniform vec2 uTeethPx; // upper, lower
uniform vec3 uTeethColour; // B, G, R
uniform vec3 uCavityColour;
uniform vec3 uTongueColour;
float lipSlope(vec2 lip[5], int i)
{
	int a = max(i - 1, 0), b = min(i + 1, 4);
	float du = lip[b].x - lip[a].x;
	return du > 1e-6 ? (lip[b].y - lip[a].y) / du : 0.0;
}
float lipHeight(vec2 lip[5], float u)
{
	if (u <= lip[0].x)
		return lip[0].y;
	for (int i = 1; i < 5; ++i)
		if (u <= lip[i].x) {
			float span = lip[i].x - lip[i - 1].x;
			if (!(span > 1e-6))
				return lip[i].y;
			float t = (u - lip[i - 1].x) / span, t2 = t * t, t3 = t2 * t;
			return (2.0 * t3 - 3.0 * t2 + 1.0) * lip[i - 1].y + (t3 - 2.0 * t2 + t) * span * lipSlope(lip, i - 1) +
			       (3.0 * t2 - 2.0 * t3) * lip[i].y + (t3 - t2) * span * lipSlope(lip, i);
		}
	return lip[4].y;
}
vec3 mixMouthInterior(vec3 c, float w)
{
	const float kEdgePx = 1.5;
	vec2 d = vec2(ivec2(gl_FragCoord.xy) + uRegionOrigin) - uMouthOrigin;
	float u = dot(d, uMouthAxis), v = uMouthAxis.x * d.y - uMouthAxis.y * d.x;
	float top = lipHeight(uMouthUpper, u), bottom = lipHeight(uMouthLower, u);
	float below = v - top, above = bottom - v;
	float inside = clamp(below / kEdgePx + 0.5, 0.0, 1.0) * clamp(above / kEdgePx + 0.5, 0.0, 1.0);
	float width = uMouthUpper[4].x;
	float side = width > 0.0 ? clamp(2.0 * min(u, width - u) / width, 0.0, 1.0) : 0.0;
	float reach = clamp(1.5 * side, 0.0, 1.0);
	vec2 teeth = reach * uTeethPx;
	float upperTooth = clamp(teeth.x - below + 0.5, 0.0, 1.0), lowerTooth = clamp(teeth.y - above + 0.5, 0.0, 1.0);
	float shadow = 0.7 + 0.3 * clamp(teeth.x > 0.0 ? 2.0 * below / teeth.x : 0.0, 0.0, 1.0);
	float t = clamp(upperTooth + lowerTooth, 0.0, 1.0);
	float gap = max(bottom - top, 1.0);
	float depth = smoothstep(0.0, 1.0, min(below, above) / (0.5 * gap));
	float light = (1.0 - 0.55 * depth) * (0.55 + 0.45 * side);
	float tongue = smoothstep(0.0, 1.0, 2.0 * side - 0.6) * smoothstep(0.0, 1.0, (0.45 * gap - (above - teeth.y)) / (0.15 * gap));
	vec3 cavity = (1.6 * light) * uCavityColour + tongue * (0.35 * light) * uTongueColour;
	vec3 drawn = cavity + t * ((upperTooth >= lowerTooth ? shadow : 1.0) * uTeethColour - cavity);
	return c + uMouthAmount * min(w, 1.0) * inside * (drawn - c);
}
)";

// C = S(q) + ρ(uv) ⊙ (shade(n*) − shade(n)); out (C − S(p), 1).
constexpr const char *kFaceFragment = R"(
uniform sampler2D uAlbedo; // R, G, B
uniform vec3 uSourceCamera; // focal, principal point in frame pixels
// Radiance coefficients (B, G, R) already scaled by Y_lm's constant and the band's Â_l/π, so
// shade(n) = Σ_k uLighting[k]·poly_k(n) is lightingᵀ·shShadingBasis(n).
uniform vec3 uLighting[9];
in vec3 vSourcePosition;
in vec3 vTargetNormal;
in vec3 vSourceNormal;
in vec2 vUv;
in float vLining;
layout(location = 0) out vec4 oLayer;
vec3 shade(vec3 n)
{
	return uLighting[0] + uLighting[1] * n.y + uLighting[2] * n.z + uLighting[3] * n.x + uLighting[4] * (n.x * n.y) +
	       uLighting[5] * (n.y * n.z) + uLighting[6] * (3.0 * n.z * n.z - 1.0) + uLighting[7] * (n.x * n.z) +
	       uLighting[8] * (n.x * n.x - n.y * n.y);
}
vec3 unitNormal(vec3 n)
{
	float length2 = dot(n, n);
	return length2 > 0.0 ? n * inversesqrt(length2) : vec3(0.0, 0.0, -1.0);
}
void main()
{
	vec2 q = uSourceCamera.x * vSourcePosition.xy / max(vSourcePosition.z, 1e-6) + uSourceCamera.yz;
	vec3 albedo = texture(uAlbedo, vec2(vUv.x, 1.0 - vUv.y)).bgr;
	vec3 c = sampleFrame(q) + albedo * (shade(unitNormal(vTargetNormal)) - shade(unitNormal(vSourceNormal)));
	if (uMouthAmount > 0.0 && vLining > 0.0)
		c = mixMouthInterior(c, vLining);
	oLayer = vec4(c - framePixel(), 1.0);
}
)";

// C = S(Σ β_i s_i); uMouthAmount is 0 but for the mouth's fan.
constexpr const char *kFanFragment = R"(
in vec2 vSource;
layout(location = 0) out vec4 oLayer;
void main()
{
	vec3 c = sampleFrame(vSource);
	if (uMouthAmount > 0.0)
		c = mixMouthInterior(c, 1.0);
	oLayer = vec4(c - framePixel(), 1.0);
}
)";

// G_l+1 = 2×2 mean of G_l; sides halve exactly, so every block lies inside the region.
constexpr const char *kDownFragment = R"(
uniform sampler2D uGauss;
layout(location = 0) out vec4 oGauss;
void main()
{
	ivec2 p = 2 * ivec2(gl_FragCoord.xy);
	oGauss = 0.25 * (texelFetch(uGauss, p, 0) + texelFetch(uGauss, p + ivec2(1, 0), 0) + texelFetch(uGauss, p + ivec2(0, 1), 0) +
			 texelFetch(uGauss, p + ivec2(1, 1), 0));
}
)";

constexpr const char *kTopFragment = R"(
uniform sampler2D uGauss;
layout(location = 0) out vec4 oBlend;
void main()
{
	vec4 g = texelFetch(uGauss, ivec2(gl_FragCoord.xy), 0);
	oBlend = vec4(g.a * g.rgb, 0.0);
}
)";

// up(): bilinear ×2 with pixel centres at half-integers and the region's edge pixels repeated.
// Fine pixel p sits at coarse coordinate p/2 − ¼: between coarse pixels (p − 1) >> 1 and the next,
// ¾ of the way for even p and ¼ for odd p.
constexpr const char *kUpsampling = R"(
uniform sampler2D uCoarseGauss;
uniform sampler2D uCoarseBlend;
uniform ivec2 uCoarseSize; // the region's size at the coarser level
vec4 upsample(sampler2D s, ivec2 p)
{
	ivec2 last = uCoarseSize - 1;
	ivec2 lo = (p - 1) >> 1;
	vec2 f = mix(vec2(0.75), vec2(0.25), vec2(p & 1));
	ivec2 hi = clamp(lo + 1, ivec2(0), last);
	lo = clamp(lo, ivec2(0), last);
	vec4 a = texelFetch(s, lo, 0);
	vec4 b = texelFetch(s, ivec2(hi.x, lo.y), 0);
	vec4 c = texelFetch(s, ivec2(lo.x, hi.y), 0);
	vec4 d = texelFetch(s, hi, 0);
	return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}
)";

// R_l = M_l ⊙ (D_l − up(D_l+1)) + up(R_l+1); at the top (one level only) R = M ⊙ D.
constexpr const char *kBlendTerm = R"(
uniform sampler2D uGauss;
vec3 blendTerm(ivec2 p)
{
	vec4 g = texelFetch(uGauss, p, 0);
#ifdef TOP_LEVEL
	return g.a * g.rgb;
#else
	return g.a * (g.rgb - upsample(uCoarseGauss, p).rgb) + upsample(uCoarseBlend, p).rgb;
#endif
}
)";

constexpr const char *kCollapseFragment = R"(
layout(location = 0) out vec4 oBlend;
void main()
{
	oBlend = vec4(blendTerm(ivec2(gl_FragCoord.xy)), 0.0);
}
)";

constexpr const char *kOutputFragment = R"(
uniform float uFade;
layout(location = 0) out vec4 oColour;
void main()
{
	oColour = vec4(clamp(framePixel() + uFade * blendTerm(ivec2(gl_FragCoord.xy)), 0.0, 1.0), 1.0);
}
)";

Status linkProgram(const std::string &vertex, const std::string &fragment, const char *what, GLuint &out)
{
	return linkGlProgram(kHeader + vertex, kHeader + fragment, std::string("GLES compositor: the ") + what, out);
}

GLuint makeTexture(GLenum internalFormat, int width, int height, GLint filter)
{
	GLuint texture = 0;
	glGenTextures(1, &texture);
	glBindTexture(GL_TEXTURE_2D, texture);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
	if (width > 0 && height > 0)
		glTexStorage2D(GL_TEXTURE_2D, 1, internalFormat, width, height);
	return texture;
}

void bindTexture(GLint unit, GLuint texture) noexcept
{
	glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(unit));
	glBindTexture(GL_TEXTURE_2D, texture);
}

// Projection as the CPU reference does it (z kept off zero), the principal point moved by the offset.
void project(const render::Camera &camera, float offsetX, float offsetY, const Eigen::Vector3f &p, float *out) noexcept
{
	const float z = std::max(p.z(), 1e-6f);
	out[0] = camera.focalPx * p.x() / z + (camera.cx - offsetX);
	out[1] = camera.focalPx * p.y() / z + (camera.cy - offsetY);
}

} // namespace

GlesCompositor::GlesCompositor(std::unique_ptr<EglContext> context, EglPlatform platform)
	: context_(std::move(context)), platform_(platform)
{}

GlesCompositor::~GlesCompositor()
{
	if (context_ && context_->makeCurrent())
		destroyGl();
}

void GlesCompositor::destroyGl() noexcept
{
	for (Program *p : { &face_, &fan_, &down_, &top_, &collapse_, &output_, &outputTop_ }) {
		if (p->id != 0)
			glDeleteProgram(p->id);
		*p = Program {};
	}
	for (Level &l : levels_) {
		const GLuint textures[] = { l.gauss, l.blend };
		const GLuint fbos[] = { l.gaussFbo, l.blendFbo };
		glDeleteTextures(2, textures);
		glDeleteFramebuffers(2, fbos);
		l = Level {};
	}
	const GLuint textures[] = { frameTexture_, albedoTexture_ };
	glDeleteTextures(2, textures);
	const GLuint renderbuffers[] = { depthBuffer_, outputBuffer_ };
	glDeleteRenderbuffers(2, renderbuffers);
	glDeleteFramebuffers(1, &outputFbo_);
	const GLuint buffers[] = { faceVertices_, faceIndices_, fanVertices_ };
	glDeleteBuffers(3, buffers);
	const GLuint arrays[] = { faceVao_, fanVao_, passVao_ };
	glDeleteVertexArrays(3, arrays);
	frameTexture_ = albedoTexture_ = depthBuffer_ = outputBuffer_ = outputFbo_ = 0;
	faceVertices_ = faceIndices_ = fanVertices_ = faceVao_ = fanVao_ = passVao_ = 0;
	topology_ = Topology {};
	albedoSize_ = 0;
	appearance_ = nullptr;
	configured_ = false;
}

Status GlesCompositor::configure(const CompositorSettings &settings)
{
	if (settings.width <= 0 || settings.height <= 0 || settings.levels < 1 || settings.levels > 8)
		return invalidArgument("GLES compositor: frame " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
				       " and pyramid levels " + std::to_string(settings.levels) + " must be positive and 1..8");
	if (!context_) {
		auto context = EglContext::open(platform_);
		if (!context)
			return context.status().withContext("GLES compositor");
		context_ = std::move(context).value();
	}
	if (!context_->makeCurrent())
		return unavailable(std::string("GLES compositor: eglMakeCurrent: ") + eglErrorName(eglGetError()));
	destroyGl();
	for (int i = 0; i < 8 && glGetError() != GL_NO_ERROR; ++i) { // someone else's errors
	}

	GLint maxSize = 0;
	glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
	if (settings.width > maxSize || settings.height > maxSize)
		return invalidArgument("GLES compositor: frame " + std::to_string(settings.width) + "x" + std::to_string(settings.height) +
				       " is larger than the GL's textures (" + std::to_string(maxSize) + " a side)");
	// The pyramid renders into half floats: core in GLES 3.2, an extension before.
	int major = 0, minor = 0;
	const bool es32 = std::sscanf(context_->version().c_str(), "OpenGL ES %d.%d", &major, &minor) == 2 && major * 10 + minor >= 32;
	if (!es32 && !context_->hasGlExtension("GL_EXT_color_buffer_float") && !context_->hasGlExtension("GL_EXT_color_buffer_half_float"))
		return unavailable("GLES compositor: " + context_->renderer() +
				   " cannot render into half-float textures (no GL_EXT_color_buffer_float)");

	settings_ = settings;
	MOODCAM_TRY(createPrograms());
	MOODCAM_TRY(createTargets());
	readback_.assign(static_cast<std::size_t>(settings.width) * static_cast<std::size_t>(settings.height) * 4, 0);
	if (GLenum e = glGetError(); e != GL_NO_ERROR)
		return internalError(std::string("GLES compositor: setting up the passes: ") + glErrorName(e));
	configured_ = true;
	error_.clear();
	return Status::ok();
}

Status GlesCompositor::createPrograms()
{
	const std::string pass = kPassVertex;
	const std::string collapse = std::string(kUpsampling) + kBlendTerm;
	MOODCAM_TRY(linkProgram(kFaceVertex, std::string(kFrameSampling) + kMouthInterior + kFaceFragment, "face layer", face_.id));
	MOODCAM_TRY(linkProgram(kFanVertex, std::string(kFrameSampling) + kMouthInterior + kFanFragment, "mouth layer", fan_.id));
	MOODCAM_TRY(linkProgram(pass, kDownFragment, "pyramid reduction", down_.id));
	MOODCAM_TRY(linkProgram(pass, kTopFragment, "pyramid top", top_.id));
	MOODCAM_TRY(linkProgram(pass, collapse + kCollapseFragment, "pyramid collapse", collapse_.id));
	MOODCAM_TRY(linkProgram(pass, std::string(kFrameSampling) + collapse + kOutputFragment, "output", output_.id));
	MOODCAM_TRY(linkProgram(pass, std::string("#define TOP_LEVEL 1\n") + kFrameSampling + collapse + kOutputFragment,
				"one-level output", outputTop_.id));

	for (Program *p : { &face_, &fan_, &down_, &top_, &collapse_, &output_, &outputTop_ }) {
		glUseProgram(p->id);
		const auto sampler = [&](const char *name, GLint unit) {
			const GLint location = glGetUniformLocation(p->id, name);
			if (location >= 0)
				glUniform1i(location, unit);
		};
		sampler("uFrame", kFrameUnit);
		sampler("uAlbedo", kAlbedoUnit);
		sampler("uGauss", kGaussUnit);
		sampler("uCoarseGauss", kCoarseGaussUnit);
		sampler("uCoarseBlend", kCoarseBlendUnit);
		p->targetCamera = glGetUniformLocation(p->id, "uTargetCamera");
		p->viewportPx = glGetUniformLocation(p->id, "uViewportPx");
		p->depth = glGetUniformLocation(p->id, "uDepth");
		p->lighting = glGetUniformLocation(p->id, "uLighting");
		p->sourceCamera = glGetUniformLocation(p->id, "uSourceCamera");
		p->sampleBounds = glGetUniformLocation(p->id, "uSampleBounds");
		p->regionOrigin = glGetUniformLocation(p->id, "uRegionOrigin");
		p->coarseSize = glGetUniformLocation(p->id, "uCoarseSize");
		p->fade = glGetUniformLocation(p->id, "uFade");
		p->mouthAmount = glGetUniformLocation(p->id, "uMouthAmount");
		p->mouthOrigin = glGetUniformLocation(p->id, "uMouthOrigin");
		p->mouthAxis = glGetUniformLocation(p->id, "uMouthAxis");
		p->mouthUpper = glGetUniformLocation(p->id, "uMouthUpper");
		p->mouthLower = glGetUniformLocation(p->id, "uMouthLower");
		p->teethPx = glGetUniformLocation(p->id, "uTeethPx");
		p->teethColour = glGetUniformLocation(p->id, "uTeethColour");
		p->cavityColour = glGetUniformLocation(p->id, "uCavityColour");
		p->tongueColour = glGetUniformLocation(p->id, "uTongueColour");
	}
	glUseProgram(0);
	return Status::ok();
}

Status GlesCompositor::createTargets()
{
	const int w = settings_.width, h = settings_.height;
	glDisable(GL_SCISSOR_TEST); // the clears below reach whole textures
	const auto complete = [](const char *what) -> Status {
		const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
		if (status == GL_FRAMEBUFFER_COMPLETE)
			return Status::ok();
		char code[16];
		std::snprintf(code, sizeof(code), "0x%04x", status);
		return unavailable(std::string("GLES compositor: the ") + what + " framebuffer is incomplete (status " + code + ")");
	};

	// The frame and the pyramid are read with texelFetch only (filtering plays no part; NEAREST
	// keeps them complete); the albedo through the texture unit's bilinear filter.
	frameTexture_ = makeTexture(GL_RGB8, w, h, GL_NEAREST);
	albedoTexture_ = makeTexture(GL_RGB16F, 0, 0, GL_LINEAR); // sized by the appearance

	glGenRenderbuffers(1, &depthBuffer_);
	glBindRenderbuffer(GL_RENDERBUFFER, depthBuffer_);
	glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
	glGenRenderbuffers(1, &outputBuffer_);
	glBindRenderbuffer(GL_RENDERBUFFER, outputBuffer_);
	glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
	glGenFramebuffers(1, &outputFbo_);
	glBindFramebuffer(GL_FRAMEBUFFER, outputFbo_);
	glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, outputBuffer_);
	MOODCAM_TRY(complete("output"));

	glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
	for (int l = 0; l < settings_.levels; ++l) {
		Level &level = levels_[l];
		level.width = std::max(1, w >> l);
		level.height = std::max(1, h >> l);
		level.gauss = makeTexture(GL_RGBA16F, level.width, level.height, GL_NEAREST);
		glGenFramebuffers(1, &level.gaussFbo);
		glBindFramebuffer(GL_FRAMEBUFFER, level.gaussFbo);
		glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, level.gauss, 0);
		if (l == 0)
			glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depthBuffer_);
		MOODCAM_TRY(complete("pyramid"));
		// Defined contents everywhere: a tap past a region's edge gets weight 0, and 0 · NaN of
		// never-written memory would still be NaN.
		glClear(GL_COLOR_BUFFER_BIT);
		if (l == 0)
			continue;
		level.blend = makeTexture(GL_RGBA16F, level.width, level.height, GL_NEAREST);
		glGenFramebuffers(1, &level.blendFbo);
		glBindFramebuffer(GL_FRAMEBUFFER, level.blendFbo);
		glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, level.blend, 0);
		MOODCAM_TRY(complete("pyramid"));
		glClear(GL_COLOR_BUFFER_BIT);
	}
	glBindFramebuffer(GL_FRAMEBUFFER, 0);

	glGenVertexArrays(1, &passVao_);
	glGenVertexArrays(1, &faceVao_);
	glGenBuffers(1, &faceVertices_);
	glGenBuffers(1, &faceIndices_);
	glBindVertexArray(faceVao_);
	glBindBuffer(GL_ARRAY_BUFFER, faceVertices_);
	glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, faceIndices_);
	constexpr GLsizei stride = kFloatsPerVertex * sizeof(float);
	const GLint sizes[] = { 3, 3, 3, 3, 2, 1 };
	std::size_t offset = 0;
	for (GLuint a = 0; a < 6; ++a) {
		glEnableVertexAttribArray(a);
		glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void *>(offset));
		offset += static_cast<std::size_t>(sizes[a]) * sizeof(float);
	}
	glGenVertexArrays(1, &fanVao_);
	glGenBuffers(1, &fanVertices_);
	glBindVertexArray(fanVao_);
	glBindBuffer(GL_ARRAY_BUFFER, fanVertices_);
	for (GLuint a = 0; a < 2; ++a) {
		glEnableVertexAttribArray(a);
		glVertexAttribPointer(a, 2, GL_FLOAT, GL_FALSE, kFloatsPerFanVertex * sizeof(float),
				      reinterpret_cast<const void *>(static_cast<std::size_t>(2 * a) * sizeof(float)));
	}
	glBindVertexArray(0);
	glBindBuffer(GL_ARRAY_BUFFER, 0);

	// Fixed state; every pass sets its own viewport, scissor and depth test.
	glDisable(GL_BLEND);
	glDisable(GL_CULL_FACE);
	glDisable(GL_DITHER);
	glEnable(GL_SCISSOR_TEST);
	return Status::ok();
}

bool GlesCompositor::prepareTopology(const FaceLayers &layers) noexcept
{
	Topology &t = topology_;
	if (t.triangles == layers.triangles.data() && t.triangleCount == layers.triangles.size() &&
	    t.triangleUvs == layers.triangleUvs.data() && t.triangleUvCount == layers.triangleUvs.size() &&
	    t.uvCount == layers.uvs.size() && t.vertexCount == layers.targetPositions.size() && holeSizes(layers) == t.holeSizes)
		return true;

	// A new model: its GL vertex list, once. The only allocation compose() makes.
	try {
		Topology next;
		next.triangles = layers.triangles.data();
		next.triangleCount = layers.triangles.size();
		next.triangleUvs = layers.triangleUvs.data();
		next.triangleUvCount = layers.triangleUvs.size();
		next.uvCount = layers.uvs.size();
		next.vertexCount = layers.targetPositions.size();
		next.holeSizes = holeSizes(layers);
		GLint fanVertices = 0;
		for (int h = 0; h < kMaxHoles; ++h) {
			next.fanFirst[h] = fanVertices;
			next.fanCount[h] = next.holeSizes[h] >= 3 ? static_cast<GLsizei>(next.holeSizes[h] + 2) : 0;
			fanVertices += next.fanCount[h];
		}
		// As the rasterizer: UVs only when every triangle has its UV triangle; triangles that
		// index outside the vertices are not drawn, a UV outside the UVs reads (0, 0).
		const bool haveUvs = !layers.uvs.empty() && layers.triangleUvs.size() == layers.triangles.size();
		std::unordered_map<std::uint64_t, std::uint32_t> corners;
		corners.reserve(3 * next.triangleCount);
		std::vector<std::uint32_t> indices;
		indices.reserve(3 * next.triangleCount);
		for (std::size_t i = 0; i < next.triangleCount; ++i) {
			const render::Triangle &tri = layers.triangles[i];
			if (!(static_cast<std::size_t>(tri[0]) < next.vertexCount && static_cast<std::size_t>(tri[1]) < next.vertexCount &&
			      static_cast<std::size_t>(tri[2]) < next.vertexCount))
				continue;
			bool uvValid = haveUvs;
			for (int k = 0; k < 3 && uvValid; ++k)
				uvValid = static_cast<std::size_t>(layers.triangleUvs[i][k]) < next.uvCount;
			for (int k = 0; k < 3; ++k) {
				const int uv = uvValid ? layers.triangleUvs[i][k] : -1;
				const std::uint64_t key = (static_cast<std::uint64_t>(tri[k]) << 32) | static_cast<std::uint32_t>(uv);
				const auto [at, added] = corners.try_emplace(key, static_cast<std::uint32_t>(next.vertex.size()));
				if (added) {
					next.vertex.push_back(tri[k]);
					next.uv.push_back(uv);
				}
				indices.push_back(at->second);
			}
		}
		vertexData_.assign(next.vertex.size() * kFloatsPerVertex, 0.0f);
		fanData_.assign(static_cast<std::size_t>(std::max(fanVertices, 1)) * kFloatsPerFanVertex, 0.0f);
		next.indexCount = static_cast<GLsizei>(indices.size());

		glBindVertexArray(faceVao_);
		glBindBuffer(GL_ARRAY_BUFFER, faceVertices_);
		glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertexData_.size() * sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
		glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)), indices.data(),
			     GL_STATIC_DRAW);
		glBindBuffer(GL_ARRAY_BUFFER, fanVertices_);
		glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(fanData_.size() * sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
		glBindVertexArray(0);
		t = std::move(next);
	} catch (const std::bad_alloc &) {
		topology_ = Topology {};
		error_.set("GLES compositor: out of memory building the mesh's vertex list");
		return false;
	}
	return checkGl("uploading the mesh topology");
}

bool GlesCompositor::checkGl(const char *stage) noexcept
{
	const GLenum e = glGetError();
	if (e == GL_NO_ERROR)
		return true;
	error_.set("GLES compositor: %s: %s", stage, glErrorName(e));
	for (int i = 0; i < 8 && glGetError() != GL_NO_ERROR; ++i) { // GL keeps one flag per error kind
	}
	return false;
}

bool GlesCompositor::uploadAppearance(const fit::Appearance &appearance, unsigned generation) noexcept
{
	if (&appearance == appearance_ && generation == appearanceGeneration_)
		return true;
	const int size = appearance.textureSize;
	bindTexture(kAlbedoUnit, albedoTexture_);
	glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
	glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
	// RGB floats as they are; the shader swaps them to the frame's B, G, R.
	if (size != albedoSize_)
		glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB16F, size, size, 0, GL_RGB, GL_FLOAT, appearance.albedo.data());
	else
		glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, size, size, GL_RGB, GL_FLOAT, appearance.albedo.data());

	// shShadingBasis's constants folded into the coefficients, channels as B, G, R.
	constexpr float kScale[render::kNumShCoefficients] = {
		render::kShY00 * render::kShLambert0, render::kShY1 * render::kShLambert1, render::kShY1 * render::kShLambert1,
		render::kShY1 * render::kShLambert1,  render::kShY2 * render::kShLambert2, render::kShY2 * render::kShLambert2,
		render::kShY20 * render::kShLambert2, render::kShY2 * render::kShLambert2, render::kShY22 * render::kShLambert2,
	};
	for (int k = 0; k < render::kNumShCoefficients; ++k)
		for (int c = 0; c < 3; ++c)
			lighting_[3 * k + c] = kScale[k] * appearance.lighting(k, 2 - c);
	glUseProgram(face_.id);
	glUniform3fv(face_.lighting, render::kNumShCoefficients, lighting_.data());
	if (!checkGl("uploading the appearance"))
		return false;
	appearance_ = &appearance;
	appearanceGeneration_ = generation;
	albedoSize_ = size;
	return true;
}

PixelRect GlesCompositor::gatherVertices(const FaceLayers &layers) noexcept
{
	const render::Camera &camera = layers.camera;
	const PixelRect &r = layers.region;
	float minX = std::numeric_limits<float>::infinity(), minY = minX, maxX = -minX, maxY = -minX;
	float minZ = minX, maxZ = 0.0f;
	for (std::size_t v = 0; v < topology_.vertexCount; ++v) {
		const Eigen::Vector3f &s = layers.sourcePositions[v];
		if (s.z() > kNearZ) {
			const float x = camera.focalPx * s.x() / s.z() + camera.cx, y = camera.focalPx * s.y() / s.z() + camera.cy;
			minX = std::min(minX, x), maxX = std::max(maxX, x);
			minY = std::min(minY, y), maxY = std::max(maxY, y);
		}
		const float z = layers.targetPositions[v].z();
		if (z > kNearZ) {
			minZ = std::min(minZ, z);
			maxZ = std::max(maxZ, z);
		}
	}

	// Depth in 1/Z between half the nearest and twice the farthest vertex: the window depth is
	// affine on screen, so the test orders fragments by their true Z as the CPU rasterizer does.
	faceInFront_ = maxZ > 0.0f;
	if (faceInFront_) {
		const float n = 0.5f * minZ, f = 2.0f * maxZ;
		depthA_ = (f + n) / (f - n);
		depthB_ = -2.0f * f * n / (f - n);
	}

	float *out = vertexData_.data();
	const bool lining = layers.mouthLining.size() == layers.targetPositions.size();
	for (std::size_t u = 0; u < topology_.vertex.size(); ++u, out += kFloatsPerVertex) {
		const int v = topology_.vertex[u], uv = topology_.uv[u];
		std::memcpy(out + 0, layers.targetPositions[v].data(), 3 * sizeof(float));
		std::memcpy(out + 3, layers.targetNormals[v].data(), 3 * sizeof(float));
		std::memcpy(out + 6, layers.sourcePositions[v].data(), 3 * sizeof(float));
		std::memcpy(out + 9, layers.sourceNormals[v].data(), 3 * sizeof(float));
		if (uv >= 0) {
			out[12] = layers.uvs[uv].x();
			out[13] = layers.uvs[uv].y();
		} else {
			out[12] = out[13] = 0.0f;
		}
		out[14] = lining ? layers.mouthLining[static_cast<std::size_t>(v)] : 0.0f;
	}

	// Each hole's fan (c, m_0, m_1, ..., m_n−1, m_0): target in region pixels, source in frame pixels.
	for (int h = 0; h < kMaxHoles; ++h) {
		const std::span<const int> loop = layers.holes[h];
		if (topology_.fanCount[h] == 0)
			continue;
		Eigen::Vector3f targetCentre = Eigen::Vector3f::Zero(), sourceCentre = Eigen::Vector3f::Zero();
		for (int v : loop) {
			targetCentre += layers.targetPositions[v];
			sourceCentre += layers.sourcePositions[v];
		}
		targetCentre /= static_cast<float>(loop.size());
		sourceCentre /= static_cast<float>(loop.size());
		float *fan = fanData_.data() + static_cast<std::size_t>(topology_.fanFirst[h]) * kFloatsPerFanVertex;
		const float rx = static_cast<float>(r.x), ry = static_cast<float>(r.y);
		project(camera, rx, ry, targetCentre, fan);
		project(camera, 0.0f, 0.0f, sourceCentre, fan + 2);
		for (std::size_t k = 0; k <= loop.size(); ++k) {
			const int v = loop[k % loop.size()];
			float *f = fan + (k + 1) * kFloatsPerFanVertex;
			project(camera, rx, ry, layers.targetPositions[v], f);
			project(camera, 0.0f, 0.0f, layers.sourcePositions[v], f + 2);
		}
	}

	// The frame window that holds every tap of S(q): projections of points on the source mesh
	// lie within its projected vertices' bounding box, plus the right-hand tap of bilinear.
	PixelRect window = r;
	if (minX <= maxX && minY <= maxY) {
		const float fw = static_cast<float>(settings_.width - 1), fh = static_cast<float>(settings_.height - 1);
		const int x0 = static_cast<int>(std::floor(std::clamp(minX, 0.0f, fw)));
		const int y0 = static_cast<int>(std::floor(std::clamp(minY, 0.0f, fh)));
		const int x1 = std::min(static_cast<int>(std::floor(std::clamp(maxX, 0.0f, fw))) + 1, settings_.width - 1);
		const int y1 = std::min(static_cast<int>(std::floor(std::clamp(maxY, 0.0f, fh))) + 1, settings_.height - 1);
		const int wx0 = std::min(r.x, x0), wy0 = std::min(r.y, y0);
		const int wx1 = std::max(r.x + r.width - 1, x1), wy1 = std::max(r.y + r.height - 1, y1);
		window = { wx0, wy0, wx1 - wx0 + 1, wy1 - wy0 + 1 };
	}
	return window;
}

bool GlesCompositor::uploadFrame(const ImageView &frame, const PixelRect &window) noexcept
{
	bindTexture(kFrameUnit, frameTexture_);
	const std::size_t stride = frame.strides[0];
	const std::uint8_t *first = frame.row(0, window.y) + 3 * static_cast<std::size_t>(window.x);
	// GL steps rows by ROW_LENGTH pixels rounded up to ALIGNMENT bytes: find the pair that
	// makes the frame's stride, else go row by row.
	const GLint rowLength = static_cast<GLint>(stride / 3);
	GLint alignment = 0;
	for (GLint a : { 1, 2, 4, 8 }) {
		const std::size_t step = (3 * static_cast<std::size_t>(rowLength) + a - 1) / a * a;
		if (step == stride) {
			alignment = a;
			break;
		}
	}
	if (alignment != 0) {
		glPixelStorei(GL_UNPACK_ALIGNMENT, alignment);
		glPixelStorei(GL_UNPACK_ROW_LENGTH, rowLength);
		glTexSubImage2D(GL_TEXTURE_2D, 0, window.x, window.y, window.width, window.height, GL_RGB, GL_UNSIGNED_BYTE, first);
	} else {
		glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
		glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
		for (int y = 0; y < window.height; ++y)
			glTexSubImage2D(GL_TEXTURE_2D, 0, window.x, window.y + y, window.width, 1, GL_RGB, GL_UNSIGNED_BYTE,
					first + y * stride);
	}
	glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
	return checkGl("uploading the frame");
}

void GlesCompositor::setMouthUniforms(const Program &p, const MouthInterior &m, float amount) noexcept
{
	float upper[2 * kMouthLipPoints], lower[2 * kMouthLipPoints];
	for (int i = 0; i < kMouthLipPoints; ++i) {
		upper[2 * i] = m.upper[i].x(), upper[2 * i + 1] = m.upper[i].y();
		lower[2 * i] = m.lower[i].x(), lower[2 * i + 1] = m.lower[i].y();
	}
	glUniform1f(p.mouthAmount, amount);
	glUniform2f(p.mouthOrigin, m.origin.x(), m.origin.y());
	glUniform2f(p.mouthAxis, m.axis.x(), m.axis.y());
	glUniform2fv(p.mouthUpper, kMouthLipPoints, upper);
	glUniform2fv(p.mouthLower, kMouthLipPoints, lower);
	glUniform2f(p.teethPx, m.upperTeeth, m.lowerTeeth);
	glUniform3f(p.teethColour, m.teeth.x(), m.teeth.y(), m.teeth.z());
	glUniform3f(p.cavityColour, m.cavity.x(), m.cavity.y(), m.cavity.z());
	glUniform3f(p.tongueColour, m.tongue.x(), m.tongue.y(), m.tongue.z());
}

void GlesCompositor::drawLayers(const FaceLayers &layers, const PixelRect &window) noexcept
{
	const PixelRect &r = layers.region;
	const render::Camera &camera = layers.camera;
	const float bounds[4] = { static_cast<float>(window.x), static_cast<float>(window.y),
				  static_cast<float>(window.x + window.width - 1), static_cast<float>(window.y + window.height - 1) };
	glBindFramebuffer(GL_FRAMEBUFFER, levels_[0].gaussFbo);
	glViewport(0, 0, r.width, r.height);
	glScissor(0, 0, r.width, r.height);
	glDepthMask(GL_TRUE);
	glClearDepthf(1.0f);
	glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
	glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
	glEnable(GL_DEPTH_TEST);
	glDepthFunc(GL_LESS); // the first of equal depths stays, as in the CPU rasterizer
	bindTexture(kFrameUnit, frameTexture_);
	bindTexture(kAlbedoUnit, albedoTexture_);

	if (faceInFront_ && topology_.indexCount > 0) {
		glUseProgram(face_.id);
		glUniform3f(face_.targetCamera, camera.focalPx, camera.cx - static_cast<float>(r.x) + 0.5f,
			    camera.cy - static_cast<float>(r.y) + 0.5f);
		glUniform2f(face_.viewportPx, static_cast<float>(r.width), static_cast<float>(r.height));
		glUniform2f(face_.depth, depthA_, depthB_);
		glUniform3f(face_.sourceCamera, camera.focalPx, camera.cx, camera.cy);
		glUniform4fv(face_.sampleBounds, 1, bounds);
		glUniform2i(face_.regionOrigin, r.x, r.y);
		setMouthUniforms(face_, layers.mouth, layers.mouth.amount);
		glDepthRangef(0.0f, 0.5f);
		glBindVertexArray(faceVao_);
		glBindBuffer(GL_ARRAY_BUFFER, faceVertices_);
		glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(vertexData_.size() * sizeof(float)), vertexData_.data());
		glDrawElements(GL_TRIANGLES, topology_.indexCount, GL_UNSIGNED_INT, nullptr);
	}

	// The holes behind the face: every fan fragment lies at depth ¾, behind all of the face's
	// (0..½), and LESS keeps the first fan triangle where two overlap, as the CPU loop does.
	if (topology_.fanFirst.back() + topology_.fanCount.back() > 0) {
		glUseProgram(fan_.id);
		glUniform2f(fan_.viewportPx, static_cast<float>(r.width), static_cast<float>(r.height));
		glUniform4fv(fan_.sampleBounds, 1, bounds);
		glUniform2i(fan_.regionOrigin, r.x, r.y);
		glDepthRangef(0.75f, 0.75f);
		glBindVertexArray(fanVao_);
		glBindBuffer(GL_ARRAY_BUFFER, fanVertices_);
		glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(fanData_.size() * sizeof(float)), fanData_.data());
		setMouthUniforms(fan_, layers.mouth, 0.0f);
		for (int h = 0; h < kMaxHoles; ++h)
			if (topology_.fanCount[h] > 0) {
				glUniform1f(fan_.mouthAmount, h == 0 ? layers.mouth.amount : 0.0f);
				glDrawArrays(GL_TRIANGLE_FAN, topology_.fanFirst[h], topology_.fanCount[h]);
			}
	}
	glDepthRangef(0.0f, 1.0f);
	glDisable(GL_DEPTH_TEST);
	glBindVertexArray(0);
}

void GlesCompositor::drawPyramid(const FaceLayers &layers, float fade) noexcept
{
	const int top = settings_.levels - 1;
	const PixelRect &r = layers.region;
	const auto target = [&](GLuint fbo, int level) {
		glBindFramebuffer(GL_FRAMEBUFFER, fbo);
		glViewport(0, 0, r.width >> level, r.height >> level);
		glScissor(0, 0, r.width >> level, r.height >> level);
	};
	glBindVertexArray(passVao_);

	glUseProgram(down_.id);
	for (int l = 0; l < top; ++l) {
		target(levels_[l + 1].gaussFbo, l + 1);
		bindTexture(kGaussUnit, levels_[l].gauss);
		glDrawArrays(GL_TRIANGLES, 0, 3);
	}
	if (top > 0) {
		glUseProgram(top_.id);
		target(levels_[top].blendFbo, top);
		bindTexture(kGaussUnit, levels_[top].gauss);
		glDrawArrays(GL_TRIANGLES, 0, 3);
		glUseProgram(collapse_.id);
		for (int l = top - 1; l >= 1; --l) {
			target(levels_[l].blendFbo, l);
			bindTexture(kGaussUnit, levels_[l].gauss);
			bindTexture(kCoarseGaussUnit, levels_[l + 1].gauss);
			bindTexture(kCoarseBlendUnit, levels_[l + 1].blend);
			glUniform2i(collapse_.coarseSize, r.width >> (l + 1), r.height >> (l + 1));
			glDrawArrays(GL_TRIANGLES, 0, 3);
		}
	}

	const Program &output = top > 0 ? output_ : outputTop_;
	glUseProgram(output.id);
	target(outputFbo_, 0);
	bindTexture(kFrameUnit, frameTexture_);
	bindTexture(kGaussUnit, levels_[0].gauss);
	if (top > 0) {
		bindTexture(kCoarseGaussUnit, levels_[1].gauss);
		bindTexture(kCoarseBlendUnit, levels_[1].blend);
		glUniform2i(output.coarseSize, r.width >> 1, r.height >> 1);
	}
	glUniform2i(output.regionOrigin, r.x, r.y);
	glUniform1f(output.fade, fade);
	glDrawArrays(GL_TRIANGLES, 0, 3);
	glBindVertexArray(0);

	glPixelStorei(GL_PACK_ALIGNMENT, 4); // RGBA rows: always 4-byte aligned
	glPixelStorei(GL_PACK_ROW_LENGTH, 0);
	glReadPixels(0, 0, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, readback_.data());
}

bool GlesCompositor::compose(const FaceLayers &layers, ImageView frame) noexcept
{
	if (!configured_) {
		error_.set("GLES compositor: not configured");
		return false;
	}
	const PixelRect &r = layers.region;
	const int multiple = 1 << (settings_.levels - 1);
	if (frame.format != PixelFormat::Bgr888 || frame.width != settings_.width || frame.height != settings_.height ||
	    frame.planes[0] == nullptr || frame.strides[0] < 3 * static_cast<std::size_t>(frame.width)) {
		error_.set("GLES compositor: frame is not Bgr888 of the configured size %dx%d", settings_.width, settings_.height);
		return false;
	}
	if (r.empty() || r.x < 0 || r.y < 0 || r.x + r.width > frame.width || r.y + r.height > frame.height || r.width % multiple != 0 ||
	    r.height % multiple != 0) {
		error_.set("GLES compositor: region %dx%d at (%d, %d) is outside the frame or not a multiple of %d", r.width, r.height, r.x,
			   r.y, multiple);
		return false;
	}
	const fit::Appearance *appearance = layers.appearance;
	if (appearance == nullptr || !appearance->valid || appearance->textureSize < 2 ||
	    appearance->albedo.size() != 3 * static_cast<std::size_t>(appearance->textureSize) * appearance->textureSize) {
		error_.set("GLES compositor: no valid appearance (albedo of textureSize² RGB texels and lighting)");
		return false;
	}
	const std::size_t vertices = layers.targetPositions.size();
	if (vertices == 0 || layers.targetNormals.size() != vertices || layers.sourcePositions.size() != vertices ||
	    layers.sourceNormals.size() != vertices) {
		error_.set("GLES compositor: target and source meshes need one position and normal per vertex each");
		return false;
	}
	for (const std::span<const int> loop : layers.holes)
		for (int v : loop)
			if (v < 0 || static_cast<std::size_t>(v) >= vertices) {
				error_.set("GLES compositor: hole loop vertex %d outside the mesh's %zu", v, vertices);
				return false;
			}
	if (!context_->makeCurrent()) {
		error_.set("GLES compositor: eglMakeCurrent: %s", eglErrorName(eglGetError()));
		return false;
	}
	for (int i = 0; i < 8 && glGetError() != GL_NO_ERROR; ++i) { // someone else's errors
	}

	if (!prepareTopology(layers) || !uploadAppearance(*appearance, layers.appearanceGeneration))
		return false;
	const PixelRect window = gatherVertices(layers);
	if (!uploadFrame(frame, window))
		return false;
	drawLayers(layers, window);
	drawPyramid(layers, std::clamp(layers.fade, 0.0f, 1.0f));
	if (!checkGl("drawing the composition"))
		return false;

	// The output's R, G, B channels hold the frame's B, G, R.
	for (int y = 0; y < r.height; ++y) {
		const std::uint8_t *in = readback_.data() + static_cast<std::size_t>(y) * r.width * 4;
		std::uint8_t *row = frame.row(0, r.y + y) + 3 * static_cast<std::size_t>(r.x);
		for (int x = 0; x < r.width; ++x) {
			row[3 * x + 0] = in[4 * x + 0];
			row[3 * x + 1] = in[4 * x + 1];
			row[3 * x + 2] = in[4 * x + 2];
		}
	}
	error_.clear();
	return true;
}

} // namespace moodcam::composite
