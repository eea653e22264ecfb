// EGL display and context set-up, with every refusal turned into a Status that names the call.
#include "platform/egl/egl_context.hpp"

#include "platform/system/errno_text.hpp"

#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <fcntl.h>
#include <gbm.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

namespace moodcam {

namespace {

// Whatever EGL refuses (no such display, version, memory), the GPU cannot give us a context.
Status eglFailure(const std::string &what) { return unavailable(what + ": " + eglErrorName(eglGetError())); }

// eglInitialize and eglTerminate act on the display, and EGL hands every caller the same display
// for the same platform and native display (Mesa's surfaceless one is a process-wide singleton).
// Terminating it under another EglContext would pull that context away, so the last owner does it.
std::mutex gDisplayMutex;
std::vector<std::pair<EGLDisplay, int>> gDisplayUsers;

void retainDisplay(EGLDisplay display)
{
	std::lock_guard lock(gDisplayMutex);
	for (auto &[d, users] : gDisplayUsers)
		if (d == display) {
			++users;
			return;
		}
	gDisplayUsers.emplace_back(display, 1);
}

void releaseDisplay(EGLDisplay display) noexcept
{
	std::lock_guard lock(gDisplayMutex);
	for (std::size_t i = 0; i < gDisplayUsers.size(); ++i)
		if (gDisplayUsers[i].first == display) {
			if (--gDisplayUsers[i].second == 0) {
				gDisplayUsers.erase(gDisplayUsers.begin() + static_cast<std::ptrdiff_t>(i));
				eglTerminate(display);
			}
			return;
		}
}

} // namespace

const char *eglPlatformName(EglPlatform platform) noexcept
{
	switch (platform) {
	case EglPlatform::Auto:
		return "auto";
	case EglPlatform::Gbm:
		return "gbm";
	case EglPlatform::Surfaceless:
		return "surfaceless";
	}
	return "unknown";
}

const char *eglErrorName(EGLint error) noexcept
{
	switch (error) {
	case EGL_SUCCESS:
		return "EGL_SUCCESS";
	case EGL_NOT_INITIALIZED:
		return "EGL_NOT_INITIALIZED";
	case EGL_BAD_ACCESS:
		return "EGL_BAD_ACCESS";
	case EGL_BAD_ALLOC:
		return "EGL_BAD_ALLOC";
	case EGL_BAD_ATTRIBUTE:
		return "EGL_BAD_ATTRIBUTE";
	case EGL_BAD_CONFIG:
		return "EGL_BAD_CONFIG";
	case EGL_BAD_CONTEXT:
		return "EGL_BAD_CONTEXT";
	case EGL_BAD_CURRENT_SURFACE:
		return "EGL_BAD_CURRENT_SURFACE";
	case EGL_BAD_DISPLAY:
		return "EGL_BAD_DISPLAY";
	case EGL_BAD_MATCH:
		return "EGL_BAD_MATCH";
	case EGL_BAD_NATIVE_PIXMAP:
		return "EGL_BAD_NATIVE_PIXMAP";
	case EGL_BAD_NATIVE_WINDOW:
		return "EGL_BAD_NATIVE_WINDOW";
	case EGL_BAD_PARAMETER:
		return "EGL_BAD_PARAMETER";
	case EGL_BAD_SURFACE:
		return "EGL_BAD_SURFACE";
	case EGL_CONTEXT_LOST:
		return "EGL_CONTEXT_LOST";
	default:
		return "an EGL error code outside the specification";
	}
}

bool eglListHas(const char *list, const char *name) noexcept
{
	if (list == nullptr || name == nullptr || name[0] == '\0')
		return false;
	const std::size_t length = std::strlen(name);
	for (const char *p = list; (p = std::strstr(p, name)) != nullptr; p += length) {
		const bool starts = p == list || p[-1] == ' ';
		const bool ends = p[length] == '\0' || p[length] == ' ';
		if (starts && ends)
			return true;
	}
	return false;
}

bool glCurrentContextHas(const char *name) noexcept
{
	GLint count = 0;
	glGetIntegerv(GL_NUM_EXTENSIONS, &count);
	for (GLint i = 0; i < count; ++i) {
		const GLubyte *e = glGetStringi(GL_EXTENSIONS, static_cast<GLuint>(i));
		if (e != nullptr && std::strcmp(reinterpret_cast<const char *>(e), name) == 0)
			return true;
	}
	return false;
}

Result<std::unique_ptr<EglContext>> EglContext::open(EglPlatform platform, std::string renderNode)
{
	std::unique_ptr<EglContext> context(new EglContext());
	if (platform == EglPlatform::Auto)
		platform = access(renderNode.c_str(), F_OK) == 0 ? EglPlatform::Gbm : EglPlatform::Surfaceless;
	MOODCAM_TRY(context->init(platform, renderNode));
	return context;
}

Status EglContext::init(EglPlatform platform, const std::string &renderNode)
{
	platform_ = platform;
	std::string where = "the surfaceless Mesa display";
	// The device first: a missing or locked GPU is the most telling reason to report.
	if (platform == EglPlatform::Gbm) {
		renderNode_ = renderNode;
		where = "the GBM display on " + renderNode;
		fd_ = ::open(renderNode.c_str(), O_RDWR | O_CLOEXEC);
		if (fd_ < 0) {
			const int error = errno;
			char buffer[128];
			return { statusCodeForErrno(error), "open " + renderNode + ": " + errnoText(error, buffer, sizeof(buffer)) };
		}
		gbm_ = gbm_create_device(fd_);
		if (gbm_ == nullptr)
			return unavailable("gbm_create_device on " + renderNode + ": the driver refused the device");
	}

	const char *clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
	if (!eglListHas(clientExtensions, "EGL_EXT_platform_base"))
		return unavailable("EGL: the library has no EGL_EXT_platform_base (no headless displays) for " + where);
	const auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
	if (getPlatformDisplay == nullptr)
		return unavailable("EGL: eglGetPlatformDisplayEXT is missing although EGL_EXT_platform_base is listed");
	if (platform == EglPlatform::Gbm) {
		if (!eglListHas(clientExtensions, "EGL_KHR_platform_gbm") && !eglListHas(clientExtensions, "EGL_MESA_platform_gbm"))
			return unavailable("EGL: the library has no GBM platform (EGL_KHR_platform_gbm) for " + where);
		display_ = getPlatformDisplay(EGL_PLATFORM_GBM_KHR, gbm_, nullptr);
	} else {
		if (!eglListHas(clientExtensions, "EGL_MESA_platform_surfaceless"))
			return unavailable("EGL: the library has no EGL_MESA_platform_surfaceless");
		display_ = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
	}
	if (display_ == EGL_NO_DISPLAY)
		return eglFailure("eglGetPlatformDisplayEXT for " + where);

	EGLint major = 0, minor = 0;
	if (!eglInitialize(display_, &major, &minor)) {
		Status s = eglFailure("eglInitialize on " + where);
		display_ = EGL_NO_DISPLAY; // not initialised: nothing to terminate
		return s;
	}
	retainDisplay(display_);

	const char *displayExtensions = eglQueryString(display_, EGL_EXTENSIONS);
	if (!eglListHas(displayExtensions, "EGL_KHR_surfaceless_context"))
		return unavailable("EGL on " + where + " has no EGL_KHR_surfaceless_context (a context without a surface)");
	dmabufImport_ = eglListHas(displayExtensions, "EGL_EXT_image_dma_buf_import");
	if (!eglBindAPI(EGL_OPENGL_ES_API))
		return eglFailure("eglBindAPI(EGL_OPENGL_ES_API) on " + where);

	// A context without a config when the display allows it; else any config that does GLES 3.
	EGLConfig config = EGL_NO_CONFIG_KHR;
	if (!eglListHas(displayExtensions, "EGL_KHR_no_config_context")) {
		const EGLint configAttributes[] = { EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_SURFACE_TYPE, EGL_DONT_CARE, EGL_NONE };
		EGLint count = 0;
		if (!eglChooseConfig(display_, configAttributes, &config, 1, &count))
			return eglFailure("eglChooseConfig (OpenGL ES 3) on " + where);
		if (count < 1)
			return unavailable("eglChooseConfig on " + where + ": no config renders OpenGL ES 3");
	}
	const EGLint contextAttributes[] = { EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE };
	context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, contextAttributes);
	if (context_ == EGL_NO_CONTEXT)
		return eglFailure("eglCreateContext (OpenGL ES 3.0) on " + where);
	if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
		return eglFailure("eglMakeCurrent (no surface) on " + where);

	const auto glText = [](GLenum name) {
		const GLubyte *text = glGetString(name);
		return text != nullptr ? std::string(reinterpret_cast<const char *>(text)) : std::string();
	};
	renderer_ = glText(GL_RENDERER);
	version_ = glText(GL_VERSION);
	int glMajor = 0;
	if (std::sscanf(version_.c_str(), "OpenGL ES %d", &glMajor) != 1 || glMajor < 3)
		return unavailable("the context on " + where + " is not OpenGL ES 3: GL_VERSION is '" + version_ + "'");
	return Status::ok();
}

EglContext::~EglContext() { release(); }

EglContext::EglContext(EglContext &&other) noexcept
	: platform_(other.platform_), renderNode_(std::move(other.renderNode_)), fd_(std::exchange(other.fd_, -1)),
	  gbm_(std::exchange(other.gbm_, nullptr)), display_(std::exchange(other.display_, EGL_NO_DISPLAY)),
	  context_(std::exchange(other.context_, EGL_NO_CONTEXT)), renderer_(std::move(other.renderer_)),
	  version_(std::move(other.version_)), dmabufImport_(other.dmabufImport_)
{}

EglContext &EglContext::operator=(EglContext &&other) noexcept
{
	if (this != &other) {
		release();
		platform_ = other.platform_;
		renderNode_ = std::move(other.renderNode_);
		fd_ = std::exchange(other.fd_, -1);
		gbm_ = std::exchange(other.gbm_, nullptr);
		display_ = std::exchange(other.display_, EGL_NO_DISPLAY);
		context_ = std::exchange(other.context_, EGL_NO_CONTEXT);
		renderer_ = std::move(other.renderer_);
		version_ = std::move(other.version_);
		dmabufImport_ = other.dmabufImport_;
	}
	return *this;
}

void EglContext::release() noexcept
{
	if (display_ != EGL_NO_DISPLAY) {
		if (context_ != EGL_NO_CONTEXT) {
			if (eglGetCurrentContext() == context_)
				eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
			eglDestroyContext(display_, context_);
		}
		releaseDisplay(display_);
	}
	context_ = EGL_NO_CONTEXT;
	display_ = EGL_NO_DISPLAY;
	if (gbm_ != nullptr)
		gbm_device_destroy(gbm_);
	gbm_ = nullptr;
	if (fd_ >= 0)
		::close(fd_);
	fd_ = -1;
}

bool EglContext::isCurrent() const noexcept { return context_ != EGL_NO_CONTEXT && eglGetCurrentContext() == context_; }

bool EglContext::makeCurrent() const noexcept
{
	if (context_ == EGL_NO_CONTEXT)
		return false;
	if (isCurrent())
		return true;
	return eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE;
}

bool EglContext::hasGlExtension(const char *name) const noexcept { return makeCurrent() && glCurrentContextHas(name); }

} // namespace moodcam
