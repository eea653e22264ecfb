// GBM surface, EGL window surface and one textured quad per frame, on the display's own card.
#include "platform/drm/gl_scanout.hpp"

#include "platform/egl/egl_context.hpp"
#include "platform/gles/gl_program.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
// After gl3.h, which defines what it uses.
#include <GLES2/gl2ext.h>
#include <drm_fourcc.h>
#include <gbm.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace moodcam {

namespace {

constexpr const char *kVertexShader = R"(#version 300 es
// A quad over the viewport; the texture's row 0 (the frame's top) at the top of the display.
uniform vec2 u_extent; // the frame's share of the texture
out vec2 v_uv;
void main() {
	vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
	v_uv = vec2(corner.x, 1.0 - corner.y) * u_extent;
	gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
)";

constexpr const char *kFragmentShader = R"(#version 300 es
precision mediump float;
uniform sampler2D u_frame;
uniform bool u_bgr; // bytes B, G, R uploaded as R, G, B
in vec2 v_uv;
out vec4 colour;
void main() {
	vec3 c = texture(u_frame, v_uv).rgb;
	colour = vec4(u_bgr ? c.bgr : c, 1.0);
}
)";

// The KMS framebuffer of one GBM buffer, removed when GBM destroys the buffer.
struct BufferFb {
	DrmApi *api;
	int fd;
	std::uint32_t fbId;
};

void destroyBufferFb(gbm_bo *, void *data)
{
	auto *fb = static_cast<BufferFb *>(data);
	(void)fb->api->rmFb(fb->fd, fb->fbId);
	delete fb;
}

} // namespace

struct GlScanout::Impl {
	DrmApi *api = nullptr;
	int fd = -1;
	std::string card;
	int width = 0, height = 0, maxWidth = 0, maxHeight = 0;
	gbm_device *gbm = nullptr;
	gbm_surface *surface = nullptr;
	EGLDisplay display = EGL_NO_DISPLAY;
	EGLContext context = EGL_NO_CONTEXT;
	EGLSurface window = EGL_NO_SURFACE;
	GLuint program = 0, texture = 0, vao = 0;
	GLint extent = -1, bgr = -1;
	// Frames through dmabufs: two linear XRGB8888 dumb buffers of the card, exported and imported
	// as EGL images, written in turn (a frame's buffer is written again two frames later, after
	// the flip to the frame between has completed, by when the GPU has long read it).
	PFNEGLDESTROYIMAGEKHRPROC destroyImage = nullptr;
	DrmDumbFramebuffer shared[2];
	EGLImageKHR images[2] = { EGL_NO_IMAGE_KHR, EGL_NO_IMAGE_KHR };
	GLuint sharedTextures[2] = { 0, 0 };
	int nextShared = 0;
	bool imported = false;
	gbm_bo *shown = nullptr; // on the display (or on its way out once pending is set)
	gbm_bo *pending = nullptr; // flipped to, not yet reported done

	~Impl()
	{
		if (display != EGL_NO_DISPLAY) {
			// The names are this context's: deleted only with it current, never in another one.
			if (context != EGL_NO_CONTEXT && eglMakeCurrent(display, window, window, context)) {
				if (program != 0)
					glDeleteProgram(program);
				if (texture != 0)
					glDeleteTextures(1, &texture);
				if (vao != 0)
					glDeleteVertexArrays(1, &vao);
				glDeleteTextures(2, sharedTextures);
				eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
			}
			if (surface != nullptr) {
				if (shown != nullptr)
					gbm_surface_release_buffer(surface, shown);
				if (pending != nullptr)
					gbm_surface_release_buffer(surface, pending);
			}
			for (EGLImageKHR image : images)
				if (image != EGL_NO_IMAGE_KHR && destroyImage != nullptr)
					destroyImage(display, image);
			if (window != EGL_NO_SURFACE)
				eglDestroySurface(display, window);
			if (context != EGL_NO_CONTEXT)
				eglDestroyContext(display, context);
			eglTerminate(display);
		}
		if (surface != nullptr)
			gbm_surface_destroy(surface);
		if (gbm != nullptr)
			gbm_device_destroy(gbm);
	}

	bool makeCurrent() const noexcept { return eglGetCurrentContext() == context || eglMakeCurrent(display, window, window, context); }
	// open() and write() may run on different threads, and a context current on one cannot be made
	// current on another: each draw takes it and lets it go.
	void release() const noexcept { eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }
	// Sets up the dmabuf path where EGL and GL can take it; says which path the frames take.
	std::string importFrames();
};

namespace {

// The bound texture: bilinear, edges clamped (the frame's share of it is what is drawn).
void setLinearClamped() noexcept
{
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
	glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

// Into the bound RGB8 texture.
void upload(const ImageView &frame) noexcept
{
	glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
	if (frame.strides[0] % 3 == 0) {
		glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(frame.strides[0] / 3));
		glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, frame.width, frame.height, GL_RGB, GL_UNSIGNED_BYTE, frame.planes[0]);
		glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
	} else { // rows padded to a length GL cannot count in pixels
		for (int y = 0; y < frame.height; ++y)
			glTexSubImage2D(GL_TEXTURE_2D, 0, 0, y, frame.width, 1, GL_RGB, GL_UNSIGNED_BYTE, frame.row(0, y));
	}
}

// XRGB8888 is a little-endian word: bytes B, G, R, X.
void toXrgb(const ImageView &frame, std::uint8_t *pixels, std::size_t pitchBytes) noexcept
{
	const int red = frame.format == PixelFormat::Rgb888 ? 0 : 2, blue = 2 - red;
	for (int y = 0; y < frame.height; ++y) {
		const std::uint8_t *in = frame.row(0, y);
		std::uint8_t *out = pixels + static_cast<std::size_t>(y) * pitchBytes;
		for (int x = 0; x < frame.width; ++x, in += 3, out += 4) {
			out[0] = in[blue];
			out[1] = in[1];
			out[2] = in[red];
			out[3] = 0xff;
		}
	}
}

} // namespace

std::string GlScanout::Impl::importFrames()
{
	Impl &m = *this;
	if (!eglListHas(eglQueryString(m.display, EGL_EXTENSIONS), "EGL_EXT_image_dma_buf_import"))
		return "frames uploaded (EGL has no EGL_EXT_image_dma_buf_import)";
	if (!glCurrentContextHas("GL_OES_EGL_image"))
		return "frames uploaded (GL has no GL_OES_EGL_image)";
	const auto createImage = reinterpret_cast<PFNEGLCREATEIMAGEKHRPROC>(eglGetProcAddress("eglCreateImageKHR"));
	m.destroyImage = reinterpret_cast<PFNEGLDESTROYIMAGEKHRPROC>(eglGetProcAddress("eglDestroyImageKHR"));
	const auto targetTexture = reinterpret_cast<PFNGLEGLIMAGETARGETTEXTURE2DOESPROC>(eglGetProcAddress("glEGLImageTargetTexture2DOES"));
	if (createImage == nullptr || m.destroyImage == nullptr || targetTexture == nullptr)
		return "frames uploaded (no eglCreateImageKHR or glEGLImageTargetTexture2DOES)";
	glGenTextures(2, m.sharedTextures);
	for (int b = 0; b < 2; ++b) {
		Status st = m.shared[b].create(*m.api, m.fd, m.maxWidth, m.maxHeight, m.card);
		if (!st.isOk())
			return "frames uploaded (a dumb buffer for the dmabuf: " + st.message() + ")";
		int dmabuf = -1;
		if (m.api->exportDmabuf(m.fd, m.shared[b].handle(), dmabuf) < 0) {
			const int error = errno;
			return std::string("frames uploaded (exporting a dumb buffer as a dmabuf: ") + std::strerror(error) + ")";
		}
		const EGLint attributes[] = { EGL_WIDTH,
					      m.maxWidth,
					      EGL_HEIGHT,
					      m.maxHeight,
					      EGL_LINUX_DRM_FOURCC_EXT,
					      static_cast<EGLint>(DRM_FORMAT_XRGB8888),
					      EGL_DMA_BUF_PLANE0_FD_EXT,
					      dmabuf,
					      EGL_DMA_BUF_PLANE0_OFFSET_EXT,
					      0,
					      EGL_DMA_BUF_PLANE0_PITCH_EXT,
					      static_cast<EGLint>(m.shared[b].pitchBytes()),
					      EGL_NONE };
		m.images[b] = createImage(m.display, EGL_NO_CONTEXT, EGL_LINUX_DMA_BUF_EXT, nullptr, attributes);
		const EGLint error = eglGetError();
		::close(dmabuf); // the image holds its own reference
		if (m.images[b] == EGL_NO_IMAGE_KHR)
			return std::string("frames uploaded (eglCreateImageKHR from a dmabuf: ") + eglErrorName(error) + ")";
		glBindTexture(GL_TEXTURE_2D, m.sharedTextures[b]);
		setLinearClamped();
		targetTexture(GL_TEXTURE_2D, static_cast<GLeglImageOES>(m.images[b]));
		if (const GLenum glError = glGetError(); glError != GL_NO_ERROR) {
			char text[96];
			std::snprintf(text, sizeof(text), "frames uploaded (a texture from the dmabuf's image: GL error 0x%04x)", glError);
			return text;
		}
	}
	m.imported = true;
	return "frames through dmabufs";
}

GlScanout::GlScanout(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

GlScanout::~GlScanout() = default;

Result<std::unique_ptr<GlScanout>> GlScanout::create(DrmApi &api, int fd, const std::string &cardPath, int width, int height, int maxWidth,
						     int maxHeight)
{
	auto impl = std::make_unique<Impl>();
	Impl &m = *impl;
	m.api = &api;
	m.fd = fd;
	m.card = cardPath;
	m.width = width;
	m.height = height;
	m.maxWidth = maxWidth;
	m.maxHeight = maxHeight;
	const std::string what = "hdmi-gl on " + cardPath;
	const auto eglFailed = [&what](const char *call) {
		return unavailable(what + ": " + call + " failed (" + eglErrorName(eglGetError()) + ")");
	};

	m.gbm = gbm_create_device(fd);
	if (m.gbm == nullptr)
		return unavailable(what + ": gbm_create_device: Mesa has no GBM driver for this card");
	m.surface = gbm_surface_create(m.gbm, static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height), GBM_FORMAT_XRGB8888,
				       GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING);
	if (m.surface == nullptr)
		return unavailable(what + ": gbm_surface_create " + std::to_string(width) + "x" + std::to_string(height) +
				   " XRGB8888 for scanout: " + std::strerror(errno));

	const auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
	if (getPlatformDisplay == nullptr)
		return unavailable(what + ": EGL has no eglGetPlatformDisplayEXT");
	m.display = getPlatformDisplay(EGL_PLATFORM_GBM_KHR, m.gbm, nullptr);
	if (m.display == EGL_NO_DISPLAY)
		return eglFailed("eglGetPlatformDisplayEXT(GBM)");
	if (!eglInitialize(m.display, nullptr, nullptr)) {
		Status s = eglFailed("eglInitialize");
		m.display = EGL_NO_DISPLAY;
		return s;
	}
	if (!eglBindAPI(EGL_OPENGL_ES_API))
		return eglFailed("eglBindAPI(EGL_OPENGL_ES_API)");

	// The config whose native visual is the surface's format: GBM refuses a window of another.
	const EGLint attributes[] = { EGL_SURFACE_TYPE,	   EGL_WINDOW_BIT,     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
				      EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE };
	EGLConfig configs[64];
	EGLint count = 0;
	if (!eglChooseConfig(m.display, attributes, configs, 64, &count))
		return eglFailed("eglChooseConfig");
	EGLConfig config = nullptr;
	for (EGLint i = 0; i < count && config == nullptr; ++i) {
		EGLint visual = 0;
		if (eglGetConfigAttrib(m.display, configs[i], EGL_NATIVE_VISUAL_ID, &visual) &&
		    visual == static_cast<EGLint>(GBM_FORMAT_XRGB8888))
			config = configs[i];
	}
	if (config == nullptr)
		return unavailable(what + ": no EGL config renders OpenGL ES 3 into XRGB8888 windows (" + std::to_string(count) +
				   " window configs)");
	const EGLint contextAttributes[] = { EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE };
	m.context = eglCreateContext(m.display, config, EGL_NO_CONTEXT, contextAttributes);
	if (m.context == EGL_NO_CONTEXT)
		return eglFailed("eglCreateContext (OpenGL ES 3.0)");
	m.window = eglCreateWindowSurface(m.display, config, reinterpret_cast<EGLNativeWindowType>(m.surface), nullptr);
	if (m.window == EGL_NO_SURFACE)
		return eglFailed("eglCreateWindowSurface on the GBM surface");
	if (!eglMakeCurrent(m.display, m.window, m.window, m.context))
		return eglFailed("eglMakeCurrent");
	// One swap per flip: the sink paces the frames, not the swap.
	eglSwapInterval(m.display, 0);

	MOODCAM_TRY(linkGlProgram(kVertexShader, kFragmentShader, what + ": the frame", m.program));
	m.extent = glGetUniformLocation(m.program, "u_extent");
	m.bgr = glGetUniformLocation(m.program, "u_bgr");
	glGenVertexArrays(1, &m.vao);
	const GLubyte *renderer = glGetString(GL_RENDERER);
	std::string rendererText = renderer != nullptr ? reinterpret_cast<const char *>(renderer) : "";
	std::string frames = m.importFrames();
	if (!m.imported) {
		glGenTextures(1, &m.texture);
		glBindTexture(GL_TEXTURE_2D, m.texture);
		setLinearClamped();
		glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGB8, maxWidth, maxHeight);
		if (glGetError() != GL_NO_ERROR)
			return unavailable(what + ": cannot allocate a " + std::to_string(maxWidth) + "x" + std::to_string(maxHeight) +
					   " texture");
	}
	m.release();
	std::unique_ptr<GlScanout> scanout(new GlScanout(std::move(impl)));
	scanout->renderer_ = std::move(rendererText);
	scanout->frames_ = std::move(frames);
	return scanout;
}

std::uint32_t GlScanout::swapAndLock() noexcept
{
	Impl &m = *impl_;
	if (!eglSwapBuffers(m.display, m.window)) {
		error_.set("hdmi-gl on %s: eglSwapBuffers failed (%s)", m.card.c_str(), eglErrorName(eglGetError()));
		return 0;
	}
	gbm_bo *bo = gbm_surface_lock_front_buffer(m.surface);
	if (bo == nullptr) {
		error_.set("hdmi-gl on %s: gbm_surface_lock_front_buffer gave no buffer", m.card.c_str());
		return 0;
	}
	auto *fb = static_cast<BufferFb *>(gbm_bo_get_user_data(bo));
	if (fb == nullptr) {
		std::uint32_t fbId = 0;
		if (m.api->addFb(m.fd, gbm_bo_get_width(bo), gbm_bo_get_height(bo), 24, 32, gbm_bo_get_stride(bo),
				 gbm_bo_get_handle(bo).u32, fbId) < 0) {
			const int error = errno;
			error_.set("hdmi-gl on %s: drmModeAddFB for a GBM buffer: %s", m.card.c_str(), std::strerror(error));
			gbm_surface_release_buffer(m.surface, bo);
			return 0;
		}
		// Once per GBM buffer (the surface keeps two to four), not per frame.
		fb = new BufferFb { m.api, m.fd, fbId };
		gbm_bo_set_user_data(bo, fb, destroyBufferFb);
	}
	if (m.pending != nullptr) // a flip never reported done: its buffer is shown now
		released();
	m.pending = bo;
	return fb->fbId;
}

std::uint32_t GlScanout::presentBlack() noexcept
{
	Impl &m = *impl_;
	if (!m.makeCurrent()) {
		error_.set("hdmi-gl on %s: eglMakeCurrent failed (%s)", m.card.c_str(), eglErrorName(eglGetError()));
		return 0;
	}
	glViewport(0, 0, m.width, m.height);
	glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
	glClear(GL_COLOR_BUFFER_BIT);
	const std::uint32_t fb = swapAndLock();
	m.release();
	return fb;
}

std::uint32_t GlScanout::present(const ImageView &frame, const DrmSinkRect &rect) noexcept
{
	Impl &m = *impl_;
	if (frame.format != PixelFormat::Bgr888 && frame.format != PixelFormat::Rgb888) {
		error_.set("hdmi-gl on %s: cannot draw a %s frame", m.card.c_str(), pixelFormatName(frame.format));
		return 0;
	}
	if (frame.width > m.maxWidth || frame.height > m.maxHeight) {
		error_.set("hdmi-gl on %s: a %dx%d frame is larger than the %dx%d the sink was opened for", m.card.c_str(), frame.width,
			   frame.height, m.maxWidth, m.maxHeight);
		return 0;
	}
	if (!m.makeCurrent()) {
		error_.set("hdmi-gl on %s: eglMakeCurrent failed (%s)", m.card.c_str(), eglErrorName(eglGetError()));
		return 0;
	}
	bool swapRedBlue = frame.format == PixelFormat::Bgr888;
	if (m.imported) {
		DrmDumbFramebuffer &buffer = m.shared[m.nextShared];
		toXrgb(frame, buffer.pixels(), buffer.pitchBytes());
		glBindTexture(GL_TEXTURE_2D, m.sharedTextures[m.nextShared]);
		m.nextShared ^= 1;
		swapRedBlue = false; // the image is sampled as R, G, B whatever the byte order
	} else {
		glBindTexture(GL_TEXTURE_2D, m.texture);
		upload(frame);
	}
	glViewport(0, 0, m.width, m.height);
	glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
	glClear(GL_COLOR_BUFFER_BIT);
	// GL's window origin is the bottom left.
	glViewport(rect.x, m.height - rect.y - rect.height, rect.width, rect.height);
	glUseProgram(m.program);
	glUniform2f(m.extent, static_cast<float>(frame.width) / static_cast<float>(m.maxWidth),
		    static_cast<float>(frame.height) / static_cast<float>(m.maxHeight));
	glUniform1i(m.bgr, swapRedBlue ? 1 : 0);
	glBindVertexArray(m.vao);
	glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
	const GLenum glError = glGetError();
	if (glError != GL_NO_ERROR) {
		error_.set("hdmi-gl on %s: drawing the frame: GL error 0x%04x", m.card.c_str(), glError);
		m.release();
		return 0;
	}
	const std::uint32_t fb = swapAndLock();
	m.release();
	return fb;
}

void GlScanout::notFlipped() noexcept
{
	Impl &m = *impl_;
	if (m.pending != nullptr)
		gbm_surface_release_buffer(m.surface, m.pending);
	m.pending = nullptr;
}

void GlScanout::released() noexcept
{
	Impl &m = *impl_;
	if (m.shown != nullptr)
		gbm_surface_release_buffer(m.surface, m.shown);
	m.shown = m.pending;
	m.pending = nullptr;
}

} // namespace moodcam
