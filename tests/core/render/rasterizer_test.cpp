// The rasterizer against geometry with known answers: a sphere's projected disc, depth and normals,
// watertight shared edges, perspective-correct UV on a tilted quad, culling, the depth test, no
// allocation per frame; and the SH shading basis against direct integration on the sphere.
#include "core/render/rasterizer.hpp"
#include "core/render/spherical_harmonics.hpp"

#include "tests/support/alloc_counter.hpp"
#include "tests/support/test_meshes.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace moodcam::render {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

using test::makeEllipsoid;
using test::TestMesh;

Camera vgaCamera()
{
	Camera c;
	c.focalPx = 600.0f;
	c.cx = 320.0f;
	c.cy = 240.0f;
	c.width = 640;
	c.height = 480;
	return c;
}

// Screen coordinates equal camera x, y at z = 1: vertices land exactly where the test puts them.
Camera pixelCamera(int width, int height)
{
	Camera c;
	c.focalPx = 1.0f;
	c.width = width;
	c.height = height;
	return c;
}

struct Rig {
	Rasterizer rasterizer;
	GBuffer gbuffer;
	explicit Rig(int w, int h, const RasterizerSettings &settings = {})
	{
		EXPECT_TRUE(rasterizer.configure(w, h, settings).isOk());
		gbuffer.resize(w, h);
	}
};

int coveredCount(const GBuffer &g)
{
	return static_cast<int>(std::count_if(g.triangleId.begin(), g.triangleId.end(), [](int t) { return t >= 0; }));
}

Eigen::Vector3f pixelRay(const Camera &c, int x, int y) { return { (x - c.cx) / c.focalPx, (y - c.cy) / c.focalPx, 1.0f }; }

class SphereTest : public ::testing::Test
{
protected:
	const Eigen::Vector3f centre_ { 0.0f, 0.0f, 50.0f };
	const float radius_ = 10.0f;
	const TestMesh sphere_ = makeEllipsoid(centre_, Eigen::Vector3f::Constant(radius_), 64, 32);
	const Camera camera_ = vgaCamera();
};

TEST_F(SphereTest, MeshIsTheSizeOfAFaceModel)
{
	EXPECT_EQ(sphere_.triangles.size(), 64u * 2u * 31u);
	EXPECT_TRUE(checkMesh(sphere_.view()).isOk());
}

// A sphere of radius R at distance Z on the optical axis projects to a disc of radius
// f·R/√(Z² − R²) centred on the principal point.
TEST_F(SphereTest, CoverageIsTheProjectedDisc)
{
	Rig rig(640, 480);
	rig.rasterizer.rasterize(sphere_.view(), camera_, rig.gbuffer);
	const double z = centre_.z();
	const double r = camera_.focalPx * radius_ / std::sqrt(z * z - radius_ * radius_);
	const double expected = std::numbers::pi * r * r;
	const int covered = coveredCount(rig.gbuffer);
	EXPECT_NEAR(covered / expected, 1.0, 0.02) << covered << " pixels, disc of " << expected;

	// Pixel centres are integer coordinates: the disc is centred on (cx, cy) itself, not on
	// (cx + ½, cy + ½).
	double sx = 0.0, sy = 0.0;
	for (int y = 0; y < 480; ++y)
		for (int x = 0; x < 640; ++x)
			if (rig.gbuffer.covered(x, y)) {
				sx += x;
				sy += y;
			}
	EXPECT_NEAR(sx / covered, camera_.cx, 0.05);
	EXPECT_NEAR(sy / covered, camera_.cy, 0.05);
}

// Depth everywhere is the nearer ray-sphere intersection, to within the tessellation's sagitta
// R·(1 − cos(π/32)) along the normal, which a ray at incidence angle i sees stretched by 1/cos i;
// at the centre pixel the front vertex sits exactly at Z − R.
TEST_F(SphereTest, DepthIsTheRaySphereIntersection)
{
	Rig rig(640, 480);
	rig.rasterizer.rasterize(sphere_.view(), camera_, rig.gbuffer);
	EXPECT_NEAR(rig.gbuffer.depth[rig.gbuffer.index(320, 240)], centre_.z() - radius_, 1e-3f);

	const float sagitta = radius_ * (1.0f - std::cos(kPi / 32.0f));
	float worst = 0.0f;
	int checked = 0, holes = 0, spills = 0;
	for (int y = 0; y < 480; ++y)
		for (int x = 0; x < 640; ++x) {
			const Eigen::Vector3f d = pixelRay(camera_, x, y);
			// |t·d − C|² = R²: t = (b − √disc)/a with a = d·d, b = d·C and
			// disc = b² − a(C·C − R²) = a(R² − ρ²), ρ the ray's distance from C; q = 1 − ρ²/R².
			const float a = d.squaredNorm(), b = d.dot(centre_);
			const float disc = b * b - a * (centre_.squaredNorm() - radius_ * radius_);
			const float q = disc / (a * radius_ * radius_);
			if (!rig.gbuffer.covered(x, y)) {
				holes += q > 0.02f; // the polygonal outline is inside the sphere by q < 0.01
				continue;
			}
			spills += q < -0.01f;
			if (q < 0.1f) // near the outline depth is too steep to compare
				continue;
			const float depth = (b - std::sqrt(disc)) / a; // d.z = 1, so t is the depth
			const float cosIncidence = std::sqrt(q);
			worst = std::max(worst, std::abs(rig.gbuffer.depth[rig.gbuffer.index(x, y)] - depth) * cosIncidence);
			++checked;
		}
	EXPECT_EQ(holes, 0) << "uncovered pixels inside the sphere";
	EXPECT_EQ(spills, 0) << "covered pixels outside the sphere";
	EXPECT_GT(checked, 30000);
	EXPECT_LT(worst, sagitta);
	const float inf = std::numeric_limits<float>::infinity();
	EXPECT_EQ(rig.gbuffer.depth[rig.gbuffer.index(0, 0)], inf);
	EXPECT_EQ(rig.gbuffer.triangleId[rig.gbuffer.index(0, 0)], -1);
}

TEST_F(SphereTest, VertexNormalsAreOutwardAndRadial)
{
	float worstCos = 1.0f;
	for (std::size_t v = 0; v < sphere_.positions.size(); ++v) {
		EXPECT_NEAR(sphere_.normals[v].norm(), 1.0f, 1e-5f);
		worstCos = std::min(worstCos, sphere_.normals[v].dot((sphere_.positions[v] - centre_).normalized()));
	}
	EXPECT_GT(worstCos, std::cos(1.0f * kPi / 180.0f));
}

// The G-buffer normal of every pixel is the sphere's radial direction at the 3D point its depth
// gives back, and faces the camera away from the outline (where smooth normals are tangent to the
// view ray and may tip either way).
TEST_F(SphereTest, PixelNormalsAreRadialAndFaceTheCamera)
{
	Rig rig(640, 480);
	rig.rasterizer.rasterize(sphere_.view(), camera_, rig.gbuffer);
	float worstCos = 1.0f;
	for (int y = 0; y < 480; ++y)
		for (int x = 0; x < 640; ++x) {
			if (!rig.gbuffer.covered(x, y))
				continue;
			const std::size_t i = rig.gbuffer.index(x, y);
			const Eigen::Vector3f p = rig.gbuffer.depth[i] * pixelRay(camera_, x, y);
			const Eigen::Vector3f &n = rig.gbuffer.normal[i];
			ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
			const Eigen::Vector3f radial = (p - centre_).normalized();
			if (radial.dot(-p.normalized()) > 0.2f) {
				EXPECT_LT(n.dot(p), 0.0f) << "normal facing away at " << x << "," << y;
			}
			worstCos = std::min(worstCos, n.dot(radial));
		}
	EXPECT_GT(worstCos, std::cos(3.0f * kPi / 180.0f));
}

// With back faces culled the picture is the same (they are hidden anyway), and every visible
// triangle faces the camera.
TEST_F(SphereTest, CullingBackFacesKeepsTheSamePicture)
{
	Rig all(640, 480);
	RasterizerSettings culling;
	culling.cullBackFaces = true;
	Rig front(640, 480, culling);
	all.rasterizer.rasterize(sphere_.view(), camera_, all.gbuffer);
	front.rasterizer.rasterize(sphere_.view(), camera_, front.gbuffer);
	EXPECT_EQ(all.gbuffer.triangleId, front.gbuffer.triangleId);
	for (int t : front.gbuffer.triangleId) {
		if (t < 0)
			continue;
		const Triangle &tri = sphere_.triangles[t];
		const Eigen::Vector3f &p0 = sphere_.positions[tri[0]];
		EXPECT_LT((sphere_.positions[tri[1]] - p0).cross(sphere_.positions[tri[2]] - p0).dot(p0), 0.0f);
	}
}

TEST_F(SphereTest, RasterizeAllocatesNothing)
{
	Rig rig(640, 480);
	rig.rasterizer.rasterize(sphere_.view(), camera_, rig.gbuffer);
	const long before = test::allocationCount();
	for (int i = 0; i < 20; ++i)
		rig.rasterizer.rasterize(sphere_.view(), camera_, rig.gbuffer);
	EXPECT_EQ(test::allocationCount() - before, 0);
}

// Per-pixel coverage summed over triangles drawn one at a time.
std::vector<int> coverageCounts(const TestMesh &mesh, const Camera &camera, int w, int h)
{
	Rig rig(w, h);
	std::vector<int> counts(static_cast<std::size_t>(w) * h, 0);
	for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
		const Triangle one[1] = { mesh.triangles[t] };
		MeshView view;
		view.positions = mesh.positions;
		view.triangles = one;
		rig.rasterizer.rasterize(view, camera, rig.gbuffer);
		for (std::size_t i = 0; i < counts.size(); ++i)
			counts[i] += rig.gbuffer.covered(i) ? 1 : 0;
	}
	return counts;
}

// Square [100, 164) × [50, 114) as two triangles: corners on pixel centres and a diagonal through
// 64 more. Top-left rule: the top and left edges are in, the right and bottom edges out, the
// diagonal's pixels go to exactly one triangle: 64² pixels, each covered once.
TEST(Rasterizer, TwoTriangleSquareCoversEveryPixelOnce)
{
	for (bool flipDiagonal : { false, true }) {
		TestMesh quad;
		quad.positions = { { 100, 50, 1 }, { 164, 50, 1 }, { 164, 114, 1 }, { 100, 114, 1 } };
		if (flipDiagonal)
			quad.triangles = { { 0, 1, 3 }, { 1, 2, 3 } };
		else
			quad.triangles = { { 0, 1, 2 }, { 0, 2, 3 } };
		const std::vector<int> counts = coverageCounts(quad, pixelCamera(256, 160), 256, 160);
		int total = 0;
		for (int y = 0; y < 160; ++y)
			for (int x = 0; x < 256; ++x) {
				const int c = counts[static_cast<std::size_t>(y) * 256 + x];
				const bool inside = x >= 100 && x < 164 && y >= 50 && y < 114;
				ASSERT_EQ(c, inside ? 1 : 0) << "pixel " << x << "," << y << (flipDiagonal ? " (other diagonal)" : "");
				total += c;
			}
		EXPECT_EQ(total, 64 * 64);
	}
}

// A fan of triangles around a vertex on a pixel centre, outer vertices on integer pixels so many
// shared edges run through pixel centres, both windings mixed: no pixel is covered twice, and
// every pixel clearly inside the fan is covered.
TEST(Rasterizer, TriangleFanIsWatertight)
{
	std::mt19937 rng(7);
	std::uniform_int_distribution<int> radius(40, 110);
	const int n = 23;
	TestMesh fan;
	fan.positions.push_back({ 160, 120, 1 });
	for (int k = 0; k < n; ++k) {
		const float angle = 2.0f * kPi * k / n;
		const int r = radius(rng);
		fan.positions.push_back({ std::round(160 + r * std::cos(angle)), std::round(120 + r * std::sin(angle)), 1 });
	}
	for (int k = 0; k < n; ++k) {
		const int a = 1 + k, b = 1 + (k + 1) % n;
		fan.triangles.push_back(k % 2 ? Triangle { 0, a, b } : Triangle { 0, b, a });
	}
	const std::vector<int> counts = coverageCounts(fan, pixelCamera(320, 240), 320, 240);
	EXPECT_EQ(counts[120 * 320 + 160], 1) << "the shared centre vertex";
	// Inside the fan's outline by more than a hundredth of a pixel (shared inner edges included).
	const auto clearlyInside = [&](double px, double py) {
		const auto cross = [](const Eigen::Vector3f &a, const Eigen::Vector3f &b, double x, double y) {
			return (double(b.x()) - a.x()) * (y - a.y()) - (double(b.y()) - a.y()) * (x - a.x());
		};
		const Eigen::Vector3f &c = fan.positions[0];
		for (int k = 0; k < n; ++k) {
			const Eigen::Vector3f &a = fan.positions[1 + k], &b = fan.positions[1 + (k + 1) % n];
			const double sign = cross(c, a, b.x(), b.y()) > 0.0 ? 1.0 : -1.0;
			if (sign * cross(c, a, px, py) >= 0.0 && sign * cross(b, c, px, py) >= 0.0 &&
			    sign * cross(a, b, px, py) > 0.01 * (b - a).norm())
				return true;
		}
		return false;
	};
	int inside = 0, doubles = 0, holes = 0;
	for (int y = 0; y < 240; ++y)
		for (int x = 0; x < 320; ++x) {
			const int c = counts[static_cast<std::size_t>(y) * 320 + x];
			doubles += c > 1;
			if (clearlyInside(x, y)) {
				holes += c == 0;
				++inside;
			}
		}
	EXPECT_EQ(doubles, 0) << "pixels covered twice";
	EXPECT_EQ(holes, 0) << "pixels inside the fan left uncovered";
	EXPECT_GT(inside, 4000);
}

// A parallelogram from z = 2 to z = 6 with UV affine in 3D: the analytic UV and depth of each
// pixel come from intersecting its ray with the plane. Screen-space (affine) interpolation would
// miss by more than 0.05 here; perspective-correct interpolation by nothing.
TEST(Rasterizer, UvIsPerspectiveCorrectOnATiltedQuad)
{
	const Camera camera = vgaCamera();
	TestMesh quad;
	const Eigen::Vector3f p00(-1, -1, 2), e1(2, 0, 0), e2(0, 2, 4);
	quad.positions = { p00, p00 + e1, p00 + e1 + e2, p00 + e2 };
	quad.uvs = { { 0, 0 }, { 1, 0 }, { 1, 1 }, { 0, 1 } };
	quad.triangles = { { 0, 1, 2 }, { 0, 2, 3 } };
	quad.triangleUvs = quad.triangles;
	Rig rig(640, 480);
	rig.rasterizer.rasterize(quad.view(), camera, rig.gbuffer);

	Eigen::Matrix3f system;
	float worstUv = 0.0f, worstDepth = 0.0f, affineMiss = 0.0f;
	int covered = 0;
	for (int y = 0; y < 480; ++y)
		for (int x = 0; x < 640; ++x) {
			if (!rig.gbuffer.covered(x, y))
				continue;
			++covered;
			// p00 + s·e1 + t·e2 = λ·d  ⇔  [e1 e2 −d] (s, t, λ)ᵀ = −p00.
			const Eigen::Vector3f d = pixelRay(camera, x, y);
			system << e1, e2, -d;
			const Eigen::Vector3f stl = system.partialPivLu().solve(-p00);
			const std::size_t i = rig.gbuffer.index(x, y);
			worstUv = std::max(worstUv, (rig.gbuffer.uv[i] - stl.head<2>()).cwiseAbs().maxCoeff());
			worstDepth = std::max(worstDepth, std::abs(rig.gbuffer.depth[i] - stl[2]) / stl[2]);
			// What affine interpolation would give: t from the screen position alone.
			const float yTop = camera.focalPx * -1.0f / 2.0f + camera.cy, yBottom = camera.focalPx * 1.0f / 6.0f + camera.cy;
			affineMiss = std::max(affineMiss, std::abs((y - yTop) / (yBottom - yTop) - stl[1]));
		}
	EXPECT_GT(covered, 10000);
	EXPECT_LT(worstUv, 2e-4f);
	EXPECT_LT(worstDepth, 1e-4f);
	EXPECT_GT(affineMiss, 0.05f) << "the quad is not tilted enough to tell the two apart";
}

TEST(Rasterizer, NearestSurfaceWinsInEitherOrder)
{
	for (bool nearFirst : { false, true }) {
		TestMesh m;
		// Two overlapping squares on the screen, at z = 2 and z = 4 (screen size kept equal).
		m.positions = { { -1, -1, 2 }, { 1, -1, 2 }, { 1, 1, 2 }, { -1, 1, 2 },
				{ -2, -2, 4 }, { 2, -2, 4 }, { 2, 2, 4 }, { -2, 2, 4 } };
		const std::vector<Triangle> nearTris = { { 0, 1, 2 }, { 0, 2, 3 } }, farTris = { { 4, 5, 6 }, { 4, 6, 7 } };
		m.triangles = nearFirst ? nearTris : farTris;
		m.triangles.insert(m.triangles.end(), (nearFirst ? farTris : nearTris).begin(), (nearFirst ? farTris : nearTris).end());
		Rig rig(640, 480);
		rig.rasterizer.rasterize(m.view(), vgaCamera(), rig.gbuffer);
		const std::size_t i = rig.gbuffer.index(320, 240);
		EXPECT_NEAR(rig.gbuffer.depth[i], 2.0f, 1e-5f);
		EXPECT_EQ(rig.gbuffer.triangleId[i] < 2, nearFirst) << "the near square's triangle must win";
	}
}

TEST(Rasterizer, FlatNormalWithoutVertexNormalsAndBarycentricsSumToOne)
{
	TestMesh m;
	m.positions = { { -1, -1, 4 }, { 1, -1, 4 }, { 0, 1, 3 } };
	m.triangles = { { 0, 2, 1 } };
	Rig rig(640, 480);
	rig.rasterizer.rasterize(m.view(), vgaCamera(), rig.gbuffer);
	const Eigen::Vector3f face = (m.positions[2] - m.positions[0]).cross(m.positions[1] - m.positions[0]).normalized();
	int covered = 0;
	for (std::size_t i = 0; i < rig.gbuffer.triangleId.size(); ++i) {
		if (!rig.gbuffer.covered(i))
			continue;
		++covered;
		EXPECT_NEAR(rig.gbuffer.barycentric[i].sum(), 1.0f, 1e-5f);
		EXPECT_GE(rig.gbuffer.barycentric[i].minCoeff(), -1e-5f);
		EXPECT_NEAR(rig.gbuffer.normal[i].dot(face), 1.0f, 1e-5f);
		// Barycentrics are in the triangle's own vertex order: they rebuild the 3D point.
		const Eigen::Vector3f p = rig.gbuffer.barycentric[i][0] * m.positions[0] + rig.gbuffer.barycentric[i][1] * m.positions[2] +
					  rig.gbuffer.barycentric[i][2] * m.positions[1];
		EXPECT_NEAR(p.z(), rig.gbuffer.depth[i], 1e-4f);
	}
	EXPECT_GT(covered, 1000);
}

TEST(Rasterizer, CullsOnlyTrianglesFacingAway)
{
	TestMesh m;
	// (p1 − p0) × (p2 − p0) = (0, 0, −1): the outward side faces the camera.
	m.positions = { { 0, 0, 5 }, { 0, 1, 5 }, { 1, 0, 5 } };
	RasterizerSettings culling;
	culling.cullBackFaces = true;
	for (bool reversed : { false, true }) {
		m.triangles = { reversed ? Triangle { 0, 2, 1 } : Triangle { 0, 1, 2 } };
		Rig drawAll(640, 480), drawFront(640, 480, culling);
		drawAll.rasterizer.rasterize(m.view(), vgaCamera(), drawAll.gbuffer);
		drawFront.rasterizer.rasterize(m.view(), vgaCamera(), drawFront.gbuffer);
		EXPECT_GT(coveredCount(drawAll.gbuffer), 5000);
		EXPECT_EQ(coveredCount(drawFront.gbuffer), reversed ? 0 : coveredCount(drawAll.gbuffer));
	}
}

TEST(Rasterizer, SkipsTrianglesAtOrBehindTheNearPlane)
{
	TestMesh m;
	m.positions = { { -1, -1, 4 }, { 1, -1, 4 }, { 0, 1, 4 }, { -1, -1, 0 }, { 1, -1, 4 }, { 0, 1, -3 } };
	m.triangles = { { 3, 4, 5 }, { 0, 1, 2 } };
	Rig rig(640, 480);
	rig.rasterizer.rasterize(m.view(), vgaCamera(), rig.gbuffer);
	for (int t : rig.gbuffer.triangleId)
		ASSERT_NE(t, 0);
	EXPECT_GT(coveredCount(rig.gbuffer), 1000);
}

// A triangle far larger than the image, and one reaching almost to the camera plane: clipped to
// the image, every pixel drawn once, nothing out of bounds.
TEST(Rasterizer, HugeTrianglesAreClippedToTheImage)
{
	TestMesh m;
	m.positions = { { -100, -100, 1 }, { 300, -100, 1 }, { -100, 300, 1 }, { -1, -1, 0.002f }, { 1, -1, 4 }, { 0, 1, 4 } };
	m.triangles = { { 0, 1, 2 } };
	Rig rig(640, 480);
	rig.rasterizer.rasterize(m.view(), vgaCamera(), rig.gbuffer);
	EXPECT_EQ(coveredCount(rig.gbuffer), 640 * 480);
	m.triangles = { { 3, 4, 5 } };
	rig.rasterizer.rasterize(m.view(), vgaCamera(), rig.gbuffer);
	EXPECT_GT(coveredCount(rig.gbuffer), 1000);
}

TEST(Rasterizer, RefusesBadSizesAndMeshes)
{
	Rasterizer r;
	const Status s = r.configure(0, 480);
	ASSERT_FALSE(s.isOk());
	EXPECT_NE(s.message().find("0x480"), std::string::npos) << s.message();
	RasterizerSettings bad;
	bad.nearZ = 0.0f;
	EXPECT_FALSE(r.configure(640, 480, bad).isOk());

	TestMesh m;
	m.positions = { { 0, 0, 1 }, { 1, 0, 1 }, { 0, 1, 1 } };
	m.triangles = { { 0, 1, 2 }, { 0, 1, 3 } };
	const Status mesh = checkMesh(m.view());
	ASSERT_FALSE(mesh.isOk());
	EXPECT_NE(mesh.message().find("triangle 1"), std::string::npos) << mesh.message();
	// rasterize() itself skips the bad triangle and draws the good one.
	Rig rig(640, 480);
	rig.rasterizer.rasterize(m.view(), pixelCamera(640, 480), rig.gbuffer);
	for (int t : rig.gbuffer.triangleId)
		ASSERT_NE(t, 1);
}

TEST(Rasterizer, IsolatedVerticesGetAUnitNormal)
{
	const std::vector<Eigen::Vector3f> positions = { { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 }, { 5, 5, 5 } };
	const std::vector<Triangle> triangles = { { 0, 1, 2 } };
	std::vector<Eigen::Vector3f> normals(4);
	computeVertexNormals(positions, triangles, normals);
	for (int v = 0; v < 3; ++v)
		EXPECT_TRUE(normals[v].isApprox(Eigen::Vector3f(0, 0, 1))) << "counter-clockwise seen from +z points to +z";
	EXPECT_TRUE(normals[3].isApprox(Eigen::Vector3f(0, 0, 1)));
}

// ---- Spherical harmonics ----

Eigen::Vector3f directionAt(float theta, float phi)
{
	return { std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta) };
}

// ∫_S² Y_i Y_j dω = δ_ij, by Monte Carlo over 200 000 uniform directions (error ~ 1/√N).
TEST(SphericalHarmonics, BasisIsOrthonormal)
{
	std::mt19937 rng(3);
	std::normal_distribution<float> gauss;
	Eigen::Matrix<double, 9, 9> gram = Eigen::Matrix<double, 9, 9>::Zero();
	const int n = 200000;
	for (int s = 0; s < n; ++s) {
		const Eigen::Vector3f d = Eigen::Vector3f(gauss(rng), gauss(rng), gauss(rng)).normalized();
		const Eigen::Matrix<double, 9, 1> y = shBasis(d).cast<double>();
		gram += y * y.transpose();
	}
	gram *= 4.0 * std::numbers::pi / n;
	EXPECT_LT((gram - Eigen::Matrix<double, 9, 9>::Identity()).cwiseAbs().maxCoeff(), 0.02) << gram;
}

// For lighting with no energy above l = 2, shade() is exact: it must match (1/π) ∫ L(ω) max(n·ω, 0)
// dω evaluated by quadrature on a fine latitude-longitude grid, with L(ω) = Σ L_k Y_k(ω).
TEST(SphericalHarmonics, ShadeMatchesDirectIntegration)
{
	ShLighting lighting;
	lighting.col(0) << 3.0f, 0.4f, -0.9f, 0.7f, 0.2f, -0.3f, 0.25f, 0.1f, -0.15f;
	lighting.col(1) << 2.5f, -0.2f, -0.6f, 0.3f, 0.0f, 0.2f, -0.1f, 0.3f, 0.05f;
	lighting.col(2) << 2.0f, 0.1f, 0.5f, -0.4f, -0.2f, 0.0f, 0.3f, -0.1f, 0.2f;
	const int nTheta = 360, nPhi = 720;
	const float dTheta = kPi / nTheta, dPhi = 2.0f * kPi / nPhi;
	std::vector<Eigen::Vector3f> dirs;
	std::vector<Eigen::Vector3f> radianceTimesArea;
	for (int i = 0; i < nTheta; ++i)
		for (int j = 0; j < nPhi; ++j) {
			const float theta = (i + 0.5f) * dTheta, phi = (j + 0.5f) * dPhi;
			const Eigen::Vector3f d = directionAt(theta, phi);
			dirs.push_back(d);
			radianceTimesArea.push_back(lighting.transpose() * shBasis(d) * (std::sin(theta) * dTheta * dPhi));
		}
	const Eigen::Vector3f normals[] = { { 0, 0, -1 },
					    { 0, 0, 1 },
					    Eigen::Vector3f(1, -2, -1).normalized(),
					    Eigen::Vector3f(-0.3f, 0.5f, 0.8f).normalized(),
					    { 1, 0, 0 } };
	for (const Eigen::Vector3f &n : normals) {
		Eigen::Vector3d direct = Eigen::Vector3d::Zero();
		for (std::size_t k = 0; k < dirs.size(); ++k)
			direct += (radianceTimesArea[k] * std::max(n.dot(dirs[k]), 0.0f)).cast<double>();
		direct /= std::numbers::pi;
		const Eigen::Vector3f s = shade(lighting, n);
		EXPECT_LT((s.cast<double>() - direct).cwiseAbs().maxCoeff(), 2e-3)
			<< "normal " << n.transpose() << ": shade " << s.transpose() << ", direct " << direct.transpose();
	}
}

TEST(SphericalHarmonics, UniformUnitLightShadesOne)
{
	ShLighting lighting = ShLighting::Zero();
	lighting.row(0).setConstant(std::sqrt(4.0f * kPi));
	for (const Eigen::Vector3f &n : { Eigen::Vector3f(0, 0, -1), Eigen::Vector3f(0.6f, 0.0f, 0.8f) })
		EXPECT_TRUE(shade(lighting, n).isApprox(Eigen::Vector3f::Ones(), 1e-6f));
}

} // namespace
} // namespace moodcam::render
