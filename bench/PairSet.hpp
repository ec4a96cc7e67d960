// ellipack bench — the fixed, seeded set of contacting ellipsoid pairs used by the
// accuracy study (ellipack_accuracy), the Google Benchmark program (ellipack_bench)
// and the callgrind driver (ellipack_callgrind).
//
// Pair k: shapes prolate (a,b,b), oblate (a,a,c) or triaxial with aspect ratio in
// [1, 10] (log-uniform; i.e. 1/10 … 10), size ratio in [1, 10] (either body the larger),
// random orientations, a random common normal n and an overlap of 0.01 % … 10 % of
// the smaller semi-axis (log-uniform).  Body 2 is placed with the oracle's long-double
// support points so that n is the common normal at that depth.  The "previous"
// configuration is the pair one small time step earlier: both bodies rotated by
// 1e-3 rad about random axes and body 2 translated by 1e-3 · Lref.
#pragma once

#include "pkg/ellipsoid/kernel/Contact.hpp"
#include "Oracle.hpp"

#include <cmath>
#include <random>
#include <vector>

namespace ellipack {
namespace bench {

	using namespace ellipack::kernel;
	using Vec3d = Vec3<double>;
	using Mat3d = Mat3<double>;
	using Ell   = Ellipsoid<double>;

	struct StudyPair {
		Ell    e1, e2;         // current configuration
		Ell    e1prev, e2prev; // one small time step earlier
		double overlapFrac;    // constructed depth / Lref
		double Lref;
		int    kind1, kind2;   // 0 prolate, 1 oblate, 2 triaxial
	};

	inline Mat3d randomRotation(std::mt19937_64& r)
	{
		std::normal_distribution<double> N(0, 1);
		Eigen::Quaterniond               q(N(r), N(r), N(r), N(r));
		q.normalize();
		return q.toRotationMatrix();
	}
	inline Vec3d randomUnit(std::mt19937_64& r)
	{
		std::normal_distribution<double> N(0, 1);
		Vec3d                            v;
		do v = Vec3d(N(r), N(r), N(r));
		while (v.norm() < 1e-3);
		return v.normalized();
	}
	inline double logU(std::mt19937_64& r, double a, double b)
	{
		return std::exp(std::uniform_real_distribution<double>(std::log(a), std::log(b))(r));
	}
	inline Vec3d shape(std::mt19937_64& r, double size, double maxAspect, int& kind)
	{
		kind             = std::uniform_int_distribution<int>(0, 2)(r);
		const double asp = logU(r, 1.0, maxAspect);
		Vec3d        s;
		if (kind == 0) s = Vec3d(asp, 1, 1);
		else if (kind == 1) s = Vec3d(1, 1, 1 / asp);
		else s = Vec3d(1, logU(r, 1.0 / asp, 1.0), 1 / asp);
		return s * (size / s.maxCoeff());
	}

	inline Ell placeAt(const Ell& e1, Ell sh, const Vec3d& n, double delta)
	{
		using LD = long double;
		auto a = oracle::fromKernel<LD>(e1), b = oracle::fromKernel<LD>(sh);
		oracle::V3<LD> nn { { LD(n[0]), LD(n[1]), LD(n[2]) } };
		auto           c = oracle::placeSecond(a, b, oracle::unit(nn), LD(delta));
		for (int i = 0; i < 3; ++i) sh.c_W[i] = double(c[i]);
		return sh;
	}

	inline std::vector<StudyPair> makePairs(int n, unsigned long seed = 20261213UL, double maxAspect = 10, double maxSizeRatio = 10,
	                                        double minOverlap = 1e-4, double maxOverlap = 1e-1)
	{
		std::mt19937_64        rng(seed);
		std::vector<StudyPair> out;
		out.reserve(n);
		for (int k = 0; k < n; ++k) {
			StudyPair    p;
			const double ratio = logU(rng, 1.0, maxSizeRatio);
			const bool   firstBig = std::uniform_int_distribution<int>(0, 1)(rng) == 1;
			p.e1 = Ell { Vec3d(std::uniform_real_distribution<double>(-10, 10)(rng), 0.5, -3), randomRotation(rng),
				         shape(rng, firstBig ? 1.0 : 1.0 / ratio, maxAspect, p.kind1) };
			Ell sh { Vec3d::Zero(), randomRotation(rng), shape(rng, firstBig ? 1.0 / ratio : 1.0, maxAspect, p.kind2) };
			p.Lref        = std::min(p.e1.s.minCoeff(), sh.s.minCoeff());
			p.overlapFrac = logU(rng, minOverlap, maxOverlap);
			p.e2          = placeAt(p.e1, sh, randomUnit(rng), -p.overlapFrac * p.Lref);
			p.e1prev      = p.e1;
			p.e2prev      = p.e2;
			p.e1prev.R_WB = Eigen::AngleAxisd(1e-3, randomUnit(rng)).toRotationMatrix() * p.e1.R_WB;
			p.e2prev.R_WB = Eigen::AngleAxisd(1e-3, randomUnit(rng)).toRotationMatrix() * p.e2.R_WB;
			p.e2prev.c_W  = p.e2.c_W + 1e-3 * p.Lref * randomUnit(rng);
			out.push_back(p);
		}
		return out;
	}

	/// The Exact normal of each pair in the configuration (e1, e2) or (e1prev, e2prev).
	inline std::vector<Vec3d> exactNormals(const std::vector<StudyPair>& P, bool previous)
	{
		auto o             = ContactOptions<double>::preset(Accuracy::Exact);
		o.separationMargin = std::numeric_limits<double>::infinity();
		std::vector<Vec3d> w;
		w.reserve(P.size());
		for (const auto& p : P)
			w.push_back((previous ? contactEllipsoidEllipsoid(p.e1prev, p.e2prev, o) : contactEllipsoidEllipsoid(p.e1, p.e2, o)).normal_W);
		return w;
	}

	/// Warm normals: the Exact solution of the previous configuration of each pair.
	inline std::vector<Vec3d> warmNormals(const std::vector<StudyPair>& P) { return exactNormals(P, true); }

	/// Normals of a pair at rest: the Exact solution of the same configuration (a settled
	/// contact; the warm start already satisfies the tolerance: no Newton step).
	inline std::vector<Vec3d> restNormals(const std::vector<StudyPair>& P) { return exactNormals(P, false); }

} // namespace bench
} // namespace ellipack
