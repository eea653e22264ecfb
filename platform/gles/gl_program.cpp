#include "platform/gles/gl_program.hpp"

#include <algorithm>
#include <cstring>

namespace moodcam {

namespace {

Status compileShader(GLenum type, const std::string &source, const std::string &what, GLuint &out)
{
	const char *kind = type == GL_VERTEX_SHADER ? " vertex" : " fragment";
	const GLuint shader = glCreateShader(type);
	if (shader == 0)
		return internalError(what + kind + " shader: glCreateShader failed");
	const char *text = source.c_str();
	glShaderSource(shader, 1, &text, nullptr);
	glCompileShader(shader);
	GLint ok = GL_FALSE;
	glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
	if (ok != GL_TRUE) {
		GLint length = 0;
		glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
		std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
		glGetShaderInfoLog(shader, length, nullptr, log.data());
		glDeleteShader(shader);
		log.resize(std::strlen(log.c_str()));
		return internalError(what + kind + " shader does not compile: " + log);
	}
	out = shader;
	return Status::ok();
}

} // namespace

Status linkGlProgram(const std::string &vertex, const std::string &fragment, const std::string &what, GLuint &out)
{
	GLuint vs = 0, fs = 0;
	MOODCAM_TRY(compileShader(GL_VERTEX_SHADER, vertex, what, vs));
	if (Status s = compileShader(GL_FRAGMENT_SHADER, fragment, what, fs); !s) {
		glDeleteShader(vs);
		return s;
	}
	const GLuint program = glCreateProgram();
	glAttachShader(program, vs);
	glAttachShader(program, fs);
	glLinkProgram(program);
	glDeleteShader(vs); // flagged; freed with the program
	glDeleteShader(fs);
	GLint ok = GL_FALSE;
	glGetProgramiv(program, GL_LINK_STATUS, &ok);
	if (ok != GL_TRUE) {
		GLint length = 0;
		glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
		std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
		glGetProgramInfoLog(program, length, nullptr, log.data());
		glDeleteProgram(program);
		log.resize(std::strlen(log.c_str()));
		return internalError(what + " program does not link: " + log);
	}
	out = program;
	return Status::ok();
}

} // namespace moodcam
