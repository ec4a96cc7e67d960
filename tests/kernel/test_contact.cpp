// Ellipsoid–ellipsoid contact solver: closed forms, invariances, hard geometries, oracle.
#include "TestUtil.hpp"
#include "pkg/ellipsoid/kernel/Overlap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <limits>

using namespace kt;

namespace {

const Accuracy kPresets[] = { Accuracy::Fast, Accuracy::Balanced, Accuracy::Exact };

// Checks the kernel result against the independent oracle; returns false on failure (with a dump).
void expectMatchesOracle(const Ell& e1, const Ell& e2, Accuracy acc, double depthTol, double angleTol, const char* what,
                         const Vec3d* warm = nullptr)
{
	const auto   r = contactEllipsoidEllipsoid(e1, e2, opts(acc), warm);
	const Truth  t = oracleContact(e1, e2);
	const double L = lref(e1, e2);
	ASSERT_TRUE(std::isfinite(r.distance)) << dump(e1, e2, what);
	EXPECT_NEAR(r.distance / L, t.dist / L, depthTol) << dump(e1, e2, what);
	EXPECT_LT(angleBetween(r.normal_W, t.n), angleTol) << dump(e1, e2, what);
	EXPECT_LE(r.distance, t.dist + 1e-14 * (L + (e2.c_W - e1.c_W).norm())) << "lower-bound property " << dump(e1, e2, what);
}

} // namespace

TEST(Contact, SphereLimitClosedForm)
{
	Rng rng(1);
	for (int k = 0; k < 500; ++k) {
		const double r1 = logUniform(rng, 0.05, 1), r2 = logUniform(rng, 0.05, 1);
		const Vec3d  u  = randomUnit(rng);
		const double dd = (r1 + r2) * uniform(rng, 0.8, 1.2);
		Ell          e1 { Vec3d(uniform(rng, -3, 3), 0.3, -1), randomRotation(rng), Vec3d::Constant(r1) };
		Ell          e2 { Vec3d(e1.c_W + dd * u), randomRotation(rng), Vec3d::Constant(r2) };
		for (Accuracy a : kPresets) {
			const auto r = contactEllipsoidEllipsoid(e1, e2, opts(a));
			ASSERT_EQ(r.status, ContactStatus::Converged) << dump(e1, e2);
			EXPECT_NEAR(r.distance, (e2.c_W - e1.c_W).norm() - r1 - r2, 1e-12);
			EXPECT_LT(angleBetween(r.normal_W, u), 1e-12);
			EXPECT_LT((r.p1_W - (e1.c_W + r1 * u)).norm(), 1e-12);
			EXPECT_LT((r.p2_W - (e2.c_W - r2 * u)).norm(), 1e-12);
			EXPECT_LT((r.point_W - 0.5 * (r.p1_W + r.p2_W)).norm(), 1e-15);
		}
	}
}

TEST(Contact, NearSpheresNoDegeneracy)
{
	Rng rng(2);
	for (int k = 0; k < 200; ++k) {
		const double r = 0.5;
		Vec3d        s1 = Vec3d::Constant(r), s2 = Vec3d::Constant(0.3);
		for (int i = 0; i < 3; ++i) {
			s1[i] *= 1 + 1e-9 * uniform(rng, -1, 1);
			s2[i] *= 1 + 1e-9 * uniform(rng, -1, 1);
		}
		Ell          e1 { Vec3d::Zero(), randomRotation(rng), s1 };
		const Vec3d  u = randomUnit(rng);
		Ell          e2 { Vec3d(u * uniform(rng, 0.7, 0.85)), randomRotation(rng), s2 };
		const double ref = (e2.c_W - e1.c_W).norm() - 0.8;
		for (Accuracy a : { Accuracy::Balanced, Accuracy::Exact }) {
			const auto res = contactEllipsoidEllipsoid(e1, e2, opts(a));
			ASSERT_EQ(res.status, ContactStatus::Converged) << dump(e1, e2);
			EXPECT_LE(res.iterations, 3);
			EXPECT_NEAR(res.distance, ref, 3e-9); // axes differ by 1e-9 relative
			EXPECT_LT(angleBetween(res.normal_W, u), 1e-8);
		}
	}
}

TEST(Contact, AlignedEllipsoidsTouchAtSumOfSemiAxes)
{
	const Vec3d s1(2, 1, 0.5), s2(0.7, 0.4, 1.5);
	for (int ax = 0; ax < 3; ++ax)
		for (double gap : { 0.0, 1e-10, -1e-10, 1e-3, -1e-3 }) {
			Vec3d c = Vec3d::Zero();
			c[ax]   = s1[ax] + s2[ax] + gap;
			Ell  e1 { Vec3d::Zero(), Mat3d::Identity(), s1 }, e2 { c, Mat3d::Identity(), s2 };
			auto r = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
			EXPECT_NEAR(r.distance, gap, 1e-15) << ax;
			Vec3d ea = Vec3d::Zero();
			ea[ax]   = 1;
			EXPECT_LT(angleBetween(r.normal_W, ea), 1e-14);
			EXPECT_NEAR(r.p1_W[ax], s1[ax], 1e-15);
			EXPECT_NEAR(r.p2_W[ax], s1[ax] + gap, 1e-14);
		}
}

TEST(Contact, PointsOnBothSurfacesWithCommonNormal)
{
	Rng rng(3);
	for (int k = 0; k < 300; ++k) {
		Ell          e1 { Vec3d(1, 2, 3), randomRotation(rng), randomShape(rng, 1, 10) };
		Ell          sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, logUniform(rng, 0.1, 1), 10) };
		const double delta = uniform(rng, -0.1, 0.1) * std::min(e1.s.minCoeff(), sh.s.minCoeff());
		Ell          e2    = placeAt(e1, sh, randomUnit(rng), delta);
		const auto   r     = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		ASSERT_EQ(r.status, ContactStatus::Converged) << dump(e1, e2);
		EXPECT_NEAR(implicitValue(e1, r.p1_W), 1.0, 1e-12) << dump(e1, e2);
		EXPECT_NEAR(implicitValue(e2, r.p2_W), 1.0, 1e-12) << dump(e1, e2);
		// common normal from the implicit functions (independent of the support-function math)
		EXPECT_LT(angleBetween(surfaceNormal(e1, r.p1_W), r.normal_W), 1e-9) << dump(e1, e2);
		EXPECT_LT(angleBetween(surfaceNormal(e2, r.p2_W), -r.normal_W), 1e-9) << dump(e1, e2);
		EXPECT_NEAR(r.normal_W.dot(r.p2_W - r.p1_W), r.distance, 1e-13);
		EXPECT_LT(((r.p2_W - r.p1_W) - r.distance * r.normal_W).norm(), 1e-11);
		EXPECT_NEAR(r.distance, delta, 1e-13) << dump(e1, e2);
	}
}

TEST(Contact, RigidMotionInvariance)
{
	Rng rng(4);
	for (int k = 0; k < 200; ++k) {
		Ell          e1 { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 1, 10) };
		Ell          sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.5, 10) };
		Ell          e2 = placeAt(e1, sh, randomUnit(rng), uniform(rng, -0.05, 0.05));
		const auto   r  = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		const Mat3d  Q  = randomRotation(rng);
		const Vec3d  t(uniform(rng, -10, 10), uniform(rng, -10, 10), uniform(rng, -10, 10));
		Ell          f1 { Vec3d(Q * e1.c_W + t), Q * e1.R_WB, e1.s }, f2 { Vec3d(Q * e2.c_W + t), Q * e2.R_WB, e2.s };
		const auto   q = contactEllipsoidEllipsoid(f1, f2, opts(Accuracy::Exact));
		EXPECT_NEAR(q.distance, r.distance, 1e-12) << dump(e1, e2);
		EXPECT_LT(angleBetween(q.normal_W, Q * r.normal_W), 1e-9) << dump(e1, e2);
		EXPECT_LT((q.point_W - (Q * r.point_W + t)).norm(), 1e-9) << dump(e1, e2);
	}
}

TEST(Contact, SwapFlipsNormal)
{
	Rng rng(5);
	for (int k = 0; k < 200; ++k) {
		Ell        e1 { Vec3d(0, 0, 0), randomRotation(rng), randomShape(rng, 1, 10) };
		Ell        sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.3, 10) };
		Ell        e2 = placeAt(e1, sh, randomUnit(rng), uniform(rng, -0.02, 0.05));
		const auto a  = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		const auto b  = contactEllipsoidEllipsoid(e2, e1, opts(Accuracy::Exact));
		EXPECT_NEAR(a.distance, b.distance, 1e-13);
		EXPECT_LT(angleBetween(a.normal_W, -b.normal_W), 1e-9);
		EXPECT_LT((a.p1_W - b.p2_W).norm(), 1e-9);
		EXPECT_LT((a.p2_W - b.p1_W).norm(), 1e-9);
	}
}

TEST(Contact, ScaleInvariance)
{
	Rng rng(6);
	for (int k = 0; k < 100; ++k) {
		Ell        e1 { Vec3d(0.1, 0.2, 0.3), randomRotation(rng), randomShape(rng, 1, 10) };
		Ell        sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.7, 10) };
		Ell        e2 = placeAt(e1, sh, randomUnit(rng), uniform(rng, -0.05, 0.05));
		const auto r  = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		for (double sc : { 1e-6, 1e-3, 1e3, 1e6 }) {
			Ell        f1 { Vec3d(e1.c_W * sc), e1.R_WB, Vec3d(e1.s * sc) }, f2 { Vec3d(e2.c_W * sc), e2.R_WB, Vec3d(e2.s * sc) };
			const auto q = contactEllipsoidEllipsoid(f1, f2, opts(Accuracy::Exact));
			EXPECT_NEAR(q.distance / sc, r.distance, 1e-12) << sc << dump(e1, e2);
			EXPECT_LT(angleBetween(q.normal_W, r.normal_W), 1e-9);
			EXPECT_EQ(q.iterations, r.iterations);
		}
	}
}

// Named hard configurations × world frames × presets, against the oracle.
TEST(Contact, ExtremeAspectRatiosAllOrientations)
{
	Rng                      rng(7);
	const Vec3d              needle(1, 0.05, 0.05), disc(1, 1, 0.05), tri(1, 0.3, 0.05);
	const std::vector<Vec3d> shapes { needle, disc, tri, Vec3d(0.05, 1, 1), Vec3d(0.05, 0.05, 1) };
	const std::vector<Mat3d> rel { Mat3d::Identity(), rotAbout(Vec3d(0, 0, 1), M_PI / 2), rotAbout(Vec3d(0, 1, 0), M_PI / 2),
		                           rotAbout(Vec3d(1, 1, 0), 0.7), rotAbout(Vec3d(1, 2, 3), 2.0) };
	int n = 0, balancedDeepMiss = 0;
	for (const Vec3d& s1 : shapes)
		for (const Vec3d& s2 : shapes)
			for (const Mat3d& Rr : rel) {
				const Mat3d  Q = randomRotation(rng);
				Ell          e1 { Vec3d(0.3, -0.2, 0.1), Q, s1 };
				Ell          sh { Vec3d::Zero(), Q * Rr, s2 };
				const double L = 0.05;
				for (double delta : { 0.05 * L, -0.05 * L, -0.2 * L }) {
					Ell e2 = placeAt(e1, sh, randomUnit(rng), delta);
					expectMatchesOracle(e1, e2, Accuracy::Exact, 1e-10, 1e-6, "aspect");
					if (delta > -0.1 * L) expectMatchesOracle(e1, e2, Accuracy::Balanced, 1e-8, 1e-4, "aspect balanced");
					else { // deep overlap of 1:20 bodies: non-convex; Balanced may stop at a lower local maximum
						const auto rb = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Balanced));
						const Truth t = oracleContact(e1, e2);
						EXPECT_LE(rb.distance, t.dist + 1e-14);
						balancedDeepMiss += (t.dist - rb.distance > 1e-8 * L);
					}
					++n;
				}
			}
	EXPECT_EQ(n, 375);
	EXPECT_LE(balancedDeepMiss, 6) << "Balanced local maxima in 1:20 deep overlaps (of 125)";
	std::cout << "[aspect] Balanced missed the global maximum in " << balancedDeepMiss << " of 125 deep (20%) overlaps\n";
}

TEST(Contact, FlatOnFlatParallelDiscs)
{
	const Vec3d s(1, 1, 0.05);
	for (double lateral : { 0.0, 0.3, 0.9, 1.5 })
		for (double gap : { 1e-3, 1e-9, 0.0, -1e-9, -1e-4, -0.01 }) {
			Ell  e1 { Vec3d::Zero(), Mat3d::Identity(), s };
			Ell  e2 { Vec3d(lateral, 0, 0), Mat3d::Identity(), s };
			// place along z so that the oracle distance is ~gap
			e2.c_W[2] = 0.1 + gap;
			for (Accuracy a : kPresets) {
				const auto r = contactEllipsoidEllipsoid(e1, e2, opts(a));
				ASSERT_TRUE(std::isfinite(r.distance) && r.normal_W.allFinite()) << dump(e1, e2);
				EXPECT_NEAR(r.normal_W.norm(), 1.0, 1e-14);
				if (a == Accuracy::Fast) continue;
				const Truth t = oracleContact(e1, e2);
				EXPECT_NEAR(r.distance, t.dist, 1e-10 * 0.05) << dump(e1, e2);
				EXPECT_LT(angleBetween(r.normal_W, t.n), 1e-6) << dump(e1, e2);
			}
			if (lateral == 0.0) {
				const auto r = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
				EXPECT_NEAR(r.distance, gap, 1e-15);
				EXPECT_LT(angleBetween(r.normal_W, Vec3d(0, 0, 1)), 1e-14);
			}
		}
}

TEST(Contact, NeedleTipOnSideAndCrossingNeedles)
{
	const Vec3d sN(1, 0.05, 0.05);
	for (double delta : { 1e-3, 1e-8, 0.0, -1e-8, -1e-3, -5e-3, -0.01 }) {
		// T configuration: needle 2 along z, its tip pushing on the side of needle 1 (along x)
		Ell e1 { Vec3d::Zero(), Mat3d::Identity(), sN };
		Ell e2 { Vec3d(0.0, 0, 0.05 + 1 + delta), rotAbout(Vec3d(0, 1, 0), M_PI / 2), sN };
		auto r = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		EXPECT_NEAR(r.distance, delta, 1e-13) << dump(e1, e2);
		EXPECT_LT(angleBetween(r.normal_W, Vec3d(0, 0, 1)), 1e-9) << dump(e1, e2);
		Ell e2b = e2;
		e2b.c_W[0] = 0.2; // off-centre on the side
		expectMatchesOracle(e1, e2b, Accuracy::Balanced, 1e-9, 1e-5, "tip-on-side");
		expectMatchesOracle(e1, e2b, Accuracy::Exact, 1e-11, 1e-7, "tip-on-side exact");
		// crossing needles
		Ell e3 { Vec3d(0.1, 0.2, 0.1 + delta), rotAbout(Vec3d(0, 0, 1), M_PI / 2), sN };
		expectMatchesOracle(e1, e3, Accuracy::Exact, 1e-10, 1e-6, "crossing");
		// tip to tip, collinear
		Ell e4 { Vec3d(2 + delta, 0, 0), Mat3d::Identity(), sN };
		auto tt = contactEllipsoidEllipsoid(e1, e4, opts(Accuracy::Exact));
		ASSERT_TRUE(std::isfinite(tt.distance));
		const Truth tr = oracleContact(e1, e4);
		EXPECT_NEAR(tt.distance, tr.dist, 1e-10) << dump(e1, e4, "tip-to-tip");
		// Depth up to the sum of the tip radii (2 b²/a = 0.005): the maximum is the axis. Deeper,
		// the maxima form a ring about the axis (azimuth free): the normal's tilt from the axis
		// is unique, and the oracle's own maximum (another point of the ring) gives it.
		const double tiltK = std::atan2(std::hypot(tt.normal_W[1], tt.normal_W[2]), std::abs(tt.normal_W[0]));
		const double tiltO = std::atan2(std::hypot(tr.n[1], tr.n[2]), std::abs(tr.n[0]));
		if (delta > -5e-3) EXPECT_LT(tiltK, 1e-6) << dump(e1, e4, "tip-to-tip");
		else if (delta < -5e-3) {
			EXPECT_GT(tiltO, 0.05) << "the deep tip-to-tip maximum is off the axis";
			EXPECT_NEAR(tiltK, tiltO, 1e-6) << dump(e1, e4, "tip-to-tip ring");
		} else EXPECT_LT(tiltK, 2e-3) << dump(e1, e4, "tip-to-tip at the tip radii (flat maximum)");
	}
}

TEST(Contact, SizeRatio20BothOrders)
{
	Rng rng(8);
	for (int k = 0; k < 60; ++k) {
		Ell          big { Vec3d(0, 0, 0), randomRotation(rng), randomShape(rng, 1.0, 5) };
		Ell          sm { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.05, 5) };
		const double L = std::min(big.s.minCoeff(), sm.s.minCoeff());
		const double delta = uniform(rng, -0.2, 0.1) * L;
		Ell          e2 = placeAt(big, sm, randomUnit(rng), delta);
		expectMatchesOracle(big, e2, Accuracy::Exact, 1e-10, 1e-7, "big-small");
		expectMatchesOracle(e2, big, Accuracy::Exact, 1e-10, 1e-7, "small-big");
		expectMatchesOracle(big, e2, Accuracy::Balanced, 1e-8, 1e-5, "big-small balanced");
	}
}

TEST(Contact, PenetrationLadderAndTinyGaps)
{
	Rng rng(9);
	for (int k = 0; k < 20; ++k) {
		Ell          e1 { Vec3d(1, 1, 1), randomRotation(rng), randomShape(rng, 1.0, 10) };
		Ell          sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, logUniform(rng, 0.2, 1), 10) };
		const double L = lref(e1, sh);
		const Vec3d  n = randomUnit(rng);
		for (double f : { 1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.2 }) {
			Ell          e2 = placeAt(e1, sh, n, -f * L);
			const double R1 = std::sqrt(e1.s.maxCoeff() / e1.s.minCoeff()), R2 = std::sqrt(sh.s.maxCoeff() / sh.s.minCoeff());
			(void)R1;
			(void)R2;
			const auto   r = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
			const Truth  t = oracleContact(e1, e2);
			EXPECT_TRUE(r.distance < 0) << f << dump(e1, e2);
			EXPECT_NEAR(r.distance / L, t.dist / L, 1e-11) << f << dump(e1, e2);
			// shallow overlaps: the constructed normal is the global maximiser
			if (f <= 1e-2) {
				EXPECT_NEAR(r.distance / L, -f, 1e-11) << f << dump(e1, e2);
			}
		}
		for (double f : { 1e-12, 1e-10, 1e-6 }) {
			Ell        e2 = placeAt(e1, sh, n, f * L);
			const auto r  = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
			EXPECT_GT(r.distance, 0) << f << dump(e1, e2);
			EXPECT_NEAR(r.distance / L, f, 2e-14 * (1 + (e2.c_W - e1.c_W).norm() / L)) << f << dump(e1, e2);
			EXPECT_FALSE(overlapEllipsoidEllipsoid(e1, e2)) << f << dump(e1, e2);
		}
	}
}

TEST(Contact, FarTranslationKeepsRelativeAccuracy)
{
	Rng rng(10);
	for (int k = 0; k < 50; ++k) {
		Ell          e1 { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 1.0, 10) };
		Ell          sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.5, 10) };
		const double L = lref(e1, sh);
		Ell          e2 = placeAt(e1, sh, randomUnit(rng), -0.01 * L);
		const auto   r0 = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		const Vec3d  T  = 1e3 * 2 * randomUnit(rng);
		Ell          f1 = e1, f2 = e2;
		f1.c_W += T;
		f2.c_W += T;
		const auto r = contactEllipsoidEllipsoid(f1, f2, opts(Accuracy::Exact));
		// only the rounding of the translated centres (|T| eps ~ 4.4e-13) may change the answer
		const double inputNoise = 4 * std::numeric_limits<double>::epsilon() * T.norm();
		EXPECT_NEAR(r.distance, r0.distance, inputNoise + 1e-14) << dump(f1, f2);
		EXPECT_LT(angleBetween(r.normal_W, r0.normal_W), 1e-6) << dump(f1, f2);
		const Truth t = oracleContact(f1, f2);
		EXPECT_NEAR(r.distance, t.dist, 1e-11 * L) << dump(f1, f2);
	}
}

TEST(Contact, CoincidentCentresDefinedAndFlagged)
{
	Ell        e1 { Vec3d(5, 5, 5), rotAbout(Vec3d(1, 0, 0), 0.3), Vec3d(2, 1, 0.5) };
	Ell        e2 { Vec3d(5, 5, 5), rotAbout(Vec3d(0, 0, 1), 0.4), Vec3d(1.5, 0.8, 0.4) };
	const auto r = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
	EXPECT_EQ(r.status, ContactStatus::Degenerate);
	ASSERT_TRUE(std::isfinite(r.distance));
	int k;
	r.normal_W.cwiseAbs().maxCoeff(&k);
	EXPECT_GT(r.normal_W[k], 0); // sign convention
	const Truth t = oracleContact(e1, e2);
	EXPECT_NEAR(r.distance, t.dist, 1e-12);
	// spheres: any direction; still finite, Degenerate, depth = r1 + r2
	Ell        s1 { Vec3d::Zero(), Mat3d::Identity(), Vec3d::Constant(1) }, s2 { Vec3d::Zero(), Mat3d::Identity(), Vec3d::Constant(0.5) };
	const auto q = contactEllipsoidEllipsoid(s1, s2, opts(Accuracy::Balanced));
	EXPECT_EQ(q.status, ContactStatus::Degenerate);
	EXPECT_NEAR(q.distance, -1.5, 1e-15);
	EXPECT_NEAR(q.normal_W.norm(), 1.0, 1e-15);
}

TEST(Contact, InvalidInputIsDegenerateNaN)
{
	Ell        e1 { Vec3d::Zero(), Mat3d::Identity(), Vec3d(1, 0, 1) }, e2 { Vec3d(3, 0, 0), Mat3d::Identity(), Vec3d::Ones() };
	const auto r = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Balanced));
	EXPECT_EQ(r.status, ContactStatus::Degenerate);
	EXPECT_TRUE(std::isnan(r.distance));
}

TEST(Contact, WarmStartConvergesInFewSteps)
{
	Rng rng(15);
	for (int k = 0; k < 200; ++k) {
		Ell          e1 { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 1.0, 10) };
		Ell          sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, logUniform(rng, 0.1, 1), 10) };
		const double L  = lref(e1, sh);
		Ell          e2 = placeAt(e1, sh, randomUnit(rng), -uniform(rng, 1e-4, 0.1) * L);
		const auto   r0 = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		// small rigid motion: 1e-3 rad rotation of body 2, 1e-3 L translation
		Ell e2b = e2;
		e2b.R_WB = rotAbout(randomUnit(rng), 1e-3) * e2.R_WB;
		e2b.c_W += 1e-3 * L * randomUnit(rng);
		const auto rw = contactEllipsoidEllipsoid(e1, e2b, opts(Accuracy::Balanced), &r0.normal_W);
		const auto rc = contactEllipsoidEllipsoid(e1, e2b, opts(Accuracy::Exact));
		EXPECT_EQ(rw.status, ContactStatus::Converged) << dump(e1, e2b);
		EXPECT_LE(rw.iterations, 3) << dump(e1, e2b);
		EXPECT_NEAR(rw.distance / L, rc.distance / L, 1e-12) << dump(e1, e2b);
		const auto rf = contactEllipsoidEllipsoid(e1, e2b, opts(Accuracy::Fast), &r0.normal_W);
		EXPECT_LE(rf.iterations, 1);
		EXPECT_LE(rf.distance, rc.distance + 1e-14); // lower bound
		EXPECT_NEAR(rf.distance / L, rc.distance / L, 1e-8) << dump(e1, e2b);
	}
}

TEST(Contact, SeparatedEarlyExitIsALowerBound)
{
	Rng rng(16);
	for (int k = 0; k < 200; ++k) {
		Ell        e1 { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 1.0, 10) };
		Ell        sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.5, 10) };
		Ell        e2 = placeAt(e1, sh, randomUnit(rng), uniform(rng, 1e-6, 2.0));
		const auto ex = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		auto       o  = ContactOptions<double>::preset(Accuracy::Balanced); // default margin 0
		const auto r  = contactEllipsoidEllipsoid(e1, e2, o);
		EXPECT_TRUE(r.status == ContactStatus::Separated || r.status == ContactStatus::Converged);
		EXPECT_GT(r.distance, 0) << dump(e1, e2);
		EXPECT_LE(r.distance, ex.distance + 1e-14) << dump(e1, e2);
		EXPECT_NEAR(implicitValue(e1, r.p1_W), 1.0, 1e-12);
		EXPECT_NEAR(implicitValue(e2, r.p2_W), 1.0, 1e-12);
	}
}

TEST(Contact, LongDoubleInstantiationAgrees)
{
	Rng rng(17);
	for (int k = 0; k < 50; ++k) {
		Ell        e1 { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 1.0, 10) };
		Ell        sh { Vec3d::Zero(), randomRotation(rng), randomShape(rng, 0.5, 10) };
		Ell        e2 = placeAt(e1, sh, randomUnit(rng), -0.01 * lref(e1, sh));
		const auto r  = contactEllipsoidEllipsoid(e1, e2, opts(Accuracy::Exact));
		Ellipsoid<long double> l1 { e1.c_W.cast<long double>(), e1.R_WB.cast<long double>(), e1.s.cast<long double>() };
		Ellipsoid<long double> l2 { e2.c_W.cast<long double>(), e2.R_WB.cast<long double>(), e2.s.cast<long double>() };
		auto ol = ContactOptions<long double>::preset(Accuracy::Exact);
		ol.tolerance = 1e-15L;
		const auto q = contactEllipsoidEllipsoid(l1, l2, ol);
		EXPECT_EQ(q.status, ContactStatus::Converged);
		EXPECT_NEAR(double(q.distance), r.distance, 1e-14);
		const Truth t = oracleContact(e1, e2);
		EXPECT_NEAR(double(q.distance - t.distLD), 0.0, 1e-16);
	}
}

// Regression (full fuzz, 1e6 pairs): Balanced stopped at a local maximum with g = -1.6 Lref on the
// far side of the sphere of normals while the pair just touches (distance +4.65e-11);
// fixed by the Perram–Wertheim certificate of deep overlaps.
TEST(Contact, RegressionFalseDeepOverlapNeedleDisc)
{
	Ell e1{Vec3d(0x0p+0, 0x0p+0, 0x0p+0), (Mat3d() << 0x1.35088eee3ee7cp-2, -0x1.76868676c35ddp-2, 0x1.c2c74b45579a4p-1, 0x1.e3e7c675753a4p-1, -0x1.a522cf1014ep-8, -0x1.4e7a30538011ap-2, 0x1.00415f46a6d4p-3, 0x1.dc83a68387227p-1, 0x1.5ffd119e7f41ap-2).finished(), Vec3d(0x1p+0, 0x1p+0, 0x1.b13cf53e0537cp-5)};
	Ell e2{Vec3d(0x1.05f810869300cp+0, -0x1.5a7ec8ab624ebp-4, -0x1.bcd8b96ffe312p+0), (Mat3d() << -0x1.5e139a92ecc26p-1, 0x1.f145f9d7c13dcp-5, -0x1.7452b30ad9c89p-1, -0x1.4d02118571716p-2, 0x1.bbc75b57a6938p-1, 0x1.8333097f9bc0cp-2, 0x1.4e77062b3f3d3p-1, 0x1.fae8014b96c66p-2, -0x1.2552d526d452ep-1).finished(), Vec3d(0x1.781f2487907ebp+0, 0x1.3850ceb1c54c3p-4, 0x1.3850ceb1c54c3p-4)};
	const Truth t = oracleContact(e1, e2);
	// two independent methods agree that the pair is apart: the oracle's distance and the
	// Perram–Wertheim contact function
	EXPECT_GT(t.dist, 0);
	EXPECT_FALSE(overlapEllipsoidEllipsoid(e1, e2));
	for (Accuracy a : { Accuracy::Balanced, Accuracy::Exact }) {
		const auto r = contactEllipsoidEllipsoid(e1, e2, opts(a));
		EXPECT_NEAR(r.distance, t.dist, 1e-13) << int(a);
		EXPECT_GE(r.distance, -1e-13) << "no false deep overlap " << int(a);
	}
}

// The per-body data every solve uses (contactEllipsoidEllipsoid(e1, e2) prepares both bodies),
// against independent formulas: the oracle's body-frame support function |S Rᵀn| for M;
// for rhoMin the closed form s_min²/s_max of the sorted semi-axes, which is also the
// smallest principal radius over random surface points by the oracle's curvature tensor
// of the implicit surface (and attained at the long axis' tip).
TEST(Contact, PreparedBodyDataMatchesIndependentFormulas)
{
	Rng rng(18);
	for (int k = 0; k < 100; ++k) {
		// randomShape puts the longest semi-axis first: permute, so that no axis is special
		Vec3d s0 = randomShape(rng, logUniform(rng, 1e-3, 1e3), 20);
		int   perm[3] = { 0, 1, 2 };
		std::shuffle(perm, perm + 3, rng);
		const Ell  e { Vec3d::Zero(), randomRotation(rng), Vec3d(s0[perm[0]], s0[perm[1]], s0[perm[2]]) };
		const auto q = prepare(e);
		ASSERT_TRUE(q.valid);
		EXPECT_FALSE(q.sphere);
		const auto o = oracle::fromKernel<LD>(e);
		for (int j = 0; j < 10; ++j) {
			const Vec3d              n = randomUnit(rng);
			const oracle::V3<LD>     m { { LD(n[0]), LD(n[1]), LD(n[2]) } };
			EXPECT_NEAR(supportDistance(q.M_W, n), double(o.h(m)), 1e-14 * e.s.maxCoeff());
			// the pre-filter's pair form (symmetric quadratic form): this body and a second one
			const Ell  e2 { Vec3d::Zero(), randomRotation(rng), randomShape(rng, logUniform(rng, 1e-3, 1e3), 20) };
			const auto o2 = oracle::fromKernel<LD>(e2);
			double     h1, h2;
			supportDistances(q.M_W, prepare(e2).M_W, n, h1, h2);
			EXPECT_NEAR(h1, double(o.h(m)), 1e-14 * e.s.maxCoeff());
			EXPECT_NEAR(h2, double(o2.h(m)), 1e-14 * e2.s.maxCoeff());
		}
		int kmax;
		e.s.maxCoeff(&kmax);
		double sorted[3] = { e.s[0], e.s[1], e.s[2] };
		std::sort(sorted, sorted + 3);
		EXPECT_NEAR(q.rhoMin, sorted[0] * sorted[0] / sorted[2], 1e-15 * q.rhoMin);
		// brute force: no surface point has a smaller principal radius than rhoMin, and the
		// long axis' tip has it; radii from the oracle's second fundamental form of the
		// implicit surface (long double), 1/k' with k' its largest eigenvalue
		auto smallestRadius = [&](const Vec3d& n) {
			const oracle::V3<LD> m { { LD(n[0]), LD(n[1]), LD(n[2]) } };
			oracle::V3<LD>       t1, t2;
			oracle::Solver<LD>::basis(m, t1, t2);
			LD c11, c12, c22;
			oracle::curvatureTensor(o, m, t1, t2, c11, c12, c22);
			return double(1 / ((c11 + c22) / 2 + std::sqrt((c11 - c22) * (c11 - c22) / 4 + c12 * c12)));
		};
		double rMin = std::numeric_limits<double>::infinity();
		for (int j = 0; j < 200; ++j) rMin = std::min(rMin, smallestRadius(randomUnit(rng)));
		EXPECT_GE(rMin, q.rhoMin * (1 - 1e-13));
		EXPECT_NEAR(q.rhoMin, smallestRadius(e.R_WB.col(kmax)), 1e-13 * q.rhoMin);
		EXPECT_EQ(q.sMax, e.s[kmax]);
		EXPECT_NEAR(q.trace, e.s.squaredNorm(), 1e-15 * q.trace);
	}
	// a sphere: M = r² I exactly whatever the rotation, and the closed form of the distance
	const Ell  sp { Vec3d(0.1, 0.2, 0.3), randomRotation(rng), Vec3d::Constant(0.7) };
	const auto q = prepare(sp);
	EXPECT_TRUE(q.sphere);
	EXPECT_EQ(q.M_W, Mat3d(Mat3d::Identity() * (0.7 * 0.7)));
	Ell bad { Vec3d::Zero(), Mat3d::Identity(), Vec3d(1, -1, 1) };
	EXPECT_FALSE(prepare(bad).valid);
	EXPECT_EQ(contactEllipsoidEllipsoid(bad.c_W, prepare(bad), bad.c_W, prepare(bad), opts(Accuracy::Balanced)).status, ContactStatus::Degenerate);
	bad.R_WB(1, 2) = std::numeric_limits<double>::quiet_NaN();
	bad.s          = Vec3d(1, 1, 1);
	EXPECT_FALSE(prepare(bad).valid);
	// a non-finite centre is invalid input too
	EXPECT_EQ(contactEllipsoidEllipsoid(Vec3d(0, std::numeric_limits<double>::infinity(), 0), prepare(sp), sp.c_W, prepare(sp), opts(Accuracy::Balanced)).status,
	          ContactStatus::Degenerate);
}
