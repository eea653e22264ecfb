// The composite stage's geometry (mouth loop, region) and its fail-safe: what goes out when the face
// is there, fades, vanishes, comes back, is late or passed through.
#include "core/composite/composite_stage.hpp"
#include "core/composite/face_layers.hpp"
#include "core/nn/model_file.hpp"

#include "tests/support/shipped_face_model.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <vector>

namespace moodcam::composite {
namespace {

const std::string &kFaceModel = test::kShippedFaceModel;
constexpr int kW = 640, kH = 480;

std::unique_ptr<fit::FaceModel> loadModel() { return test::loadShippedFaceModel(); }

#define REQUIRE_MODEL(model)                                                                                                               \
	if (!(model))                                                                                                                      \
	GTEST_SKIP() << "no face model at " << kFaceModel << " (build the native models first)"

// A face 50 cm in front of the camera, looking at it.
transform::TransformResult frontalFace()
{
	transform::TransformResult t;
	t.valid = true;
	t.delayFrames = 1;
	t.rotation = Eigen::Vector3f(1.0f, -1.0f, -1.0f).asDiagonal(); // model (+y up, +z out) → camera
	t.translation = Eigen::Vector3f(0.0f, 0.0f, 60.0f);
	t.focalPx = 700.0f;
	return t;
}

fit::Appearance flatAppearance()
{
	fit::Appearance a;
	a.textureSize = 4;
	a.albedo.assign(3 * 16, 0.6f);
	a.lighting(0, 0) = a.lighting(0, 1) = a.lighting(0, 2) = 3.5449077f; // √(4π): shading 1
	a.lighting(2, 0) = a.lighting(2, 1) = a.lighting(2, 2) = -0.8f; // light from the camera
	a.valid = true;
	return a;
}

// Each hole: a closed loop of boundary edges, no vertex twice, around the mean of its landmarks.
void expectLoopAround(const fit::FaceModel &model, const std::vector<int> &l, int firstLandmark, int lastLandmark)
{
	ASSERT_GE(l.size(), 20u);
	EXPECT_EQ(std::set<int>(l.begin(), l.end()).size(), l.size()) << "no vertex twice";
	// Consecutive vertices (and last → first) share an edge that only one triangle uses.
	std::map<std::pair<int, int>, int> uses;
	for (const render::Triangle &t : model.triangles)
		for (int k = 0; k < 3; ++k)
			++uses[{ std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]) }];
	for (std::size_t k = 0; k < l.size(); ++k) {
		const int a = l[k], b = l[(k + 1) % l.size()];
		EXPECT_EQ(uses[std::make_pair(std::min(a, b), std::max(a, b))], 1) << "edge " << a << "-" << b;
	}
	// It surrounds the landmarks: their mean is within the loop's extent.
	Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo, mean = Eigen::Vector3f::Zero();
	for (int v : l)
		lo = lo.cwiseMin(model.neutral[v]), hi = hi.cwiseMax(model.neutral[v]);
	for (int i = firstLandmark; i <= lastLandmark; ++i)
		mean += model.neutral[model.landmarkVertices[i]] / static_cast<float>(lastLandmark - firstLandmark + 1);
	EXPECT_GT(mean.x(), lo.x());
	EXPECT_LT(mean.x(), hi.x());
	EXPECT_GT(mean.y(), lo.y() - 0.5f);
	EXPECT_LT(mean.y(), hi.y() + 0.5f);
}

TEST(FaceHoles, AreClosedBoundaryLoopsAroundTheLipsAndEachEye)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	auto holes = findFaceHoles(*model);
	ASSERT_TRUE(holes) << holes.status().message();
	expectLoopAround(*model, holes->mouth, 60, 67);
	expectLoopAround(*model, holes->rightEye, 36, 41);
	expectLoopAround(*model, holes->leftEye, 42, 47);
	std::set<int> all(holes->mouth.begin(), holes->mouth.end());
	all.insert(holes->rightEye.begin(), holes->rightEye.end());
	all.insert(holes->leftEye.begin(), holes->leftEye.end());
	EXPECT_EQ(all.size(), holes->mouth.size() + holes->rightEye.size() + holes->leftEye.size()) << "three different loops";
}

TEST(FaceHoles, AMeshWithoutEyeOpeningsHasOnlyTheMouth)
{
	auto model = loadModel();
	REQUIRE_MODEL(model);
	auto holes = findFaceHoles(*model);
	ASSERT_TRUE(holes) << holes.status().message();
	// Close both eyes with a fan of triangles over each loop: they stop being boundaries.
	fit::FaceModel closed = *model;
	for (const std::vector<int> *eye : { &holes->rightEye, &holes->leftEye })
		for (std::size_t k = 1; k + 1 < eye->size(); ++k)
			closed.triangles.push_back({ (*eye)[0], (*eye)[k], (*eye)[k + 1] });
	auto without = findFaceHoles(closed);
	ASSERT_TRUE(without) << without.status().message();
	EXPECT_EQ(without->mouth, holes->mouth);
	EXPECT_TRUE(without->rightEye.empty());
	EXPECT_TRUE(without->leftEye.empty());
	// And without the mouth opening there is nothing to warp the mouth into: refused, named.
	for (std::size_t k = 1; k + 1 < holes->mouth.size(); ++k)
		closed.triangles.push_back({ holes->mouth[0], holes->mouth[k], holes->mouth[k + 1] });
	auto none = findFaceHoles(closed);
	ASSERT_FALSE(none);
	EXPECT_NE(none.status().message().find("mouth"), std::string::npos) << none.status().message();
}

TEST(AlignedRegion, GrowsAlignsAndStaysInsideTheFrame)
{
	const PixelRect r = alignedRegion(100.2f, 50.0f, 200.7f, 180.0f, 8, 16, kW, kH);
	EXPECT_EQ(r.width % 16, 0);
	EXPECT_EQ(r.height % 16, 0);
	EXPECT_LE(r.x, 92);
	EXPECT_GE(r.x + r.width, 210);
	EXPECT_LE(r.y, 42);
	EXPECT_GE(r.y + r.height, 189);
	// At the frame's edge the region is moved inside, not cut.
	const PixelRect e = alignedRegion(-30.0f, 400.0f, 60.0f, 470.0f, 8, 16, kW, kH);
	EXPECT_EQ(e.x, 0);
	EXPECT_LE(e.y + e.height, kH);
	EXPECT_GE(e.width, 68);
	EXPECT_EQ(e.width % 16, 0);
	EXPECT_EQ(e.height % 16, 0);
	// Larger than the frame: the whole (aligned) frame.
	const PixelRect big = alignedRegion(-1000.0f, -1000.0f, 2000.0f, 2000.0f, 8, 16, kW, kH);
	EXPECT_EQ(big.x, 0);
	EXPECT_EQ(big.width, kW);
	EXPECT_EQ(big.height, kH);
	EXPECT_TRUE(alignedRegion(-100.0f, -100.0f, -50.0f, -50.0f, 8, 16, kW, kH).empty()) << "entirely outside";
	EXPECT_TRUE(alignedRegion(5.0f, 5.0f, 1.0f, 1.0f, 8, 16, kW, kH).empty()) << "an empty box";
}

TEST(FaceLayerBuilder, PosesBothMeshesAndFramesTheFace)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model, { kW, kH, 5 }).isOk());
	transform::TransformResult t = frontalFace();
	const int jaw = model->expressionIndex("jawOpen");
	ASSERT_GE(jaw, 0);
	t.expression(jaw) = 0.8f;
	const fit::Appearance appearance = flatAppearance();
	FaceLayers layers;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 0.5f, layers));
	EXPECT_EQ(layers.targetPositions.size(), static_cast<std::size_t>(model->vertexCount));
	EXPECT_EQ(layers.fade, 0.5f);
	EXPECT_EQ(layers.region.width % 16, 0);
	EXPECT_GT(layers.region.width, 100);
	EXPECT_LT(layers.region.width, kW);
	// The chin moves down (camera +y) with the open jaw on the target only.
	const int chin = model->landmarkVertices[8];
	EXPECT_GT(layers.targetPositions[chin].y() - layers.sourcePositions[chin].y(), 0.5f);
	// Behind the camera: nothing to draw.
	t.translation.z() = -60.0f;
	EXPECT_FALSE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers));
}

TEST(FaceLayerBuilder, DrawsAMouthInteriorOnlyWhereTheTargetOpensTheMouthPastTheSource)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model, { kW, kH, 5 }).isOk());
	const fit::Appearance appearance = flatAppearance();
	const int jaw = model->expressionIndex("jawOpen"), smile = model->expressionIndex("mouthSmile_L");
	ASSERT_GE(jaw, 0);
	ASSERT_GE(smile, 0);
	FaceLayers layers;

	// The lining: weight 1 on the hole loop and the inner lips, 0 on the outer lips and the skin.
	transform::TransformResult t = frontalFace();
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers));
	ASSERT_EQ(layers.mouthLining.size(), static_cast<std::size_t>(model->vertexCount));
	for (int v : builder.holes().mouth)
		EXPECT_EQ(layers.mouthLining[v], 1.0f) << "hole vertex " << v;
	for (int i = 60; i <= 67; ++i)
		EXPECT_GT(layers.mouthLining[model->landmarkVertices[i]], 0.0f) << "landmark " << i;
	for (int i : { 8, 30, 48, 51, 54, 57 }) // chin, nose, outer lips
		EXPECT_EQ(layers.mouthLining[model->landmarkVertices[i]], 0.0f) << "landmark " << i;
	EXPECT_EQ(layers.mouth.amount, 0.0f) << "the same face: nothing drawn";

	// A smile on a closed mouth parts the lips a little: still nothing drawn.
	t.expression(smile) = 0.8f;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers));
	EXPECT_EQ(layers.mouth.amount, 0.0f);

	// A dropped jaw from a closed mouth: the interior, between the target's inner lips.
	t.expression.setZero();
	t.expression(jaw) = 0.8f;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers));
	const MouthInterior &m = layers.mouth;
	EXPECT_EQ(m.amount, 1.0f);
	EXPECT_NEAR(m.axis.norm(), 1.0f, 1e-5f);
	EXPECT_NEAR(m.axis.x(), 1.0f, 0.05f) << "a frontal, upright face: the mouth runs along the frame's x";
	const float gap = m.lower[2].y() - m.upper[2].y();
	EXPECT_GT(gap, 8.0f) << "the lower lip lies below the upper one, pixels apart";
	EXPECT_NEAR(m.upper[0].x(), 0.0f, 1e-4f);
	for (int i = 1; i < kMouthLipPoints; ++i)
		EXPECT_GE(m.upper[i].x(), m.upper[i - 1].x());
	EXPECT_GT(m.upperTeeth, 0.0f);
	EXPECT_LT(m.upperTeeth + m.lowerTeeth, gap) << "the cavity shows between the teeth";
	const auto luma = [](const Eigen::Vector3f &bgr) { return 0.114f * bgr.x() + 0.587f * bgr.y() + 0.299f * bgr.z(); };
	EXPECT_LT(luma(m.cavity), 0.15f);
	EXPECT_GT(luma(m.teeth), 0.6f) << "teeth brighter than the skin (albedo 0.6, lit from the camera)";
	// Where it draws what: the cavity in the middle, teeth under the upper lip, nothing outside.
	const Eigen::Vector2f across = m.axis, down(-m.axis.y(), m.axis.x());
	const auto at = [&](float u, float v) { return mouthInteriorAt(m, m.origin + u * across + v * down); };
	const float middle = m.upper[2].x(), upper = m.upper[2].y(), lower = m.lower[2].y();
	EXPECT_EQ(at(middle, 0.5f * (upper + lower)).w(), 1.0f);
	// Dark in the middle, darker than just inside the lips towards a corner, where the light falls in.
	const float deep = luma(at(middle, 0.5f * (upper + lower)).head<3>());
	EXPECT_LT(deep, 0.15f);
	const float quarter = m.upper[1].x();
	const float nearLip = luma(at(quarter, m.upper[1].y() + m.upperTeeth + 1.0f).head<3>());
	EXPECT_GT(at(quarter, m.upper[1].y() + m.upperTeeth + 1.0f).w(), 0.99f);
	EXPECT_GT(nearLip, deep);
	EXPECT_GT(luma(at(middle, upper + 0.5f * m.upperTeeth).head<3>()), 0.5f) << "an upper tooth";
	EXPECT_EQ(at(middle, upper - 2.0f).w(), 0.0f) << "above the upper lip";
	EXPECT_EQ(at(middle, lower + 2.0f).w(), 0.0f) << "below the lower lip";

	// Speech opening the source as far: its own interior, nothing drawn.
	t.source(jaw) = 0.8f;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers));
	EXPECT_EQ(layers.mouth.amount, 0.0f);
}

// The landmarks of a posed mesh, as the camera of `t` sees them.
Landmarks projectedLandmarks(const fit::FaceModel &model, const transform::TransformResult &t, const fit::ExpressionVector &v)
{
	fit::PosedFace posed;
	EXPECT_TRUE(posed.configure(model).isOk());
	fit::FitResult pose;
	pose.rotation = t.rotation, pose.translation = t.translation, pose.focalPx = t.focalPx;
	posed.pose(fit::IdentityVector::Zero(), v, pose);
	const render::Camera camera = fit::PosedFace::camera(pose, kW, kH);
	Landmarks l {};
	for (int i = 0; i < kNumLandmarks; ++i) {
		const Eigen::Vector3f &p = posed.positions()[static_cast<std::size_t>(model.landmarkVertices[i])];
		l[static_cast<std::size_t>(i)] = { camera.focalPx * p.x() / p.z() + camera.cx, camera.focalPx * p.y() / p.z() + camera.cy };
	}
	return l;
}

TEST(FaceLayerBuilder, TheDrawnInteriorSitsBetweenTheLipsTheCameraSaw)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	FaceLayerBuilder builder;
	ASSERT_TRUE(builder.configure(*model, { kW, kH, 5 }).isOk());
	const fit::Appearance appearance = flatAppearance();
	const int jaw = model->expressionIndex("jawOpen");
	ASSERT_GE(jaw, 0);
	transform::TransformResult t = frontalFace();
	t.expression(jaw) = 0.8f;
	FaceLayers layers;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers));
	const MouthInterior own = layers.mouth;
	ASSERT_EQ(own.amount, 1.0f);

	// Seen where the source mesh lies: the same interior.
	Landmarks seen = projectedLandmarks(*model, t, t.source);
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers, &seen));
	for (int i = 0; i < kMouthLipPoints; ++i) {
		EXPECT_NEAR(layers.mouth.upper[i].y(), own.upper[i].y(), 0.05f) << i;
		EXPECT_NEAR(layers.mouth.lower[i].y(), own.lower[i].y(), 0.05f) << i;
	}
	EXPECT_NEAR(layers.mouth.upperTeeth, own.upperTeeth, 0.05f);

	// The camera saw the lips parted, teeth between lips the fit closed: the lower lip 4 px lower.
	// The interior reaches down to the lower lip as the warp moves it.
	for (int i : { 65, 66, 67 })
		seen[static_cast<std::size_t>(i)].y += 4.0f;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers, &seen));
	EXPECT_NEAR(layers.mouth.lower[2].y(), own.lower[2].y() + 4.0f, 0.1f);
	EXPECT_NEAR(layers.mouth.upper[2].y(), own.upper[2].y(), 0.1f);
	const float teeth = layers.mouth.upperTeeth;
	ASSERT_GT(teeth, 3.0f);
	// And the upper lip 3 px higher: the teeth seen on the upper lip take 3 px of the drawn ones,
	// and the cavity starts below them, where it did.
	for (int i : { 61, 62, 63 })
		seen[static_cast<std::size_t>(i)].y -= 3.0f;
	ASSERT_TRUE(builder.build(fit::IdentityVector::Zero(), t, appearance, 1, 1.0f, layers, &seen));
	EXPECT_NEAR(layers.mouth.upper[2].y(), own.upper[2].y(), 0.1f);
	EXPECT_NEAR(layers.mouth.upperTeeth, teeth - 3.0f, 0.1f);
}

// Records what the stage asks of it.
class RecordingCompositor final : public Compositor
{
public:
	const char *name() const noexcept override { return "recording"; }
	Status configure(const CompositorSettings &settings) override
	{
		settings_ = settings;
		return Status::ok();
	}
	bool compose(const FaceLayers &layers, ImageView frame) noexcept override
	{
		fades.push_back(layers.fade);
		generations.push_back(layers.appearanceGeneration);
		if (refuse)
			return false; // and leaves the frame as it was
		frame.row(0, 0)[0] = 1; // mark the frame it was given
		return true;
	}
	const char *lastError() const noexcept override { return refuse ? "refused" : ""; }

	std::vector<float> fades;
	std::vector<unsigned> generations;
	bool refuse = false;

private:
	CompositorSettings settings_;
};

// Drives the stage frame by frame as the pipeline would, with the face there or not.
struct StageRig {
	explicit StageRig(const fit::FaceModel &model, CompositeStageSettings s = {})
	{
		auto c = std::make_unique<RecordingCompositor>();
		compositor = c.get();
		s.passthrough = &passthrough;
		stage = std::make_unique<CompositeStage>(model, std::move(c), s);
		PipelineSettings ps;
		ps.width = kW;
		ps.height = kH;
		ps.fps = 30.0;
		status = stage->configure(ps);
		for (auto &b : buffers)
			b.assign(static_cast<std::size_t>(kW) * kH * 3, 0);
		for (int i = 0; i < 2; ++i)
			frames[i].image = packedView(buffers[i].data(), PixelFormat::Bgr888, kW, kH);
	}

	// One pass: a frame with (face) or without a face; returns whether the delayed frame was changed.
	bool step(bool face, float confidence = 0.9f, std::int64_t elapsedNs = 0)
	{
		Frame &current = frames[n % 2];
		current.image.row(0, 0)[0] = 0;
		FrameContext ctx;
		ctx.frame = &current;
		ctx.delayed = n > 0 ? &frames[(n + 1) % 2] : nullptr;
		if (ctx.delayed)
			ctx.delayed->image.row(0, 0)[0] = 0;
		ctx.face.found = face;
		ctx.face.confidence = face ? confidence : 0.0f;
		ctx.identity = learnt ? &identity : nullptr;
		ctx.appearance = learnt ? &appearance : nullptr;
		ctx.elapsedNs = elapsedNs;
		if (lastFace && fitted)
			ctx.transform = frontalFace(); // v* of the previous frame, which had a face
		lastFace = face;
		stage->process(ctx);
		++n;
		const bool marked = ctx.delayed && ctx.delayed->image.row(0, 0)[0] == 1;
		EXPECT_EQ(marked, ctx.effectApplied);
		EXPECT_EQ(ctx.effectApplied, ctx.outputReason == OutputReason::Composited);
		reason = ctx.outputReason;
		return ctx.effectApplied;
	}

	Status status;
	std::unique_ptr<CompositeStage> stage;
	RecordingCompositor *compositor = nullptr;
	std::atomic<bool> passthrough { false };
	fit::IdentityVector identity = fit::IdentityVector::Zero();
	fit::Appearance appearance = flatAppearance();
	std::vector<std::uint8_t> buffers[2];
	Frame frames[2];
	int n = 0;
	bool lastFace = false;
	bool learnt = true; // the person's identity and appearance are known
	bool fitted = true; // the fit accepts the face (the transform has a v*)
	OutputReason reason = OutputReason::Off; // of the frame that went out in the last step
};

TEST(CompositeStage, EveryOriginalFrameSaysWhy)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	CompositeStageSettings s;
	s.skipAfterMs = 18.0;
	StageRig rig(*model, s);
	ASSERT_TRUE(rig.status.isOk());
	rig.step(false);
	rig.step(false);
	EXPECT_EQ(rig.reason, OutputReason::NoFace);
	rig.learnt = false;
	rig.step(true);
	rig.step(true);
	EXPECT_EQ(rig.reason, OutputReason::Calibrating);
	rig.learnt = true;
	rig.fitted = false;
	rig.step(true);
	EXPECT_EQ(rig.reason, OutputReason::NoFit);
	rig.fitted = true;
	for (int i = 0; i < 12; ++i)
		rig.step(true);
	EXPECT_EQ(rig.reason, OutputReason::Composited);
	rig.step(true, 0.9f, 19'000'000);
	EXPECT_EQ(rig.reason, OutputReason::Late);
	rig.passthrough = true;
	for (int i = 0; i < 12; ++i)
		rig.step(true);
	EXPECT_EQ(rig.reason, OutputReason::Passthrough);
	rig.passthrough = false;
	for (int i = 0; i < 12; ++i)
		rig.step(true);
	for (int i = 0; i < 12; ++i)
		rig.step(true, 0.2f);
	EXPECT_EQ(rig.reason, OutputReason::Doubted);
	for (int i = 0; i < 12; ++i)
		rig.step(true);
	rig.compositor->refuse = true;
	rig.step(true);
	EXPECT_EQ(rig.reason, OutputReason::Failed);
	EXPECT_STREQ(outputReasonName(OutputReason::Calibrating), "calibrating");
	EXPECT_STREQ(outputReasonName(OutputReason::NoFace), "no_face");
}

TEST(CompositeStage, FadesInWhenAFaceAppearsCutsWhenItVanishesAndFadesInAgain)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	StageRig rig(*model);
	ASSERT_TRUE(rig.status.isOk()) << rig.status.message();
	EXPECT_FALSE(rig.step(true)) << "first frame: nothing delayed yet";
	for (int i = 0; i < 20; ++i)
		EXPECT_TRUE(rig.step(true));
	// 300 ms at 30 fps: nine steps of 1/9 from 0 to 1, then steady at 1.
	ASSERT_EQ(rig.compositor->fades.size(), 20u);
	for (int i = 0; i < 20; ++i)
		EXPECT_NEAR(rig.compositor->fades[i], std::min(1.0f, (i + 1) / 9.0f), 1e-5f) << "frame " << i;
	// The face vanishes: its last frame still goes out composited, then the originals.
	EXPECT_TRUE(rig.step(false));
	for (int i = 0; i < 10; ++i)
		EXPECT_FALSE(rig.step(false)) << "no face, no change";
	// It comes back: fade in from zero again, not a pop.
	rig.compositor->fades.clear();
	EXPECT_FALSE(rig.step(true)) << "the frame before had no face";
	for (int i = 0; i < 3; ++i)
		EXPECT_TRUE(rig.step(true));
	ASSERT_EQ(rig.compositor->fades.size(), 3u);
	EXPECT_NEAR(rig.compositor->fades[0], 1.0f / 9.0f, 1e-5f);
	EXPECT_NEAR(rig.compositor->fades[2], 3.0f / 9.0f, 1e-5f);
}

TEST(CompositeStage, PassthroughAndLowConfidenceFadeOutAndBackIn)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	StageRig rig(*model);
	ASSERT_TRUE(rig.status.isOk());
	for (int i = 0; i < 12; ++i)
		rig.step(true);
	EXPECT_FLOAT_EQ(rig.stage->fade(), 1.0f);
	rig.passthrough = true;
	int composited = 0;
	for (int i = 0; i < 12; ++i)
		composited += rig.step(true);
	EXPECT_EQ(composited, 8) << "fading out over 9 frames: 8/9 .. 1/9, then the original";
	EXPECT_FLOAT_EQ(rig.stage->fade(), 0.0f);
	rig.passthrough = false;
	for (int i = 0; i < 12; ++i)
		rig.step(true);
	EXPECT_FLOAT_EQ(rig.stage->fade(), 1.0f);
	// A face the tracker doubts fades out too (the delayed frame's confidence counts).
	rig.step(true, 0.2f);
	rig.step(true, 0.2f);
	EXPECT_NEAR(rig.stage->fade(), 8.0f / 9.0f, 1e-5f);
}

TEST(CompositeStage, ALateFrameGoesOutUnchangedAndARefusalIsCounted)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	CompositeStageSettings s;
	s.skipAfterMs = 18.0;
	StageRig rig(*model, s);
	ASSERT_TRUE(rig.status.isOk());
	for (int i = 0; i < 5; ++i)
		EXPECT_EQ(rig.step(true), i > 0);
	EXPECT_FALSE(rig.step(true, 0.9f, 19'000'000)) << "19 ms spent before compositing";
	EXPECT_TRUE(rig.step(true, 0.9f, 17'000'000));
	rig.compositor->refuse = true;
	EXPECT_FALSE(rig.step(true));
	StageCounter c[4];
	ASSERT_EQ(rig.stage->counters(c, 4), 4);
	std::map<std::string, std::int64_t> counts;
	for (const StageCounter &k : c)
		counts[k.name] = k.value;
	EXPECT_EQ(counts["late"], 1);
	EXPECT_EQ(counts["failed"], 1);
	EXPECT_EQ(counts["composited"], 5);
	EXPECT_EQ(counts["original"], 2) << "late and refused; the first frame has no delayed one and is not counted";
}

TEST(CompositeStage, ANewAppearanceIsANewGeneration)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	StageRig rig(*model);
	ASSERT_TRUE(rig.status.isOk());
	rig.step(true);
	rig.step(true);
	fit::Appearance other = flatAppearance();
	FrameContext ctx;
	ctx.frame = &rig.frames[0];
	ctx.delayed = &rig.frames[1];
	ctx.face.found = true;
	ctx.face.confidence = 0.9f;
	ctx.identity = &rig.identity;
	ctx.appearance = &other;
	ctx.transform = frontalFace();
	rig.stage->process(ctx);
	ASSERT_EQ(rig.compositor->generations.size(), 2u);
	EXPECT_NE(rig.compositor->generations[0], rig.compositor->generations[1]);
}

TEST(CompositeStage, RefusesBadSettings)
{
	const auto model = loadModel();
	REQUIRE_MODEL(model);
	CompositeStageSettings s;
	s.minConfidence = 2.0f;
	StageRig rig(*model, s);
	EXPECT_FALSE(rig.status.isOk());
	EXPECT_NE(rig.status.message().find("confidence"), std::string::npos) << rig.status.message();
	CompositeStageSettings levels;
	levels.levels = 0;
	StageRig rig2(*model, levels);
	EXPECT_FALSE(rig2.status.isOk());
}

} // namespace
} // namespace moodcam::composite
