// OpenCV DNN form of the landmark network: TF "same" padding via pad_mode, depthwise as grouped
// convolution, the dense-block sums as Eltwise layers.
#include "tools/bench/opencv_landmark_net.hpp"

#include "core/nn/landmark_net.hpp"

#include <string>

namespace moodcam {

namespace {

using cv::dnn::LayerParams;
using cv::dnn::Net;

struct Builder {
	const nn::ModelFile &model;
	Net net;

	const float *data(const std::string &name)
	{
		const nn::Tensor *t = model.find(name);
		return t ? t->as<float>().data() : nullptr;
	}

	// HWIO (or depthwise [3][3][c][1]) float weights → OIHW blob.
	cv::Mat oihw(const float *hwio, int kh, int kw, int cin, int cout)
	{
		const int sizes[4] = { cout, cin, kh, kw };
		cv::Mat blob(4, sizes, CV_32F);
		float *b = blob.ptr<float>();
		for (int y = 0; y < kh; ++y)
			for (int x = 0; x < kw; ++x)
				for (int i = 0; i < cin; ++i)
					for (int o = 0; o < cout; ++o)
						b[((o * cin + i) * kh + y) * kw + x] = hwio[((y * kw + x) * cin + i) * cout + o];
		return blob;
	}

	int conv(const std::string &name, int input, cv::Mat weights, const float *bias, int cout, int kernel, int stride, int groups)
	{
		LayerParams p;
		p.name = name;
		p.type = "Convolution";
		p.set("kernel_size", kernel);
		p.set("stride", stride);
		p.set("pad_mode", "SAME");
		p.set("num_output", cout);
		p.set("group", groups);
		p.set("bias_term", bias != nullptr);
		p.blobs.push_back(weights);
		if (bias)
			p.blobs.push_back(cv::Mat(1, cout, CV_32F, const_cast<float *>(bias)).clone());
		const int id = net.addLayer(name, p.type, p);
		net.connect(input, 0, id, 0);
		return id;
	}

	int unary(const std::string &name, const char *type, int input, LayerParams p = {})
	{
		p.name = name;
		p.type = type;
		const int id = net.addLayer(name, type, p);
		net.connect(input, 0, id, 0);
		return id;
	}

	int sum(const std::string &name, std::initializer_list<int> inputs)
	{
		LayerParams p;
		p.name = name;
		p.type = "Eltwise";
		p.set("operation", "sum");
		const int id = net.addLayer(name, p.type, p);
		int slot = 0;
		for (int in : inputs)
			net.connect(in, 0, id, slot++);
		return id;
	}

	// depthwise 3×3 (no bias) then pointwise 1×1 + bias.
	int sepconv(const std::string &prefix, int input, int cin, int cout, int stride)
	{
		const float *dw = data(prefix + "depthwise_filter"), *pw = data(prefix + "pointwise_filter"), *b = data(prefix + "bias");
		const int d = conv(prefix + "dw", input, oihw(dw, 3, 3, 1, cin), nullptr, cin, 3, stride, cin);
		return conv(prefix + "pw", d, oihw(pw, 1, 1, cin, cout), b, cout, 1, 1, 1);
	}
};

} // namespace

Result<cv::dnn::Net> buildOpenCvLandmarkNet(const nn::ModelFile &model)
{
	// The float network's loader checks every name and shape this builder reads.
	auto check = nn::LandmarkNetF32::load(model);
	if (!check)
		return check.status();
	Builder b { model, {} };
	try {
		b.net.setInputsNames({ "input" });
		int x = 0;
		for (int blk = 0; blk < nn::kNumDenseBlocks; ++blk) {
			const nn::DenseBlockSpec &s = nn::kDenseBlocks[blk];
			const std::string p = "dense" + std::to_string(blk) + "/";
			int o1;
			if (blk == 0)
				o1 = b.conv(p + "conv0", x, b.oihw(b.data(p + "conv0/filters"), 3, 3, 3, s.cout), b.data(p + "conv0/bias"),
					    s.cout, 3, 2, 1);
			else
				o1 = b.sepconv(p + "conv0/", x, s.cin, s.cout, 2);
			o1 = b.unary(p + "relu1", "ReLU", o1);
			const int o2 = b.sepconv(p + "conv1/", o1, s.cout, s.cout, 1);
			const int in3 = b.unary(p + "relu2", "ReLU", b.sum(p + "sum2", { o1, o2 }));
			const int o3 = b.sepconv(p + "conv2/", in3, s.cout, s.cout, 1);
			const int in4 = b.unary(p + "relu3", "ReLU", b.sum(p + "sum3", { o1, o2, o3 }));
			const int o4 = b.sepconv(p + "conv3/", in4, s.cout, s.cout, 1);
			x = b.unary(p + "relu4", "ReLU", b.sum(p + "sum4", { o1, o2, o3, o4 }));
		}
		LayerParams pool;
		pool.set("pool", "ave");
		pool.set("global_pooling", true);
		x = b.unary("pool", "Pooling", x, pool);
		LayerParams fc;
		fc.set("num_output", nn::kLandmarkOutputs);
		fc.set("bias_term", true);
		fc.set("axis", 1);
		const float *w = b.data("fc/weights");
		cv::Mat wt(nn::kLandmarkOutputs, 256, CV_32F);
		for (int i = 0; i < 256; ++i)
			for (int o = 0; o < nn::kLandmarkOutputs; ++o)
				wt.at<float>(o, i) = w[i * nn::kLandmarkOutputs + o];
		fc.blobs.push_back(wt);
		fc.blobs.push_back(cv::Mat(1, nn::kLandmarkOutputs, CV_32F, const_cast<float *>(b.data("fc/bias"))).clone());
		b.unary("fc", "InnerProduct", x, fc);
		b.net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
		b.net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
	} catch (const cv::Exception &e) {
		return internalError(std::string("building the OpenCV DNN landmark network failed: ") + e.what());
	}
	return b.net;
}

void runOpenCvLandmarkNet(cv::dnn::Net &net, const float *input, float *out)
{
	const int sizes[4] = { 1, 3, nn::kLandmarkInputSize, nn::kLandmarkInputSize };
	cv::Mat blob(4, sizes, CV_32F);
	float *d = blob.ptr<float>();
	constexpr int plane = nn::kLandmarkInputSize * nn::kLandmarkInputSize;
	for (int i = 0; i < plane; ++i)
		for (int c = 0; c < 3; ++c)
			d[c * plane + i] = input[i * 3 + c];
	net.setInput(blob);
	const cv::Mat o = net.forward();
	std::copy(o.ptr<float>(), o.ptr<float>() + nn::kLandmarkOutputs, out);
}

} // namespace moodcam
