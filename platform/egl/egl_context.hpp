// A headless EGL display and GLES 3 context (GBM render node or Mesa surfaceless) that renders into FBOs.
#pragma once

#include "core/base/status.hpp"

#include <EGL/egl.h>

#include <memory>
#include <string>

struct gbm_device;

namespace moodcam {

enum class EglPlatform {
	Auto, // Gbm when the render node exists, else Surfaceless
	Gbm, // a GPU's render node through libgbm (the Pi's V3D)
	Surfaceless, // Mesa's surfaceless platform: no device at all (llvmpipe on a VM)
};

const char *eglPlatformName(EglPlatform platform) noexcept;
// "EGL_BAD_ALLOC" for EGL_BAD_ALLOC, "EGL error 0x300x" for a code EGL does not define.
const char *eglErrorName(EGLint error) noexcept;

// Whole-word search in a space-separated extension list ("EGL_KHR_a EGL_KHR_ab").
bool eglListHas(const char *list, const char *name) noexcept;
// Whether the GL context current on this thread lists the extension (GL_EXTENSIONS, whole names).
bool glCurrentContextHas(const char *name) noexcept;

inline constexpr const char *kDefaultRenderNode = "/dev/dri/renderD128";

// Owns the display, the context and, on GBM, the device and its file descriptor. The context has
// no surface (EGL_KHR_surfaceless_context): everything is drawn into framebuffer objects. A GL
// context is current on one thread at a time; the owner keeps to one thread.
class EglContext
{
public:
	// Initialises the display, creates a GLES 3 context and makes it current on the calling thread.
	static Result<std::unique_ptr<EglContext>> open(EglPlatform platform = EglPlatform::Auto,
							std::string renderNode = kDefaultRenderNode);

	~EglContext();
	EglContext(const EglContext &) = delete;
	EglContext &operator=(const EglContext &) = delete;
	EglContext(EglContext &&other) noexcept;
	EglContext &operator=(EglContext &&other) noexcept;

	// Makes the context current on the calling thread (nothing to do when it already is). False
	// with eglGetError() set when EGL refuses.
	bool makeCurrent() const noexcept;
	bool isCurrent() const noexcept;

	EglPlatform platform() const noexcept { return platform_; } // the one in use (never Auto)
	const std::string &renderNode() const noexcept { return renderNode_; } // empty on Surfaceless
	const std::string &renderer() const noexcept { return renderer_; } // GL_RENDERER: "llvmpipe (LLVM 15.0.6, 256 bits)"
	const std::string &version() const noexcept { return version_; } // GL_VERSION: "OpenGL ES 3.2 Mesa 22.3.6"
	// EGL_EXT_image_dma_buf_import: camera buffers can become textures without a copy.
	bool hasDmabufImport() const noexcept { return dmabufImport_; }
	// Whether the GL implementation lists the extension (GL_EXTENSIONS, whole names only).
	bool hasGlExtension(const char *name) const noexcept;

	EGLDisplay display() const noexcept { return display_; }
	EGLContext context() const noexcept { return context_; }

private:
	EglContext() = default;
	Status init(EglPlatform platform, const std::string &renderNode);
	void release() noexcept;

	EglPlatform platform_ = EglPlatform::Surfaceless;
	std::string renderNode_;
	int fd_ = -1;
	gbm_device *gbm_ = nullptr;
	EGLDisplay display_ = EGL_NO_DISPLAY;
	EGLContext context_ = EGL_NO_CONTEXT;
	std::string renderer_, version_;
	bool dmabufImport_ = false;
};

} // namespace moodcam
