// Geometry of one ellipsoid: support function, AABB, mass properties, curvature.
#include "TestUtil.hpp"

#include <gtest/gtest.h>

using namespace kt;

namespace {

Vec3d surfacePoint(const Ell& e, double th, double ph)
{
	const Vec3d q(e.s[0] * std::sin(th) * std::cos(ph), e.s[1] * std::sin(th) * std::sin(ph), e.s[2] * std::cos(th));
	return e.c_W + e.R_WB * q;
}

} // namespace

TEST(Ellipsoid, SupportFunctionIsMaxOverSurface)
{
	Rng rng(11);
	for (int k = 0; k < 50; ++k) {
		Ell         e { Vec3d(uniform(rng, -5, 5), 1, 2), randomRotation(rng), randomShape(rng, 1.0, 20) };
		const Vec3d n  = randomUnit(rng);
		double      mx = -1e300;
		for (int i = 0; i <= 400; ++i)
			for (int j = 0; j < 800; ++j) mx = std::max(mx, n.dot(surfacePoint(e, M_PI * i / 400, 2 * M_PI * j / 800) - e.c_W));
		const double h = supportFunction(e, n);
		EXPECT_GE(h, mx - 1e-12);
		EXPECT_LE(h - mx, 1e-3 * e.s.maxCoeff());
		// support point on the surface, with outward normal n
		const Vec3d p = supportPoint(e, n);
		EXPECT_NEAR(implicitValue(e, p), 1.0, 1e-12);
		EXPECT_LT(angleBetween(surfaceNormal(e, p), n), 1e-10);
		EXPECT_NEAR(n.dot(p - e.c_W), h, 1e-13);
	}
}

TEST(Ellipsoid, HessianMatchesFiniteDifferences)
{
	Rng rng(12);
	for (int k = 0; k < 20; ++k) {
		Ell           e { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 1.0, 10) };
		const Vec3d   n = randomUnit(rng);
		const Mat3d   H = supportHessian(e, n);
		const double  eps = 1e-6;
		for (int j = 0; j < 3; ++j) {
			Vec3d dn = Vec3d::Zero();
			dn[j]    = eps;
			const Vec3d fd = (supportGradient(e, Vec3d(n + dn)) - supportGradient(e, Vec3d(n - dn))) / (2 * eps);
			EXPECT_LT((fd - H.col(j)).norm(), 1e-6) << j;
		}
		EXPECT_LT((H * n).norm(), 1e-12); // 1-homogeneous: H n = 0
	}
}

TEST(Ellipsoid, AabbContainsSurfaceAndTouchesEachFace)
{
	Rng rng(13);
	for (int k = 0; k < 30; ++k) {
		Ell         e { Vec3d(uniform(rng, -1, 1), uniform(rng, -1, 1), 3), randomRotation(rng), randomShape(rng, 2.0, 20) };
		const Vec3d he = aabbHalfExtents(e);
		Vec3d       mx = Vec3d::Constant(-1e300);
		for (int i = 0; i <= 300; ++i)
			for (int j = 0; j < 600; ++j) {
				const Vec3d q = (surfacePoint(e, M_PI * i / 300, 2 * M_PI * j / 600) - e.c_W).cwiseAbs();
				mx            = mx.cwiseMax(q);
			}
		for (int a = 0; a < 3; ++a) {
			EXPECT_GE(he[a], mx[a] - 1e-12);
			EXPECT_LE(he[a] - mx[a], 2e-3 * e.s.maxCoeff()); // touches (sampling resolution)
			// exact touching: the support point along ±e_a lies on the face
			Vec3d ea = Vec3d::Zero();
			ea[a]    = 1;
			EXPECT_NEAR((supportPoint(e, ea) - e.c_W)[a], he[a], 1e-12 * he[a]);
			EXPECT_NEAR((supportPoint(e, Vec3d(-ea)) - e.c_W)[a], -he[a], 1e-12 * he[a]);
		}
		EXPECT_DOUBLE_EQ(boundingRadius(e), e.s.maxCoeff());
	}
}

TEST(Ellipsoid, MassPropertiesClosedForm)
{
	EXPECT_NEAR(volume(Vec3d(1, 1, 1)), 4.0 / 3.0 * M_PI, 1e-15);
	EXPECT_NEAR(volume(Vec3d(3, 2, 0.5)), 4.0 * M_PI, 1e-14);
	const Vec3d I = principalInertia(Vec3d(3, 2, 1), 10.0);
	EXPECT_NEAR(I[0], 2 * (4 + 1), 1e-13);
	EXPECT_NEAR(I[1], 2 * (9 + 1), 1e-13);
	EXPECT_NEAR(I[2], 2 * (9 + 4), 1e-13);
	const Vec3d Is = principalInertia(Vec3d(0.5, 0.5, 0.5), 2.0); // sphere 2/5 m r²
	EXPECT_NEAR(Is[0], 0.4 * 2.0 * 0.25, 1e-15);
	// long double instantiation
	EXPECT_NEAR(double(volume(Vec3<long double>(1, 2, 3))), 8 * M_PI, 1e-13);
}

TEST(Ellipsoid, InsideTest)
{
	Ell e { Vec3d(1, 2, 3), rotAbout(Vec3d(0, 0, 1), M_PI / 2), Vec3d(2, 1, 0.5) };
	// body x is world y after the rotation
	EXPECT_TRUE(inside(e, Vec3d(1, 2 + 1.999, 3)));
	EXPECT_FALSE(inside(e, Vec3d(1, 2 + 2.001, 3)));
	EXPECT_FALSE(inside(e, Vec3d(1 + 1.001, 2, 3)));
	EXPECT_TRUE(inside(e, Vec3d(1, 2, 3.4999)));
}

TEST(Ellipsoid, CurvatureRadiiClosedForm)
{
	const double a = 3, b = 2, c = 0.5;
	Rng          rng(14);
	for (int k = 0; k < 10; ++k) {
		const Mat3d R = randomRotation(rng);
		Ell         e { Vec3d(1, -2, 0.5), R, Vec3d(a, b, c) };
		// tips of the three axes
		auto        tip = [&](int ax) { return Vec3d(e.c_W + R.col(ax) * e.s[ax]); };
		Vec2<double> r0 = principalCurvatureRadii(e, tip(0));
		EXPECT_NEAR(r0[0], c * c / a, 1e-12);
		EXPECT_NEAR(r0[1], b * b / a, 1e-12);
		Vec2<double> r1 = principalCurvatureRadii(e, tip(1));
		EXPECT_NEAR(r1[0], c * c / b, 1e-12);
		EXPECT_NEAR(r1[1], a * a / b, 1e-12);
		Vec2<double> r2 = principalCurvatureRadii(e, tip(2));
		EXPECT_NEAR(r2[0], b * b / c, 1e-11);
		EXPECT_NEAR(r2[1], a * a / c, 1e-11);
		// general point: Gaussian curvature K = 1 / (a²b²c² (x²/a⁴ + y²/b⁴ + z²/c⁴)²)
		const double th = uniform(rng, 0.2, 2.9), ph = uniform(rng, 0, 6.28);
		const Vec3d  q(a * std::sin(th) * std::cos(ph), b * std::sin(th) * std::sin(ph), c * std::cos(th));
		const double s  = q[0] * q[0] / std::pow(a, 4) + q[1] * q[1] / std::pow(b, 4) + q[2] * q[2] / std::pow(c, 4);
		const double K  = 1.0 / (a * a * b * b * c * c * s * s);
		// mean curvature H = |x|²−a²−b²−c² ... closed form: H = (x²+y²+z² − a²−b²−c²) / (2 (abc)² s^{3/2}) (magnitude)
		const double Hm = std::abs(q.squaredNorm() - a * a - b * b - c * c) / (2 * a * a * b * b * c * c * std::pow(s, 1.5));
		const Vec3d  p  = e.c_W + R * q;
		const Vec2<double> rr = principalCurvatureRadii(e, p);
		EXPECT_NEAR(rr[0] * rr[1], 1.0 / K, 1e-10 / K);
		EXPECT_NEAR(0.5 * (1 / rr[0] + 1 / rr[1]), Hm, 1e-10 * Hm);
		EXPECT_NEAR(meanCurvatureRadius(e, p), 1 / Hm, 1e-10 / Hm);
		EXPECT_NEAR(gaussianCurvatureRadius(e, p), std::sqrt(1 / K), 1e-10 / std::sqrt(K));
		EXPECT_LE(rr[0], rr[1]);
	}
	// sphere
	Ell sp { Vec3d::Zero(), Mat3d::Identity(), Vec3d::Constant(0.7) };
	const Vec2<double> rs = principalCurvatureRadii(sp, Vec3d(0.7, 0, 0));
	EXPECT_NEAR(rs[0], 0.7, 1e-15);
	EXPECT_NEAR(rs[1], 0.7, 1e-15);
}
