// ellipack — critical time-step length of an ellipsoid (Eigen + std only).
//
// A contact at the surface point x (outward unit normal n, body frame, centre at 0)
// with normal stiffness k acts on the body's translation and rotation at once: along
// the normal the body responds with the generalised inverse mass
//     1/m_eff = 1/m + (x × n)ᵀ I⁻¹ (x × n),
// and k/m_eff is the squared frequency of that contact. ellipack's ScGeom gives the
// contact law the support distance h(n) = x·n as the radius, so that k ∝ E h
// (FrictPhys: kn = 2 E1 h1 E2 h2 / (E1 h1 + E2 h2)), and with I = m/5 diag(b²+c², a²+c², a²+b²)
//     ω²(n) ∝ (E/ρV) · q(n),   q(n) = h(n) · (1 + 5 Σ_i (x × n)_i² / (s_j² + s_k²))   [m].
// (With the rotational inertia scaled by k_i about body axis i, I_i = k_i m/5 (s_j² + s_k²),
// the 5 becomes 5/k_i in the i-th term: `inertiaScale`.)
// For a sphere q ≡ r, so L = sqrt(V / (4/3 π q_max)) = sqrt(abc / q_max) is the length
// with which L / sqrt(E/ρ) generalises YADE's P-wave time step r / sqrt(E/ρ) to
// ellipsoids: the radius of a sphere, smaller for elongated or flat grains (tips are
// stiff, eccentric contacts drive rotation).  q_max is the maximum over the surface,
// found by a grid over the normals of one octant (q is even in each component of n)
// refined around the best nodes by pattern search; relative error < 1e-10 against a
// 3 × 4000 × 4000 grid, tested against a brute force over surface points
// (tests/kernel/test_timestep.cpp).
#pragma once

#include "Geometry.hpp"

#include <array>
#include <cmath>

namespace ellipack {
namespace kernel {

namespace detail {
	/// q at the (unnormalised) direction d = e_f + u e_(f+1) + v e_(f+2), u, v in [0, 1]: the
	/// octant's normals as three faces of the unit cube (no trigonometry).
	template <class T> inline T contactFrequencyFactor(const Vec3<T>& s2, const Vec3<T>& w, int f, T u, T v)
	{
		using std::sqrt;
		Vec3<T> n;
		n[f]           = T(1);
		n[(f + 1) % 3] = u;
		n[(f + 2) % 3] = v;
		n /= sqrt(dot3(n, n));
		const Vec3<T> Mn(s2[0] * n[0], s2[1] * n[1], s2[2] * n[2]);
		const T       h = sqrt(dot3(n, Mn));
		const Vec3<T> x = Mn / h;
		const Vec3<T> t = x.cross(n);
		return h * (T(1) + w[0] * t[0] * t[0] + w[1] * t[1] * t[1] + w[2] * t[2] * t[2]);
	}
} // namespace detail

/// max over the surface of q(n) = h(n) (1 + m (x × n)ᵀ I⁻¹ (x × n)) [m] (see the header comment);
/// semi-axes s > 0, inertiaScale k > 0: I_i = k_i × the solid ellipsoid's (not checked: callers
/// validate; k = 1 is the solid ellipsoid, bitwise). ~1100 evaluations, ~50 µs.
template <class T> T maxContactFrequencyFactor(const Vec3<T>& s, const Vec3<T>& inertiaScale = Vec3<T>::Ones())
{
	const Vec3<T> s2(s[0] * s[0], s[1] * s[1], s[2] * s[2]);
	const Vec3<T> w(T(5) / ((s2[1] + s2[2]) * inertiaScale[0]), T(5) / ((s2[0] + s2[2]) * inertiaScale[1]),
	                T(5) / ((s2[0] + s2[1]) * inertiaScale[2]));
	constexpr int G = 12; // coarse grid: (G+1)² directions on each of the 3 faces
	constexpr int K = 3;  // refined around the K best grid nodes
	struct Node {
		T   q, u, v;
		int f;
	};
	std::array<Node, K> best;
	best.fill(Node { -T(1), T(0), T(0), 0 });
	const T cell = T(1) / G;
	for (int f = 0; f < 3; ++f)
		for (int i = 0; i <= G; ++i)
			for (int j = 0; j <= G; ++j) {
				const Node nd { detail::contactFrequencyFactor(s2, w, f, i * cell, j * cell), i * cell, j * cell, f };
				for (int k = 0; k < K; ++k)
					if (nd.q > best[k].q) { // insert, keeping best sorted
						for (int l = K - 1; l > k; --l) best[l] = best[l - 1];
						best[k] = nd;
						break;
					}
			}
	T result = best[0].q;
	for (const Node& start : best) {
		// pattern search: a 5 × 5 stencil of half-width 2 h, h shrinking by 4 per round, so the
		// final spacing is cell / 4^7 ≈ 5e-6 (relative error of the maximum < 1e-10)
		Node cur = start;
		T    h   = cell;
		for (int round = 0; round < 8; ++round) {
			Node next = cur;
			for (int a = -2; a <= 2; ++a)
				for (int b = -2; b <= 2; ++b) {
					const T u = std::min(T(1), std::max(T(0), cur.u + a * h));
					const T v = std::min(T(1), std::max(T(0), cur.v + b * h));
					const T q = detail::contactFrequencyFactor(s2, w, cur.f, u, v);
					if (q > next.q) next = Node { q, u, v, cur.f };
				}
			cur = next;
			h /= T(4);
		}
		result = std::max(result, cur.q);
	}
	return result;
}

/// Length L = sqrt(abc / q_max) [m] such that L / sqrt(E/ρ) is the P-wave-like critical time
/// step of the ellipsoid (= the radius for a sphere; see the header comment), with its
/// rotational inertia scaled by inertiaScale about the body axes.
template <class T> T timeStepLength(const Vec3<T>& s, const Vec3<T>& inertiaScale = Vec3<T>::Ones())
{
	return std::sqrt(s[0] * s[1] * s[2] / maxContactFrequencyFactor(s, inertiaScale));
}

} // namespace kernel
} // namespace ellipack
