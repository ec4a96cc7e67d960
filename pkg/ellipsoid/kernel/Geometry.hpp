// ellipack — framework-free ellipsoid geometry (Eigen + std only).
//
// An ellipsoid E = { x : (x-c)^T A (x-c) <= 1 },  A = R S^-2 R^T,
// with centre c_W, rotation R_WB (body -> world, columns = body axes in world)
// and semi-axes s = (a, b, c) along the body axes.
//
// Everything the contact routines need is expressed through ONE object, the
// world-frame "shape matrix" M_W = R S^2 R^T (= A^-1).  Support function about
// the centre, its gradient (= support offset) and Hessian (doc/design.md §3):
//     h(n)      = sqrt(n^T M n)                      (1-homogeneous, convex)
//     ∇h(n)     = x(n) = M n / h(n)                  (support point - centre)
//     ∇²h(n)    = (M - x x^T) / h(n)                 (H n = 0: rank 2)
// Restricted to the tangent plane of a unit n, ∇²h is the tensor of principal
// radii of curvature at the surface point with outward normal n; this is how
// principalCurvatureRadii() is computed (same code as the contact solver).
//
// Conventions: frames in names (_W world, _B body); lengths in metres; n need
// not be unit for h and x (homogeneity), but must be non-zero.
#pragma once

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ellipack {
namespace kernel {

template <class T> using Vec3 = Eigen::Matrix<T, 3, 1>;
template <class T> using Vec2 = Eigen::Matrix<T, 2, 1>;
template <class T> using Mat3 = Eigen::Matrix<T, 3, 3>;
template <class T> using Mat2 = Eigen::Matrix<T, 2, 2>;

namespace detail {
	template <class X> struct NoDeduceImpl { using type = X; };
	/// Parameter type excluded from template deduction (so Eigen expressions convert).
	template <class X> using NoDeduce = typename NoDeduceImpl<X>::type;
} // namespace detail

template <class T> struct Ellipsoid {
	Vec3<T> c_W;  ///< centre, world frame [m]
	Mat3<T> R_WB; ///< rotation body -> world (columns = body axes in world)
	Vec3<T> s;    ///< semi-axes along body x, y, z [m], all > 0
};

/// Value and gradient of the support function at one direction.
template <class T> struct SupportData {
	T       h;  ///< h(n) = sqrt(n^T M n) [m·|n|]
	T       ih; ///< 1 / h (the Hessian needs it again)
	Vec3<T> x;  ///< ∇h(n) = M n / h: support point minus centre [m]
};

/// World-frame shape matrix M_W = R S^2 R^T (symmetric positive definite).
template <class T> inline Mat3<T> shapeMatrix(const Mat3<T>& R, const Vec3<T>& s)
{
	// written out: Eigen's generic 3×3 products are not inlined at -O2 and dominate a warm solve
	const T        s0 = s[0] * s[0], s1 = s[1] * s[1], s2 = s[2] * s[2];
	const T        a0 = R(0, 0) * s0, b0 = R(0, 1) * s1, c0 = R(0, 2) * s2;
	const T        a1 = R(1, 0) * s0, b1 = R(1, 1) * s1, c1 = R(1, 2) * s2;
	const T        a2 = R(2, 0) * s0, b2 = R(2, 1) * s1, c2 = R(2, 2) * s2;
	const T        m00 = a0 * R(0, 0) + b0 * R(0, 1) + c0 * R(0, 2);
	const T        m01 = a0 * R(1, 0) + b0 * R(1, 1) + c0 * R(1, 2);
	const T        m02 = a0 * R(2, 0) + b0 * R(2, 1) + c0 * R(2, 2);
	const T        m11 = a1 * R(1, 0) + b1 * R(1, 1) + c1 * R(1, 2);
	const T        m12 = a1 * R(2, 0) + b1 * R(2, 1) + c1 * R(2, 2);
	const T        m22 = a2 * R(2, 0) + b2 * R(2, 1) + c2 * R(2, 2);
	Mat3<T>        M;
	M(0, 0) = m00;
	M(0, 1) = M(1, 0) = m01;
	M(0, 2) = M(2, 0) = m02;
	M(1, 1) = m11;
	M(1, 2) = M(2, 1) = m12;
	M(2, 2) = m22;
	return M;
}

/// Shape matrix of an ellipsoid.
template <class T> inline Mat3<T> shapeMatrix(const Ellipsoid<T>& e) { return shapeMatrix(e.R_WB, e.s); }

/// a·b written out (hot path; see shapeMatrix).
template <class T> inline T dot3(const Vec3<T>& a, const Vec3<T>& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// M v for a 3×3 matrix, written out (see shapeMatrix).
template <class T> inline Vec3<T> mul3(const Mat3<T>& M, const Vec3<T>& v)
{
	return Vec3<T>(M(0, 0) * v[0] + M(0, 1) * v[1] + M(0, 2) * v[2], M(1, 0) * v[0] + M(1, 1) * v[1] + M(1, 2) * v[2],
	               M(2, 0) * v[0] + M(2, 1) * v[1] + M(2, 2) * v[2]);
}

/// √x as std::sqrt gives it (IEEE, correctly rounded; the default NaN for x < 0, a NaN
/// propagated), without the errno branch GCC keeps around each std::sqrt unless built with
/// -fno-math-errno (test, branch and a zero register: 3 instructions per root). The roots of
/// the pre-filters, the support function and the Newton step use it.
template <class T> inline T sqrtNoErrno(T x)
{
	using std::sqrt;
	return sqrt(x);
}
#if defined(__SSE2__)
inline double sqrtNoErrno(double x)
{
	const __m128d v = _mm_set_sd(x);
	return _mm_cvtsd_f64(_mm_sqrt_sd(v, v)); // SQRTSD: the same correctly rounded root, no errno
}
#endif

/// Square root of the shape matrix, N_W = R S R^T (used for cold-start seeds).
template <class T> inline Mat3<T> shapeMatrixSqrt(const Ellipsoid<T>& e)
{
	return e.R_WB * e.s.asDiagonal() * e.R_WB.transpose();
}

/// Support distance h(n) = sqrt(nᵀ M n) for a precomputed shape matrix, without the gradient
/// (bitwise the h of evalSupport) [m·|n|]. The one formula every pre-filter uses.
template <class T> inline T supportDistance(const Mat3<T>& M_W, const Vec3<T>& n_W)
{
	using std::sqrt;
	return sqrtNoErrno(dot3(n_W, mul3(M_W, n_W)));
}

/// Support distances of two bodies along the same direction, h_i = sqrt(nᵀ M_i n), from the
/// symmetric quadratic form with the products of n's components shared (equal to
/// supportDistance up to rounding, with fewer operations): the separating-normal pre-filter.
template <class T> inline void supportDistances(const Mat3<T>& M1, const Mat3<T>& M2, const Vec3<T>& n, T& h1, T& h2)
{
	using std::sqrt;
	const T xx = n[0] * n[0], yy = n[1] * n[1], zz = n[2] * n[2];
	const T x2 = n[0] + n[0], xy = x2 * n[1], xz = x2 * n[2], yz = T(2) * n[1] * n[2];
	h1 = sqrtNoErrno(M1(0, 0) * xx + M1(1, 1) * yy + M1(2, 2) * zz + (M1(0, 1) * xy + M1(0, 2) * xz + M1(1, 2) * yz));
	h2 = sqrtNoErrno(M2(0, 0) * xx + M2(1, 1) * yy + M2(2, 2) * zz + (M2(0, 1) * xy + M2(0, 2) * xz + M2(1, 2) * yz));
}

/// Support function h and its gradient x = M n / h for a precomputed M.
template <class T> inline SupportData<T> evalSupport(const Mat3<T>& M_W, const Vec3<T>& n_W)
{
	using std::sqrt;
	const Vec3<T> Mn = mul3(M_W, n_W);
	const T       h  = sqrtNoErrno(dot3(n_W, Mn));
	const T       ih = T(1) / h;
	return SupportData<T> { h, ih, Vec3<T>(Mn[0] * ih, Mn[1] * ih, Mn[2] * ih) };
}

/// Hessian of h at the direction where `sd` was evaluated: (M - x x^T) / h.
template <class T> inline Mat3<T> supportHessian(const Mat3<T>& M_W, const SupportData<T>& sd)
{
	return (M_W - sd.x * sd.x.transpose()) * sd.ih;
}

/// Tangent-plane projection of the Hessian, tᵢᵀ ∇²h tⱼ for an orthonormal pair (t1, t2)
/// orthogonal to the direction of `sd`; accumulated into (a11, a12, a22).
template <class T>
inline void addTangentHessian(const Mat3<T>& M_W, const SupportData<T>& sd, const Vec3<T>& t1, const Vec3<T>& t2, T& a11, T& a12, T& a22)
{
	const Vec3<T> Mt1 = mul3(M_W, t1), Mt2 = mul3(M_W, t2);
	const T       x1 = dot3(sd.x, t1), x2 = dot3(sd.x, t2), ih = sd.ih;
	a11 += (dot3(t1, Mt1) - x1 * x1) * ih;
	a12 += (dot3(t1, Mt2) - x1 * x2) * ih;
	a22 += (dot3(t2, Mt2) - x2 * x2) * ih;
}

/// Same with one matrix-vector product: t1ᵀMt1 + t2ᵀMt2 = tr M − nᵀMn = Σ s_i² − h² for unit n.
template <class T>
inline void addTangentHessianTrace(const Mat3<T>& M_W, T traceM, const SupportData<T>& sd, const Vec3<T>& t1, const Vec3<T>& t2, T& a11,
                                   T& a12, T& a22)
{
	const Vec3<T> Mt1 = mul3(M_W, t1);
	const T       x1 = dot3(sd.x, t1), x2 = dot3(sd.x, t2), ih = sd.ih;
	const T       m11 = dot3(t1, Mt1), m12 = dot3(t2, Mt1), m22 = traceM - sd.h * sd.h - m11;
	a11 += (m11 - x1 * x1) * ih;
	a12 += (m12 - x1 * x2) * ih;
	a22 += (m22 - x2 * x2) * ih;
}

/// Support function about the centre, h(n_W) = sqrt(n^T R S^2 R^T n).
template <class T> inline T supportFunction(const Ellipsoid<T>& e, const Vec3<T>& n_W)
{
	return evalSupport(shapeMatrix(e), n_W).h;
}

/// Support point c + M n / h(n): the surface point with outward normal n.
template <class T> inline Vec3<T> supportPoint(const Ellipsoid<T>& e, const Vec3<T>& n_W)
{
	return e.c_W + evalSupport(shapeMatrix(e), n_W).x;
}

/// Gradient of h at n (= supportPoint - centre).
template <class T> inline Vec3<T> supportGradient(const Ellipsoid<T>& e, const Vec3<T>& n_W)
{
	return evalSupport(shapeMatrix(e), n_W).x;
}

/// Hessian of h at n.
template <class T> inline Mat3<T> supportHessian(const Ellipsoid<T>& e, const Vec3<T>& n_W)
{
	const Mat3<T> M = shapeMatrix(e);
	return supportHessian(M, evalSupport(M, n_W));
}

/// Half-extents of the world axis-aligned bounding box from the shape matrix: h(e_i) =
/// sqrt(M_ii) = sqrt(sum_j (R_ij s_j)^2) (exact: every face of the box touches the ellipsoid).
template <class T> inline Vec3<T> aabbHalfExtents(const Mat3<T>& M_W)
{
	using std::sqrt;
	return Vec3<T>(sqrtNoErrno(M_W(0, 0)), sqrtNoErrno(M_W(1, 1)), sqrtNoErrno(M_W(2, 2)));
}

/// Half-extents of the world axis-aligned bounding box of an ellipsoid.
template <class T> inline Vec3<T> aabbHalfExtents(const Ellipsoid<T>& e) { return aabbHalfExtents(shapeMatrix(e)); }

/// Radius of the smallest centred bounding sphere (largest semi-axis) [m].
template <class T> inline T boundingRadius(const Vec3<T>& s) { return std::max(s[0], std::max(s[1], s[2])); }
template <class T> inline T boundingRadius(const Ellipsoid<T>& e) { return boundingRadius(e.s); }

/// All semi-axes equal: the ellipsoid is a sphere (support distance s for every n, M = s² I).
template <class T> inline bool isSphere(const Vec3<T>& s) { return s[0] == s[1] && s[1] == s[2]; }

/// Per-body quantities of the contact solver that depend on the orientation and the
/// semi-axes only, not on the centre. Prepare each body once per time step and reuse it
/// for all its contacts (contactEllipsoidEllipsoid(c1, q1, c2, q2, ...), Contact.hpp).
/// (Member order: what a pre-filter reads first, s and M_W, then the solver's scalars, R_WB
/// last; see yade::Ellipsoid::preparedOri.)
template <class T> struct PreparedEllipsoid {
	Vec3<T> s;      ///< semi-axes [m]
	Mat3<T> M_W;    ///< shape matrix R S² Rᵀ (s² I exactly for a sphere) [m²]
	T       trace;  ///< tr M = Σ s_i² [m²]
	T       sMin;   ///< smallest semi-axis [m]
	T       sMax;   ///< largest semi-axis (bounding radius) [m]
	T       rhoMin; ///< smallest curvature radius s_min²/s_max [m]
	bool    sphere; ///< all semi-axes equal
	bool    valid;  ///< finite numbers, semi-axes > 0
	Mat3<T> R_WB;   ///< rotation body -> world
};

/// Re-orient prepared data in place: the same as q = prepare(R_WB, q.s), without recomputing
/// what depends on the semi-axes only (a body prepared again each time step).
template <class T> inline void reorient(PreparedEllipsoid<T>& q, const Mat3<T>& R_WB)
{
	using std::isfinite;
	const Vec3<T>& s = q.s;
	q.R_WB           = R_WB;
	if (q.sphere) {
		q.M_W = Mat3<T>::Identity() * (s[0] * s[0]);
	} else
		q.M_W = shapeMatrix(R_WB, s);
	// one sum: any NaN or Inf among the 12 numbers makes it non-finite
	q.valid = isfinite(s[0] + s[1] + s[2] + R_WB.sum()) && q.sMin > T(0);
}

template <class T> inline PreparedEllipsoid<T> prepare(const Mat3<T>& R_WB, const Vec3<T>& s)
{
	PreparedEllipsoid<T> q;
	q.s      = s;
	q.sphere = isSphere(s);
	q.trace  = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
	q.sMin   = std::min(s[0], std::min(s[1], s[2]));
	q.sMax   = boundingRadius(s);
	q.rhoMin = q.sMin * q.sMin / q.sMax;
	reorient(q, R_WB);
	return q;
}

template <class T> inline PreparedEllipsoid<T> prepare(const Ellipsoid<T>& e) { return prepare(e.R_WB, e.s); }

/// Volume 4/3 π a b c [m^3].
template <class T> inline T volume(const Vec3<T>& s)
{
	return T(4) / T(3) * T(3.14159265358979323846264338327950288L) * s[0] * s[1] * s[2];
}

/// Principal moments of inertia about the body axes, m/5 (b²+c², a²+c², a²+b²).
template <class T> inline Vec3<T> principalInertia(const Vec3<T>& s, T mass)
{
	const Vec3<T> q = s.cwiseProduct(s);
	return mass / T(5) * Vec3<T>(q[1] + q[2], q[0] + q[2], q[0] + q[1]);
}

/// (x-c)^T A (x-c): < 1 inside, = 1 on the surface, > 1 outside.
template <class T> inline T implicitValue(const Ellipsoid<T>& e, const Vec3<T>& p_W)
{
	const Vec3<T> q_B = e.R_WB.transpose() * (p_W - e.c_W);
	return q_B.cwiseQuotient(e.s).squaredNorm();
}

/// True if p_W is inside or on the ellipsoid.
template <class T> inline bool inside(const Ellipsoid<T>& e, const Vec3<T>& p_W) { return implicitValue(e, p_W) <= T(1); }

/// Outward unit normal at a surface point (gradient of the implicit function).
template <class T> inline Vec3<T> surfaceNormal(const Ellipsoid<T>& e, const Vec3<T>& p_W)
{
	const Vec3<T> q_B = e.R_WB.transpose() * (p_W - e.c_W);
	return (e.R_WB * q_B.cwiseQuotient(e.s.cwiseProduct(e.s))).normalized();
}

/// Orthonormal tangent basis (t1, t2) of a unit vector n, branch-free
/// (Duff et al., "Building an orthonormal basis, revisited", JCGT 2017).
template <class T> inline void tangentBasis(const Vec3<T>& n, Vec3<T>& t1, Vec3<T>& t2)
{
	using std::copysign;
	const T sg = copysign(T(1), n[2]);
	const T a  = T(-1) / (sg + n[2]);
	const T b  = n[0] * n[1] * a;
	t1         = Vec3<T>(T(1) + sg * n[0] * n[0] * a, sg * b, -sg * n[0]);
	t2         = Vec3<T>(b, sg + n[1] * n[1] * a, -n[1]);
}

/// Principal radii of curvature at the surface point p_W (smaller first) [m].
/// Eigenvalues of ∇²h restricted to the tangent plane at the outward normal of p.
/// At the tip of the a-axis they are (min, max) of (b²/a, c²/a).
template <class T> inline Vec2<T> principalCurvatureRadii(const Ellipsoid<T>& e, const Vec3<T>& p_W)
{
	using std::sqrt;
	const Vec3<T> n = surfaceNormal(e, p_W);
	const Mat3<T> M = shapeMatrix(e);
	const Mat3<T> H = supportHessian(M, evalSupport(M, n));
	Vec3<T>       t1, t2;
	tangentBasis(n, t1, t2);
	const T a = t1.dot(H * t1), b = t1.dot(H * t2), c = t2.dot(H * t2);
	const T m = T(0.5) * (a + c), r = sqrt(T(0.25) * (a - c) * (a - c) + b * b);
	return Vec2<T>(m - r, m + r);
}

/// Mean-curvature radius 2/(1/ρ1 + 1/ρ2) at a surface point [m].
template <class T> inline T meanCurvatureRadius(const Ellipsoid<T>& e, const Vec3<T>& p_W)
{
	const Vec2<T> r = principalCurvatureRadii(e, p_W);
	return T(2) * r[0] * r[1] / (r[0] + r[1]);
}

/// Gaussian-curvature radius sqrt(ρ1 ρ2) at a surface point (Hertz equivalent radius) [m].
template <class T> inline T gaussianCurvatureRadius(const Ellipsoid<T>& e, const Vec3<T>& p_W)
{
	using std::sqrt;
	const Vec2<T> r = principalCurvatureRadii(e, p_W);
	return sqrt(r[0] * r[1]);
}

/// Distance from the centre to the support plane along unit n (= h(n)), the
/// "radius along the normal" used as branch length by sphere-based laws [m].
template <class T> inline T radiusAlongNormal(const Ellipsoid<T>& e, const Vec3<T>& n_W) { return supportFunction(e, n_W); }

} // namespace kernel
} // namespace ellipack
