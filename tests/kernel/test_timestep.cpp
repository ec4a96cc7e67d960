// Critical time-step length of an ellipsoid (kernel/TimeStep.hpp) against a brute-force
// maximum over surface points (parametrised by position, not by normal as the kernel is).
#include "TestUtil.hpp"
#include "pkg/ellipsoid/kernel/TimeStep.hpp"

#include <gtest/gtest.h>

using namespace kt;

namespace {

// q at the surface point (a sinθ cosφ, b sinθ sinφ, c cosθ): normal from the gradient of the
// implicit function, inertia from the closed form, the lever arm from the point itself.
// k: the inertia about each body axis as a multiple of the solid ellipsoid's.
double qAtPoint(const Vec3d& s, double th, double ph, const Vec3d& k = Vec3d::Ones())
{
	const Vec3d x(s[0] * std::sin(th) * std::cos(ph), s[1] * std::sin(th) * std::sin(ph), s[2] * std::cos(th));
	const Vec3d n = Vec3d(x[0] / (s[0] * s[0]), x[1] / (s[1] * s[1]), x[2] / (s[2] * s[2])).normalized();
	const double m = 4. / 3. * M_PI * s[0] * s[1] * s[2]; // unit density
	const Vec3d  I = m / 5. * Vec3d(s[1] * s[1] + s[2] * s[2], s[0] * s[0] + s[2] * s[2], s[0] * s[0] + s[1] * s[1]).cwiseProduct(k);
	const Vec3d  t = x.cross(n);
	return x.dot(n) * (1. + m * (t[0] * t[0] / I[0] + t[1] * t[1] / I[1] + t[2] * t[2] / I[2]));
}

double bruteMax(const Vec3d& s, int N, const Vec3d& k = Vec3d::Ones())
{
	double mx = 0;
	for (int i = 0; i <= N; ++i)
		for (int j = 0; j <= N; ++j) mx = std::max(mx, qAtPoint(s, M_PI / 2 * i / N, M_PI / 2 * j / N, k));
	return mx;
}

} // namespace

TEST(TimeStep, SphereLengthIsTheRadius)
{
	for (double r : { 1e-3, 1.0, 7.5 }) EXPECT_NEAR(timeStepLength(Vec3d(r, r, r)), r, 1e-14 * r);
}

TEST(TimeStep, ScalesWithSizeAndIgnoresAxisOrder)
{
	const Vec3d  s(3, 2, 1);
	const double L = timeStepLength(s);
	EXPECT_NEAR(timeStepLength(Vec3d(s * 1e-3)), 1e-3 * L, 1e-12 * L);
	EXPECT_NEAR(timeStepLength(Vec3d(1, 3, 2)), L, 1e-9 * L);
	EXPECT_NEAR(timeStepLength(Vec3d(2, 1, 3)), L, 1e-9 * L);
}

TEST(TimeStep, MaximumMatchesBruteForceOverSurfacePoints)
{
	// shapes of the users (aspect ratios up to 1:20, prolate, oblate, triaxial) and random ones
	std::vector<Vec3d> shapes { Vec3d(2, 1, 1), Vec3d(1, 2, 2), Vec3d(1.5, 1, 1), Vec3d(20, 1, 1), Vec3d(1, 20, 20), Vec3d(3, 2, 1),
		                    Vec3d(10, 3, 1), Vec3d(1.01, 1, 1) };
	Rng rng(5);
	for (int k = 0; k < 6; ++k) shapes.push_back(randomShape(rng, 1.0, 20));
	for (const Vec3d& s : shapes) {
		const double q = maxContactFrequencyFactor(s), qb = bruteMax(s, 1500);
		EXPECT_GE(q, qb * (1 - 1e-12)) << s.transpose(); // the kernel's maximum is at least the sampled one
		EXPECT_LE(q, qb * (1 + 2e-5)) << s.transpose();  // and the sampling resolution bounds the gap
	}
}

TEST(TimeStep, ElongationShortensTheLength)
{
	// same volume, growing aspect ratio: monotonically shorter than the equivalent radius
	double last = 1.0 + 1e-12;
	for (double r : { 1.0, 1.5, 2.0, 4.0, 8.0, 20.0 }) {
		const Vec3d  s(std::cbrt(r * r), std::cbrt(1 / r), std::cbrt(1 / r)); // abc = 1
		const double L = timeStepLength(s);
		EXPECT_LT(L, last) << r;
		last = L;
	}
	EXPECT_NEAR(timeStepLength(Vec3d(1, 1, 1)), 1.0, 1e-14);
}

TEST(TimeStep, ScaledRotationalInertiaMatchesBruteForce)
{
	// a larger rotational inertia weakens the contacts that drive rotation: a longer step for
	// elongated and flat grains, none for a sphere (central contacts), and the solid
	// ellipsoid's bitwise at scale 1
	for (const Vec3d& s : { Vec3d(4, 1, 1), Vec3d(1, 4, 4), Vec3d(3, 2, 1), Vec3d(20, 1, 1) })
		for (const Vec3d& k : { Vec3d(2.5, 2.5, 2.5), Vec3d(1, 3, 0.5) }) {
			const double q = maxContactFrequencyFactor(s, k), qb = bruteMax(s, 2500, k); // finer: the 20:1 peaks are sharp
			EXPECT_GE(q, qb * (1 - 1e-12)) << s.transpose() << " / " << k.transpose();
			EXPECT_LE(q, qb * (1 + 2e-5)) << s.transpose() << " / " << k.transpose();
		}
	const Vec3d p(4, 1, 1);
	EXPECT_EQ(timeStepLength(p, Vec3d(1, 1, 1)), timeStepLength(p));
	EXPECT_GT(timeStepLength(p, Vec3d(2.5, 2.5, 2.5)), 1.25 * timeStepLength(p));
	EXPECT_NEAR(timeStepLength(Vec3d(1, 1, 1), Vec3d(3, 3, 3)), 1.0, 1e-14);
}
