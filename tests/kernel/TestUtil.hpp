// ellipack tests — shared helpers: random configurations, oracle glue, full-precision dumps.
#pragma once

#include "Oracle.hpp"
#include "pkg/ellipsoid/kernel/Contact.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>

namespace kt {

using namespace ellipack::kernel;
using Vec3d = Vec3<double>;
using Mat3d = Mat3<double>;
using Ell   = Ellipsoid<double>;
using Rng   = std::mt19937_64;
using LD    = long double;

inline double uniform(Rng& r, double a, double b) { return std::uniform_real_distribution<double>(a, b)(r); }
inline double logUniform(Rng& r, double a, double b) { return std::exp(uniform(r, std::log(a), std::log(b))); }

inline Vec3d randomUnit(Rng& r)
{
	std::normal_distribution<double> N(0, 1);
	Vec3d                            v;
	do v = Vec3d(N(r), N(r), N(r));
	while (v.norm() < 1e-3);
	return v.normalized();
}

inline Mat3d randomRotation(Rng& r)
{
	std::normal_distribution<double> N(0, 1);
	Eigen::Quaterniond               q(N(r), N(r), N(r), N(r));
	q.normalize();
	return q.toRotationMatrix();
}

inline Mat3d rotAbout(const Vec3d& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }

/// Shape with semi-axes in [lo, hi] ratios: kind 0 prolate (a, b, b), 1 oblate (a, a, c), 2 triaxial.
inline Vec3d randomShape(Rng& r, double size, double maxAspect)
{
	const int    kind = std::uniform_int_distribution<int>(0, 2)(r);
	const double asp  = logUniform(r, 1.0, maxAspect);
	Vec3d        s;
	if (kind == 0) s = Vec3d(asp, 1, 1);
	else if (kind == 1) s = Vec3d(1, 1, 1 / asp);
	else s = Vec3d(1, logUniform(r, 1.0 / asp, 1.0), 1 / asp) * std::sqrt(asp);
	return s * (size / s.maxCoeff());
}

/// C++ snippet reproducing the configuration exactly (hexfloat), to paste into a regression test.
inline std::string dump(const Ell& e1, const Ell& e2, const char* extra = "")
{
	std::ostringstream o;
	o << std::hexfloat;
	auto one = [&](const char* nm, const Ell& e) {
		o << "Ell " << nm << "{Vec3d(" << e.c_W[0] << ", " << e.c_W[1] << ", " << e.c_W[2] << "), (Mat3d() << ";
		for (int i = 0; i < 9; ++i) o << e.R_WB(i / 3, i % 3) << (i < 8 ? ", " : "");
		o << ").finished(), Vec3d(" << e.s[0] << ", " << e.s[1] << ", " << e.s[2] << ")};\n";
	};
	one("e1", e1);
	one("e2", e2);
	o << std::defaultfloat;
	o.precision(17);
	o << "// decimal: c1=" << e1.c_W.transpose() << " s1=" << e1.s.transpose() << " c2=" << e2.c_W.transpose() << " s2=" << e2.s.transpose()
	  << " " << extra << "\n";
	return o.str();
}

struct Truth {
	Vec3d  n;
	double dist;
	LD     distLD;
	Vec3d  p1, p2, point;
	double stationarity;
};

inline Truth oracleContact(const Ell& e1, const Ell& e2, int gridN = 4000)
{
	const auto               a = oracle::fromKernel<LD>(e1), b = oracle::fromKernel<LD>(e2);
	oracle::Solver<LD>       S(a, b);
	S.gridN                  = gridN;
	const oracle::Result<LD> r = S.solve();
	Truth                    t;
	for (int i = 0; i < 3; ++i) {
		t.n[i]  = double(r.n[i]);
		t.p1[i] = double(r.p1[i]);
		t.p2[i] = double(r.p2[i]);
		t.point[i] = double((r.p1[i] + r.p2[i]) / 2);
	}
	t.dist         = double(r.dist);
	t.distLD       = r.dist;
	t.stationarity = double(r.stationarity);
	return t;
}

/// Body 2 with shape/orientation of `shape2`, placed so that n (unit, body 1 -> 2) is the
/// common normal at signed distance delta (computed in long double by the oracle, then rounded).
inline Ell placeAt(const Ell& e1, Ell shape2, const Vec3d& n, double delta)
{
	const auto       a = oracle::fromKernel<LD>(e1), b = oracle::fromKernel<LD>(shape2);
	oracle::V3<LD>   nn { { LD(n[0]), LD(n[1]), LD(n[2]) } };
	nn               = oracle::unit(nn);
	oracle::V3<LD> c = oracle::placeSecond(a, b, nn, LD(delta));
	for (int i = 0; i < 3; ++i) shape2.c_W[i] = double(c[i]);
	return shape2;
}

inline double angleBetween(const Vec3d& a, const Vec3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

inline double lref(const Ell& a, const Ell& b) { return std::min(a.s.minCoeff(), b.s.minCoeff()); }

inline ContactOptions<double> opts(Accuracy a, bool converge = true)
{
	auto o = ContactOptions<double>::preset(a);
	if (converge) o.separationMargin = std::numeric_limits<double>::infinity();
	return o;
}

inline long envCount(const char* name, long dflt)
{
	const char* v = std::getenv(name);
	return v ? std::atol(v) : dflt;
}

} // namespace kt
