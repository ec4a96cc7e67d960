// ellipack — framework-free contact kernel for ellipsoids (Eigen + std only).
//
// ALGORITHM (doc/design.md §3, "The minimum-distance formulation").
// For convex bodies 1, 2 with support functions h̃_i about their centres c_i,
// the signed distance is
//     dist = max_{|n|=1} g(n),   g(n) = n·d − h̃1(n) − h̃2(−n),   d = c2 − c1.      (1)
// For ellipsoids h̃(n) = sqrt(n^T M n), M = R S² R^T (Geometry.hpp), h̃(−n) = h̃(n).
// ∇g = d − x1 − x2 = p2 − p1, with the support points p1 = c1 + M1 n/h1 (body 1,
// direction n) and p2 = c2 − M2 n/h2 (body 2, direction −n).  At the maximiser
// n* the tangential part of p2 − p1 vanishes: n* is the common normal, p1, p2 are
// the closest points (apart) or the deepest points (overlap), dist = g(n*)
// (< 0: minus the minimum-translation penetration depth).  This is the
// common-normal / minimum-distance contact of Lin & Ng (1995, "Contact
// detection algorithms for three-dimensional ellipsoids in discrete element
// modelling", IJNAMG 19), Mustoe & Miyata (2001, "Material flow analyses of
// noncircular-shaped granular media using discrete element methods", J. Eng.
// Mech. 127) and Wellmann, Lillie & Wriggers (2008, "A contact detection
// algorithm for superellipsoids based on the common-normal concept", Eng.
// Comput. 25), written on the Gauss sphere of normals instead of on the surfaces.
//
// g is concave and 1-homogeneous on R³ (Euler: n·∇g = g, ∇²g n = 0), hence the
// Riemannian Hessian on the unit sphere is
//     Hess g = −P (∇²h1 + ∇²h2) P − g P,   P = I − n nᵀ,                           (2)
// with ∇²h = (M − x xᵀ)/h.  In an orthonormal tangent basis (t1, t2) the 2×2 matrix
//     A = Tᵀ(∇²h1 + ∇²h2)T + g I                                                   (3)
// is the sum of the two radius-of-curvature tensors at p1, p2 plus the signed
// distance: positive definite when apart (unique maximum), and possibly
// indefinite when the depth exceeds the sum of the smallest curvature radii
// (needle tips / disc rims in deep overlap: problem (1) is then non-convex).
// The solver is a projected (tangent-plane) Newton ascent on the sphere:
//     u = (A + σI)⁻¹ Tᵀ∇g,  n ← (n + T u)/|n + T u|,
// a Levenberg shift σ > 0 only when A is not positive definite keeps the step an
// ascent direction, |u| is capped by a trust radius, and a backtracking line
// search accepts only non-decreasing g.  After a step smaller than chordAngle the
// curvature part of A is reused (chord Newton; Exact disables it).  A needs one
// mat-vec per body: t1ᵀMt1 + t2ᵀMt2 = tr M − h².
// Working on the tangent plane removes the degeneracy of ∇²h along n (a sphere
// has ∇²h = r P), so near-spheres are as well conditioned as spheres.  At a
// stationary point with an indefinite A (saddle), the solver steps along the
// negative-curvature direction and continues.  Cold start: best of several
// seeds (centre line d, the exact normal of the co-axial case (N1+N2)⁻²d with
// N = R S Rᵀ, the Perram–Wertheim normal C(λ)⁻¹d, C = (1−λ)M1 + λM2 at
// λ = h1/(h1+h2) (exact for spheres), the normals M1⁻¹d and M2⁻¹d, and, when all
// of these overlap, the six principal axes); with overlap deeper than
// restartDepthRatio·(ρmin1+ρmin2), `restarts` further Newton runs from the next
// seeds keep the best maximum, and the sign is certified by the exact
// Perram–Wertheim test (certifyOverlap; a false overlap restarts from C(λ*)⁻¹d,
// the normal at the point where the scaled ellipsoids touch).
// Warm start: the given normal (the centre line instead if it is better and the
// warm normal points away from it).
//
// GUARANTEE.  g(n) ≤ dist for every unit n (and accepted steps do not decrease g
// beyond rounding), so whatever the status, `distance` is a LOWER bound of the true signed
// distance (penetration depth is never under-estimated), p1 lies exactly on
// the surface of body 1 and p2 on that of body 2 (up to rounding).
//
// CONVENTIONS.  normal_W unit, from body 1 to body 2; distance > 0 apart,
// < 0 overlapping (penetration depth = −distance, as ScGeom.penetrationDepth);
// point_W = (p1 + p2)/2.  All computations use d = c2 − c1 (coordinates
// relative to body 1's centre), so large translations cost only the rounding
// of d.  residual = |P (p2 − p1)| [m], the tangential mismatch of the contact
// points (0 exactly at the common normal); converged means
// residual ≤ tolerance · Lref, Lref = smallest semi-axis of the pair, or (flat or
// degenerate maxima, where the normal is ill-determined but the depth is not) the
// Newton model's predicted increase ½ bᵀA⁻¹b of g is ≤ tolerance² · Lref.
// Normal-angle error ≈ residual / λmin(A); depth error ≈ residual²/(2 λmin(A)).
// CENTRES COINCIDE (|d| ≤ coincidentCentreTolerance·Lref): g(n) = g(−n), the
// result is the minimum push-out (direction minimising h1 + h2), the sign of the
// normal is chosen so that its largest-magnitude component is positive, and
// status = Degenerate (the values are still valid).
// INVALID INPUT (non-finite numbers, semi-axis ≤ 0): status = Degenerate,
// distance = NaN.
//
// KNOWN FAILURE MODES.  In deep overlaps of very elongated bodies (depth larger
// than the sum of the tip curvature radii, e.g. two 1:20 needles tip to tip
// overlapping by more than c²/a·2) problem (1) has several local maxima; a warm
// start follows the local one (continuity in time) and a cold start finds the
// global one only if one of the seeds lies in its basin (restarts help; the
// sign is certified, see above).  Axisymmetric tip-to-tip overlaps deeper than
// the tip radii have a ring of maxima (normal not unique, depth unique).  The
// Fast preset stops after one step and flags IterationCap when not converged.
// Measured accuracy and cost: doc/kernel.md.
// No heap allocation and no static mutable state on any path (OpenMP safe).
#pragma once

#include "Geometry.hpp"
#include "Overlap.hpp" // perramWertheim: the certificate of a deep overlap (contactCore)

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string_view>

namespace ellipack {
namespace kernel {

enum class Accuracy { Fast, Balanced, Exact };

/// Preset names, as the YADE functors' `accuracy` attribute takes them: the one table the
/// functors parse with and that Python reads (ellipack._ellipack.ACCURACIES).
/// Accuracy::Fast is not among them: per contact it is cheaper (doc/kernel.md), but in a
/// scene it saved 8 % of the instructions of a step, not the 1.3× a preset called "fast"
/// must deliver, at 1e4× Balanced's depth error (doc/performance.md); a scene can still
/// loosen Balanced with the functors' tolerance and maxIterations.
struct AccuracyName {
	const char* name;
	Accuracy    value;
};
inline constexpr AccuracyName accuracyNames[] = { { "balanced", Accuracy::Balanced }, { "exact", Accuracy::Exact } };
/// The preset the functors (EllipsoidIGeomFunctor::accuracy) and ellipack.contact default to;
/// exported as ellipack._ellipack.DEFAULT_ACCURACY, against which Python's table of defaults
/// (ellipack.core.defaults.ACCURACY) is tested.
inline constexpr const char* defaultAccuracy = "balanced";

namespace detail {
	constexpr bool isAccuracyName(std::string_view name)
	{
		for (const AccuracyName& x : accuracyNames)
			if (name == x.name) return true;
		return false;
	}
} // namespace detail
static_assert(detail::isAccuracyName(defaultAccuracy), "defaultAccuracy must be one of accuracyNames");

/// The preset called `name` (accuracyNames); false if there is none.
inline bool parseAccuracy(std::string_view name, Accuracy& a)
{
	for (const AccuracyName& x : accuracyNames)
		if (name == x.name) {
			a = x.value;
			return true;
		}
	return false;
}

enum class ContactStatus {
	Converged,    ///< residual ≤ tolerance·Lref (a local maximum of (1), the global one when apart)
	Separated,    ///< proven apart by more than separationMargin (bounding spheres or an iterate); values are a lower bound
	IterationCap, ///< maxIterations reached or line search stalled before convergence; values = best iterate (bounded)
	Degenerate    ///< centres coincide (values valid, normal sign by convention) or invalid input (distance NaN)
};

template <class T> struct ContactOptions {
	/// Convergence: residual |P(p2−p1)| ≤ tolerance · Lref, Lref = smallest semi-axis, or the
	/// Newton model's predicted increase of g ≤ tolerance² · Lref (flat / degenerate maxima) [-].
	T tolerance = T(1e-6);
	/// Newton steps allowed (a saddle escape counts as one).
	int maxIterations = 20;
	/// Newton steps allowed from a cold start (no warm normal) if larger than maxIterations.
	int maxIterationsCold = 0;
	/// Early exit: stop as soon as a lower bound of the distance exceeds this [m].
	/// 0 = stop as soon as the pair is proven apart; +inf = always converge.
	T separationMargin = T(0);
	/// Extra Newton runs from further cold-start seeds when the pair overlaps deeply (non-convex case).
	int restarts = 2;
	/// Restarts only if the depth exceeds this · (ρmin1 + ρmin2), ρmin = s_min²/s_max the smallest
	/// curvature radius of each body (for depths below ρmin1 + ρmin2, A of eq. (3) is positive
	/// definite wherever g is at least the value found, so a better maximum is unlikely) [-].
	T restartDepthRatio = T(0.5);
	/// Largest tangent-plane step per iteration [rad].
	T trustRadius = T(0.6);
	/// Reuse the curvature part of A (chord Newton) after a step smaller than this [rad]; 0: never.
	T chordAngle = T(1e-2);
	/// Halvings of the step in the line search before giving up.
	int maxBacktracks = 30;
	/// Levenberg floor: smallest eigenvalue of A kept ≥ this · max(|λmax(A)|, Lref) [-].
	T minCurvatureRatio = T(1e-10);
	/// |c2 − c1| ≤ this · Lref counts as coincident centres [-].
	T coincidentCentreTolerance = T(1e-12);
	/// Deep overlap (depth > restartDepthRatio·(ρmin1+ρmin2)): certify the sign with the exact
	/// Perram–Wertheim test and, if the pair is in fact apart or touching, restart from the
	/// Perram–Wertheim normal C(λ*)⁻¹d (Overlap.hpp).  A negative distance is then never
	/// reported for a pair that does not overlap.
	bool certifyOverlap = true;

	static ContactOptions preset(Accuracy a)
	{
		ContactOptions o;
		switch (a) {
			case Accuracy::Fast:
				o.tolerance         = T(1e-4);
				o.maxIterations     = 1;
				o.maxIterationsCold = 6;
				o.restarts          = 0;
				o.certifyOverlap    = false;
				break;
			case Accuracy::Balanced:
				o.tolerance     = T(1e-6);
				o.maxIterations = 20;
				o.restarts      = 2;
				break;
			case Accuracy::Exact:
				o.tolerance     = T(1e-12);
				o.maxIterations = 60;
				o.restarts      = 4;
				o.chordAngle    = T(0); // full Newton: quadratic convergence to rounding
				break;
		}
		return o;
	}
};

template <class T> struct ContactResult {
	ContactStatus status = ContactStatus::Degenerate;
	Vec3<T>       normal_W; ///< unit, from body 1 to body 2
	Vec3<T>       p1_W;     ///< point on body 1's surface
	Vec3<T>       p2_W;     ///< point on body 2's surface
	Vec3<T>       point_W;  ///< (p1 + p2)/2
	T             distance;  ///< signed: > 0 apart, < 0 overlapping [m]
	int           iterations = 0;
	T             residual;  ///< |P(p2 − p1)| at the returned normal [m]
	/// Support distances at the returned normal: of body 1 along n and of body 2 along −n, from
	/// their centres (h = |(p − c)·n|, the radius for a sphere; the ScGeom radii) [m]. h1 = 0 for
	/// a plane, triangle or box.
	T h1, h2;
	/// true if distance < 0 (overlap), whatever the status.
	bool overlapping() const { return distance < T(0); }
	/// Penetration depth, −distance [m].
	T penetrationDepth() const { return -distance; }
};

/// g(n) = n·d − h1 − h2 of eq. (1) for a unit direction n, d = c2 − c1, h1 and h2 the support
/// distances of body 1 along n and of body 2 along −n: a lower bound of the signed distance
/// for every n, so g(n) > 0 proves the bodies apart [m]. The test of every pre-filter
/// (bounding spheres: n = d̂, h = bounding radii; a kept separating normal).
template <class T> inline T distanceLowerBound(const Vec3<T>& n, const Vec3<T>& d, T h1, T h2) { return dot3(n, d) - h1 - h2; }

namespace detail {

	template <class T> struct Iterate {
		Vec3<T>        n;    // unit normal
		T              g;    // g(n)
		SupportData<T> s1;   // body 1 at +n
		SupportData<T> s2;   // body 2 at +n (its support point is c2 − s2.x)
		Vec3<T>        grad; // ∇g = d − x1 − x2 = p2 − p1
	};

	// Problem (1) for two ellipsoids, or a point (body 1, h1 ≡ 0) and an ellipsoid.
	template <class T> struct PairProblem {
		Vec3<T> d;        // c2 − c1
		const Mat3<T>* M1p = nullptr; // shape matrices, not owned (M1 unused if point1)
		const Mat3<T>* M2p = nullptr;
		const Mat3<T>& M1() const { return *M1p; }
		const Mat3<T>& M2() const { return *M2p; }
		bool    point1 = false;
		T       scale;    // |d| + sizes: magnitude of the terms of g, for the rounding slack

		void eval(const Vec3<T>& n, Iterate<T>& it) const
		{
			it.n  = n;
			it.s2 = evalSupport(*M2p, n);
			if (point1) {
				it.s1.h  = T(0);
				it.s1.ih = T(0);
				it.s1.x.setZero();
			} else
				it.s1 = evalSupport(*M1p, n);
			it.g = distanceLowerBound(n, d, it.s1.h, it.s2.h);
			for (int i = 0; i < 3; ++i) it.grad[i] = d[i] - it.s1.x[i] - it.s2.x[i];
		}
		// A of eq. (3) without the g I term: tangent projection of ∇²h1 + ∇²h2.
		void tangentHessian(const Iterate<T>& it, const Vec3<T>& t1, const Vec3<T>& t2, T& a11, T& a12, T& a22) const
		{
			a11 = a12 = a22 = T(0);
			addTangentHessianTrace(*M2p, tr2, it.s2, t1, t2, a11, a12, a22);
			if (!point1) addTangentHessianTrace(*M1p, tr1, it.s1, t1, t2, a11, a12, a22);
		}
		T tr1 = T(0), tr2 = T(0); // traces of M1, M2 (= Σ s_i²)
		T rhoMinSum = T(0); // ρmin1 + ρmin2 (smallest curvature radii, s_min²/s_max): A ⪰ (rhoMinSum + g) I
	};

	template <class T> inline T roundingSlack(T scale) { return T(16) * std::numeric_limits<T>::epsilon() * scale; }

	template <class T> struct MaximiseOut {
		int  iterations = 0;
		bool converged  = false;
		bool separated  = false;
		T    residual   = -1; // |P ∇g| at the returned iterate if computed (< 0: not)
	};

	// |P ∇g| = |P (p2 − p1)|, the tangential mismatch of the contact points; gt = P ∇g
	template <class T> inline T tangentialResidual(const Iterate<T>& it, Vec3<T>& gt)
	{
		using std::sqrt;
		const T gn = dot3(it.n, it.grad);
		gt         = Vec3<T>(it.grad[0] - gn * it.n[0], it.grad[1] - gn * it.n[1], it.grad[2] - gn * it.n[2]);
		return sqrtNoErrno(dot3(gt, gt));
	}
	template <class T> inline T tangentialResidual(const Iterate<T>& it)
	{
		Vec3<T> gt;
		return tangentialResidual(it, gt);
	}

	// The result of an iterate (centres c1, c2).
	template <class T>
	inline ContactResult<T> makeResult(ContactStatus status, const Iterate<T>& cur, const Vec3<T>& c1, const Vec3<T>& c2, int iterations, T residual)
	{
		ContactResult<T> r;
		r.status     = status;
		r.normal_W   = cur.n;
		r.p1_W       = c1 + cur.s1.x;
		r.p2_W       = c2 - cur.s2.x;
		r.point_W    = T(0.5) * (r.p1_W + r.p2_W);
		r.distance   = cur.g;
		r.iterations = iterations;
		r.residual   = residual;
		r.h1         = cur.s1.h;
		r.h2         = cur.s2.h;
		return r;
	}

	// Safeguarded tangent-plane Newton ascent of g on the unit sphere, eqs. (2)-(3).
	template <class T>
	// (res0, gt0: the residual and tangential gradient of the given iterate if the caller has them)
	MaximiseOut<T> maximise(const PairProblem<T>& P, Iterate<T>& cur, const ContactOptions<T>& opt, T Lref, int iterBudget, T res0 = T(-1),
	                        const Vec3<T>& gt0 = Vec3<T>::Zero())
	{
		using std::abs;
		using std::max;
		using std::sqrt;
		MaximiseOut<T> out;
		const T     tolAbs = opt.tolerance * Lref;
		const T     slack  = roundingSlack(P.scale);
		int         escapes = 0;
		Iterate<T>  trial;
		Vec3<T>     t1 = Vec3<T>::Zero(), t2 = Vec3<T>::Zero(); // set before use (haveA); zeroed for -Wmaybe-uninitialized
		T           h11 = 0, h12 = 0, h22 = 0, lastStep2 = T(1); // squared length of the last step
		bool        haveA = false;
		for (;;) {
			out.residual = T(-1);
			if (cur.g > opt.separationMargin) {
				out.separated = true;
				return out;
			}
			Vec3<T> gt;
			T       res;
			if (res0 >= T(0)) { // the caller's, for the first iterate
				res  = res0;
				gt   = gt0;
				res0 = T(-1);
			} else
				res = tangentialResidual(cur, gt);
			out.residual      = res;
			// Converged with A provably positive definite (apart, or depth < ρmin1 + ρmin2): done.
			if (res <= tolAbs && (cur.g >= T(0) || -cur.g < P.rhoMinSum)) {
				out.converged = true;
				return out;
			}
			if (out.iterations >= iterBudget && res > tolAbs) return out; // budget spent: skip the Hessian
			// Chord step: after a small step the curvature part of A (and the basis) is reused.
			if (!(haveA && lastStep2 < opt.chordAngle * opt.chordAngle)) {
				tangentBasis(cur.n, t1, t2);
				P.tangentHessian(cur, t1, t2, h11, h12, h22);
				haveA = true;
			}
			T a = h11 + cur.g, b = h12, c = h22 + cur.g;
			const T       m = T(0.5) * (a + c), r = sqrtNoErrno(T(0.25) * (a - c) * (a - c) + b * b);
			const T       lmin = m - r, lmax = m + r;
			const T       floorA = opt.minCurvatureRatio * max(abs(lmax), Lref);
			// Newton model's predicted increase of g, 1/2 b^T A^-1 b (A positive definite only)
			const T r1 = dot3(t1, gt), r2 = dot3(t2, gt);
			// (gain ≤ tol, written without the division: detA > 0 when lmin > 0)
			const bool gainSmall = lmin > T(0) && T(0.5) * (c * r1 * r1 - T(2) * b * r1 * r2 + a * r2 * r2) <= tolAbs * opt.tolerance * (a * c - b * b);
			if (res <= tolAbs || gainSmall) {
				if (lmin >= -floorA || escapes >= 2 || out.iterations >= iterBudget) {
					out.converged = true;
					return out;
				}
				// Saddle / minimum of g on the sphere: step along the negative-curvature direction.
				++escapes;
				Vec2<T> v = (abs(a - lmin) > abs(c - lmin)) ? Vec2<T>(b, lmin - a) : Vec2<T>(lmin - c, b);
				if (v.norm() == T(0)) v = Vec2<T>(T(1), T(0));
				v.normalize();
				const Vec3<T> w       = v[0] * t1 + v[1] * t2;
				bool          escaped = false;
				T             th      = opt.trustRadius;
				for (int k = 0; k < opt.maxBacktracks && !escaped; ++k, th *= T(0.5))
					for (int sgn = -1; sgn <= 1 && !escaped; sgn += 2) {
						P.eval((cur.n + T(sgn) * th * w).normalized(), trial);
						if (trial.g > cur.g + slack) {
							cur          = trial;
							escaped      = true;
							haveA        = false;
							out.residual = T(-1);
						}
					}
				++out.iterations;
				if (!escaped) {
					out.converged = true;
					return out;
				}
				continue;
			}
			if (out.iterations >= iterBudget) return out;
			const T       shift = (lmin < floorA) ? floorA - lmin : T(0);
			const T       as = a + shift, cs = c + shift;
			const T       idet = T(1) / (as * cs - b * b);
			Vec2<T>       u((cs * r1 - b * r2) * idet, (as * r2 - b * r1) * idet);
			T             un2 = u.squaredNorm();
			if (!(un2 <= opt.trustRadius * opt.trustRadius)) { // also catches NaN
				u *= opt.trustRadius / sqrtNoErrno(un2);
				un2 = opt.trustRadius * opt.trustRadius;
			}
			if (!u.allFinite()) u = Vec2<T>(r1, r2) * (opt.trustRadius / max(res, std::numeric_limits<T>::min()));
			T    step     = T(1);
			bool accepted = false;
			for (int k = 0; k < opt.maxBacktracks; ++k, step *= T(0.5)) {
				const T u0 = step * u[0], u1 = step * u[1];
				const Vec3<T> nt(cur.n[0] + u0 * t1[0] + u1 * t2[0], cur.n[1] + u0 * t1[1] + u1 * t2[1], cur.n[2] + u0 * t1[2] + u1 * t2[2]);
				const T       im = T(1) / sqrtNoErrno(dot3(nt, nt));
				P.eval(Vec3<T>(nt[0] * im, nt[1] * im, nt[2] * im), trial);
				if (trial.g >= cur.g - slack) {
					accepted  = true;
					lastStep2 = step * step * un2;
					break;
				}
			}
			++out.iterations;
			if (!accepted) return out; // stalled at the rounding floor: not converged
			cur = trial;
		}
	}

	template <class T> inline bool validEllipsoid(const Ellipsoid<T>& e)
	{
		using std::isfinite;
		// one sum: any NaN or Inf among the 15 numbers makes it non-finite
		const T sum = e.c_W[0] + e.c_W[1] + e.c_W[2] + e.s[0] + e.s[1] + e.s[2] + e.R_WB.sum();
		return isfinite(sum) && e.s[0] > T(0) && e.s[1] > T(0) && e.s[2] > T(0);
	}

	template <class T> inline Vec3<T> signConvention(const Vec3<T>& n)
	{
		int k;
		n.cwiseAbs().maxCoeff(&k);
		return n[k] < T(0) ? Vec3<T>(-n) : n;
	}

	// Cold-start seed directions (unit), at most 12.
	template <class T> struct Seeds {
		std::array<Vec3<T>, 12> n;
		std::array<T, 12>       g;
		int                     count = 0;
		void add(const Vec3<T>& v)
		{
			const T nn = v.norm();
			if (!(nn > T(0)) || !v.allFinite()) return;
			n[count++] = v / nn;
		}
	};

	template <class T>
	void ellipsoidSeeds(const PairProblem<T>& P, const Ellipsoid<T>& e1, const Ellipsoid<T>& e2, bool withAxes, Seeds<T>& S)
	{
		const Vec3<T>& d = P.d;
		if (!withAxes) {
			S.add(d);
			// Exact normal when both ellipsoids share their axes: Minkowski sum is the ellipsoid N1+N2.
			const Mat3<T> K  = shapeMatrixSqrt(e1) + shapeMatrixSqrt(e2);
			const Mat3<T> Ki = K.inverse();
			S.add(Ki * (Ki * d));
			// Perram–Wertheim normal C(λ)⁻¹d, C = (1−λ)M1 + λM2, at the sphere-exact λ = h1/(h1+h2)
			{
				const Vec3<T> u  = d.normalized();
				const T       h1 = evalSupport(P.M1(), u).h, h2 = evalSupport(P.M2(), u).h, lam = h1 / (h1 + h2);
				const Mat3<T> C  = (T(1) - lam) * P.M1() + lam * P.M2();
				S.add(C.inverse() * d);
			}
			S.add(e1.R_WB * (e1.R_WB.transpose() * d).cwiseQuotient(e1.s.cwiseProduct(e1.s)));
			S.add(e2.R_WB * (e2.R_WB.transpose() * d).cwiseQuotient(e2.s.cwiseProduct(e2.s)));
		} else {
			for (int k = 0; k < 3; ++k) {
				const Vec3<T> a1 = e1.R_WB.col(k), a2 = e2.R_WB.col(k);
				S.add(a1.dot(d) < T(0) ? Vec3<T>(-a1) : a1);
				S.add(a2.dot(d) < T(0) ? Vec3<T>(-a2) : a2);
			}
		}
	}

	template <class T> ContactResult<T> invalidResult()
	{
		ContactResult<T> r;
		const T          nan = std::numeric_limits<T>::quiet_NaN();
		r.status             = ContactStatus::Degenerate;
		r.normal_W           = Vec3<T>(T(1), T(0), T(0));
		r.p1_W = r.p2_W = r.point_W = Vec3<T>::Constant(nan);
		r.distance                  = nan;
		r.residual                  = nan;
		r.h1 = r.h2                 = nan;
		return r;
	}

} // namespace detail

namespace detail {
	template <class T>
	ContactResult<T> contactCore(const Vec3<T>& c1, const PreparedEllipsoid<T>& q1, const Vec3<T>& c2, const PreparedEllipsoid<T>& q2,
	                             const ContactOptions<T>& opt, const Vec3<T>* warmNormal_W);
} // namespace detail

/// Two spheres (centres, radii): closed form, the maximiser of (1) is the centre line. Status
/// Separated beyond opt.separationMargin, Degenerate for coincident centres (normal +x).
template <class T> ContactResult<T> contactSphereSphere(const Vec3<T>& c1, T r1, const Vec3<T>& c2, T r2, const ContactOptions<T>& opt);

/// Signed distance / common normal of two prepared ellipsoids with centres c1, c2 (see the
/// header comment). Two spheres (PreparedEllipsoid::sphere) get the closed form, no Newton step.
template <class T>
ContactResult<T> contactEllipsoidEllipsoid(const Vec3<T>& c1_W, const PreparedEllipsoid<T>& q1, const Vec3<T>& c2_W, const PreparedEllipsoid<T>& q2,
                                           const ContactOptions<T>& opt, const Vec3<T>* warmNormal_W = nullptr)
{
	using std::isfinite;
	if (!q1.valid || !q2.valid || !isfinite(c1_W[0] + c1_W[1] + c1_W[2] + c2_W[0] + c2_W[1] + c2_W[2])) return detail::invalidResult<T>();
	if (q1.sphere && q2.sphere) return contactSphereSphere(c1_W, q1.s[0], c2_W, q2.s[0], opt);
	return detail::contactCore(c1_W, q1, c2_W, q2, opt, warmNormal_W);
}

/// Signed distance / common normal of two ellipsoids (see the header comment).
template <class T>
ContactResult<T> contactEllipsoidEllipsoid(
        const Ellipsoid<T>& e1, const Ellipsoid<T>& e2, const ContactOptions<T>& opt, const Vec3<T>* warmNormal_W = nullptr)
{
	return contactEllipsoidEllipsoid(e1.c_W, prepare(e1), e2.c_W, prepare(e2), opt, warmNormal_W);
}

template <class T> ContactResult<T> contactSphereSphere(const Vec3<T>& c1, T r1, const Vec3<T>& c2, T r2, const ContactOptions<T>& opt)
{
	const Vec3<T> d  = c2 - c1;
	const T       dn = d.norm();
	ContactResult<T> r;
	if (!(dn > opt.coincidentCentreTolerance * std::min(r1, r2))) { // coincident: any normal; the sign convention's
		r.status   = ContactStatus::Degenerate;
		r.normal_W = Vec3<T>(T(1), T(0), T(0));
	} else {
		r.normal_W = d / dn;
		r.status   = (dn - r1 - r2 > opt.separationMargin) ? ContactStatus::Separated : ContactStatus::Converged;
	}
	r.distance   = dn - r1 - r2;
	r.p1_W       = c1 + r1 * r.normal_W;
	r.p2_W       = c2 - r2 * r.normal_W;
	r.point_W    = T(0.5) * (r.p1_W + r.p2_W);
	r.iterations = 0;
	r.residual   = T(0);
	r.h1         = r1;
	r.h2         = r2;
	return r;
}

template <class T>
ContactResult<T> detail::contactCore(const Vec3<T>& c1, const PreparedEllipsoid<T>& q1, const Vec3<T>& c2, const PreparedEllipsoid<T>& q2,
                                     const ContactOptions<T>& opt, const Vec3<T>* warmNormal_W)
{
	using std::sqrt;
	detail::PairProblem<T> P;
	P.d              = c2 - c1;
	P.M1p            = &q1.M_W;
	P.M2p            = &q2.M_W;
	P.tr1            = q1.trace;
	P.tr2            = q2.trace;
	const T R1       = q1.sMax, R2 = q2.sMax;
	const T Lref     = std::min(q1.sMin, q2.sMin);
	const T dn       = P.d.norm();
	P.scale          = dn + R1 + R2;
	P.rhoMinSum      = q1.rhoMin + q2.rhoMin;
	const bool coinc = !(dn > opt.coincidentCentreTolerance * Lref);

	detail::Iterate<T>    cur;
	detail::MaximiseOut<T> mo;
	bool                  cold = true;
	detail::Seeds<T>      S;
	ContactStatus         status;
	const T    warm2     = warmNormal_W ? warmNormal_W->squaredNorm() : T(0);
	const bool hasWarm   = warm2 > T(0) && warm2 < std::numeric_limits<T>::infinity(); // finite, non-zero
	bool       proveApart = !coinc && dn - R1 - R2 > opt.separationMargin; // bounding spheres apart: g(d̂) ≥ |d| − R1 − R2
	if (!coinc && (proveApart || !hasWarm)) {
		// Cold start: the centre line first. g(d̂) is a lower bound of the distance (1), so
		// g(d̂) > margin proves the pair apart for the price of two support evaluations,
		// which is the common case of a collider candidate (no seeds, no Newton step).
		P.eval(P.d / dn, cur);
		proveApart = proveApart || cur.g > opt.separationMargin;
	}
	T       warmRes = T(-1);          // residual of the warm start, if computed
	Vec3<T> warmGt  = Vec3<T>::Zero(); // and its tangential gradient (read only when warmRes >= 0)
	if (proveApart) {
		mo.separated = true;
	} else {
		if (hasWarm) {
			cold = false;
			const T iw = T(1) / sqrtNoErrno(warm2);
			P.eval(Vec3<T>((*warmNormal_W)[0] * iw, (*warmNormal_W)[1] * iw, (*warmNormal_W)[2] * iw), cur);
			if (!coinc && warmNormal_W->dot(P.d) <= T(0)) { // implausible warm normal: try the centre line
				detail::Iterate<T> alt;
				P.eval(P.d / dn, alt);
				if (alt.g > cur.g) cur = alt;
			}
			// A warm start that already passes maximise()'s first convergence test needs no Newton
			// step (a settled contact): the same test here, without the call.
			if (!coinc && !(cur.g > opt.separationMargin)) {
				warmRes = detail::tangentialResidual(cur, warmGt);
				if (warmRes <= opt.tolerance * Lref && (cur.g >= T(0) || -cur.g < P.rhoMinSum)
				    && !(opt.certifyOverlap && cur.g < T(0) && -cur.g > opt.restartDepthRatio * P.rhoMinSum))
					return detail::makeResult(ContactStatus::Converged, cur, c1, c2, 0, warmRes);
			}
		} else {
			const Ellipsoid<T> e1 { c1, q1.R_WB, q1.s }, e2 { c2, q2.R_WB, q2.s };
			if (!coinc) detail::ellipsoidSeeds(P, e1, e2, false, S);
			int first = S.count;
			detail::Iterate<T> tmp;
			T best = -std::numeric_limits<T>::infinity();
			for (int i = 0; i < S.count; ++i) {
				P.eval(S.n[i], tmp);
				S.g[i] = tmp.g;
				if (tmp.g > best) { best = tmp.g; cur = tmp; }
			}
			if (coinc || best < T(0)) { // overlapping: add the principal axes
				detail::ellipsoidSeeds(P, e1, e2, true, S);
				for (int i = first; i < S.count; ++i) {
					P.eval(S.n[i], tmp);
					S.g[i] = tmp.g;
					if (tmp.g > best) { best = tmp.g; cur = tmp; }
				}
			}
		}
		const int budget = cold ? std::max(opt.maxIterations, opt.maxIterationsCold) : opt.maxIterations;
		mo               = detail::maximise(P, cur, opt, Lref, budget, warmRes, warmGt);
		if (cold && !mo.separated && -cur.g > opt.restartDepthRatio * P.rhoMinSum && opt.restarts > 0) {
			// Non-convex case: further runs from the best remaining distinct seeds.
			std::array<Vec3<T>, 12> used;
			int                    nUsed = 0;
			used[nUsed++]                = cur.n;
			for (int r = 0; r < opt.restarts; ++r) {
				int bi = -1;
				for (int i = 0; i < S.count; ++i) {
					bool dup = false;
					for (int j = 0; j < nUsed; ++j)
						if (S.n[i].dot(used[j]) > T(0.98)) dup = true;
					if (!dup && (bi < 0 || S.g[i] > S.g[bi])) bi = i;
				}
				if (bi < 0) break;
				detail::Iterate<T> alt;
				P.eval(S.n[bi], alt);
				used[nUsed++] = S.n[bi];
				S.g[bi]       = -std::numeric_limits<T>::infinity();
				detail::MaximiseOut<T> mo2 = detail::maximise(P, alt, opt, Lref, budget);
				mo.iterations += mo2.iterations;
				used[nUsed++] = alt.n;
				if (alt.g > cur.g) {
					cur          = alt;
					mo.converged = mo2.converged;
					mo.separated = mo2.separated;
					mo.residual  = mo2.residual;
				}
				if (nUsed + 2 > 12) break;
			}
		}
	}
	if (opt.certifyOverlap && !mo.separated && !coinc && cur.g < T(0) && -cur.g > opt.restartDepthRatio * P.rhoMinSum) {
		const ContactFunctionResult<T> pw = perramWertheim(Ellipsoid<T> { c1, q1.R_WB, q1.s }, Ellipsoid<T> { c2, q2.R_WB, q2.s }, false, 60);
		if (!pw.overlap) { // the maximum found is a local one: restart from the Perram–Wertheim normal
			const Mat3<T>      C = (T(1) - pw.lambda) * P.M1() + pw.lambda * P.M2();
			detail::Iterate<T> alt;
			P.eval((C.inverse() * P.d).normalized(), alt);
			const int                 budget = std::max(opt.maxIterations, opt.maxIterationsCold);
			const detail::MaximiseOut<T> mo2 = detail::maximise(P, alt, opt, Lref, budget);
			mo.iterations += mo2.iterations;
			if (alt.g > cur.g) {
				cur          = alt;
				mo.converged = mo2.converged;
				mo.separated = mo2.separated;
				mo.residual  = mo2.residual;
			}
		}
	}
	if (mo.separated) status = ContactStatus::Separated;
	else if (coinc) status = ContactStatus::Degenerate;
	else status = mo.converged ? ContactStatus::Converged : ContactStatus::IterationCap;
	if (coinc && dn == T(0)) {
		const Vec3<T> n2 = detail::signConvention(cur.n);
		if (n2.dot(cur.n) < T(0)) {
			P.eval(n2, cur);
			mo.residual = T(-1);
		}
	}
	// the solver's last residual if it was computed at the returned iterate
	return detail::makeResult(status, cur, c1, c2, mo.iterations,
	                          (mo.residual >= T(0) && !mo.separated) ? mo.residual : detail::tangentialResidual(cur));
}

/// Sphere (body 1, centre c_W, radius) – prepared ellipsoid (centre cE_W): the general solver
/// with equal axes for the sphere.
template <class T>
ContactResult<T> contactSphereEllipsoid(const Vec3<T>& c_W, T radius, const Vec3<T>& cE_W, const PreparedEllipsoid<T>& q, const ContactOptions<T>& opt,
                                        const Vec3<T>* warmNormal_W = nullptr)
{
	return contactEllipsoidEllipsoid(c_W, prepare(Mat3<T>(Mat3<T>::Identity()), Vec3<T>(Vec3<T>::Constant(radius))), cE_W, q, opt, warmNormal_W);
}

/// Sphere (body 1) – ellipsoid.
template <class T>
ContactResult<T> contactSphereEllipsoid(
        const detail::NoDeduce<Vec3<T>>& c_W, detail::NoDeduce<T> radius, const Ellipsoid<T>& e, const ContactOptions<T>& opt, const Vec3<T>* warmNormal_W = nullptr)
{
	return contactSphereEllipsoid(Vec3<T>(c_W), T(radius), e.c_W, prepare(e), opt, warmNormal_W);
}

/// Plane (body 1, half-space behind the plane) – prepared ellipsoid (centre c_W), closed form.
/// planeNormal_W: unit, pointing to the side where the ellipsoid is; normal_W = planeNormal_W.
template <class T>
ContactResult<T> contactPlaneEllipsoid(const Vec3<T>& planePoint_W, const Vec3<T>& planeNormal_W, const Vec3<T>& c_W, const PreparedEllipsoid<T>& q)
{
	if (!q.valid || !c_W.allFinite() || !planePoint_W.allFinite() || !planeNormal_W.allFinite()) return detail::invalidResult<T>();
	const Vec3<T>        n  = planeNormal_W.normalized();
	const SupportData<T> sd = evalSupport(q.M_W, n);
	ContactResult<T>     r;
	r.status     = ContactStatus::Converged;
	r.normal_W   = n;
	r.distance   = n.dot(c_W - planePoint_W) - sd.h;
	r.p2_W       = c_W - sd.x;
	r.p1_W       = r.p2_W - r.distance * n;
	r.point_W    = T(0.5) * (r.p1_W + r.p2_W);
	r.iterations = 0;
	r.residual   = T(0);
	r.h1         = T(0);
	r.h2         = sd.h;
	return r;
}

/// Plane (body 1) – ellipsoid, closed form (see above).
template <class T> ContactResult<T> contactPlaneEllipsoid(const detail::NoDeduce<Vec3<T>>& planePoint_W, const detail::NoDeduce<Vec3<T>>& planeNormal_W, const Ellipsoid<T>& e)
{
	return contactPlaneEllipsoid(Vec3<T>(planePoint_W), Vec3<T>(planeNormal_W), e.c_W, prepare(e));
}

} // namespace kernel
} // namespace ellipack
