// ellipack: parked collider candidates of the ellipsoid–ellipsoid functor (issue 27 §1).
//
// A collider candidate (a pair whose boxes overlap, not in contact) that the functor proves
// apart by a margin g > 0 (the kept separating normal, the bounding spheres or a solve) would
// be proven apart again, by the same test and writing nothing, at every later step until the
// two bodies have moved by g between them. Such a pair is *parked*: its
// Interaction::functorCache.geomExists is set to false, which makes YADE's InteractionLoop
// skip it after two body look-ups (the short path it has for pairs without a geometry
// functor), and it is woken (geomExists = true) by preStep() — which EllipsoidParkingCb, a
// callback of the same InteractionLoop, calls once per step, serially, before the loop (YADE's
// loop calls its callbacks' stepInit() there) — as soon as the bodies could have closed the
// margin. Without that callback nothing is parked (park() refuses outside the step of a
// preStep()).
//
// The bound. For a unit normal n, g(n) = n·d − h1(n) − h2(n) (d = c2 − c1, h_i the support
// distance of body i along n) changes by at most |Δd| + |Δh1| + |Δh2|; |Δd| ≤ |Δx1| + |Δx2|,
// and a support distance is Lipschitz in the direction with the constant R = largest
// semi-axis, the body-frame direction of n turning by |R_t^T n − R_0^T n| ≤ 2 |q_t − q_0| (unit
// quaternions as 4-vectors; a sign flip of q only makes the bound larger). The bounding
// spheres' test |d| − R1 − R2 changes by at most |Δd|. So with, for each body, the path
//     s_i = Σ_steps |Δx_i| + 2 R_i |Δq_i|     (rotation term 0 for a sphere-shaped ellipsoid)
// summed from the actual poses at every preStep (so that a body moved from Python, by another
// engine or by the periodic cell's homothety is accounted for), a pair parked with margin g at
// paths (s1, s2) is still proven apart while s1' + s2' − s1 − s2 < g − slack, the slack
// covering the rounding of the tests and of the sums. The paths are summed with an upward
// bias, so that their rounding never under-counts a motion.
//
// Woken: when the bound is reached; all of them when a tracked body's semi-axes change, a body
// stops being a valid ellipsoid or gets a non-unit orientation (set from Python: the rotation
// bound needs unit quaternions), parking is switched off (at once), the EllipsoidParkingCb is
// destroyed (callbacks reassigned, loop replaced: at once), and whenever a step passed without
// this preStep (first step of the functor, after loading a scene — the parking is not saved
// — after the InteractionLoop was dead or replaced, after O.loadTmp): a full pass sets
// geomExists = true on every interaction that has a geometry functor (YADE sets it false only
// for pairs that have none, with functorCache.geom empty, which the pass leaves alone).
// NOT covered: a loop that loses its EllipsoidParkingCb while pairs are parked (callbacks
// reassigned, O.engines replaced by a hand-made list) leaves them skipped until the collider
// erases them (boxes apart): the callback's destructor wakes them, but a callback assigned
// from Python is kept alive by YADE after its loop drops it. Scripts set parking = False
// first (which wakes them at once); a new ellipack.engines() list wakes everything.
// Periodic pairs across the cell (cellDist ≠ 0) are not parked (their shift changes with the
// cell). A parked pair erased by the collider (its boxes apart) is held by its entry until its
// wake, which then touches a detached interaction: harmless.
//
// Threads: go() runs in YADE's OpenMP loop; a new parking goes to the list of the calling
// thread (capacity reserved in preStep, so the contact path never allocates; a full list
// simply does not park), the paths are read only. preStep() merges the lists serially.
//
// Results: a parked pair is one the functor would have rejected, writing nothing, at each
// skipped step, so positions, forces and contacts are bitwise those without parking; only the
// solver counters (nSolves, nSeparated) count fewer solves.
#pragma once

#include <core/Interaction.hpp>

#include <cstddef>
#include <vector>

namespace yade {

class Scene;

class ParkedCandidates {
public:
	struct Entry {
		shared_ptr<Interaction> I;
		Real                    wakeAt; // s1 + s2 at which the pair may have closed its margin [m]
		Body::id_t              id1, id2;
	};

	//! may go() park in the step sceneIter (the step of the last preStep())?
	bool active(long sceneIter) const { return iter == sceneIter; }
	/*! Park the candidate c (not real, not forced) just proven apart by margin g > 0 [m] at
	 * centre offset d; R1, R2 its bodies' largest semi-axes. Only from go(), when active();
	 * returns whether it parked (false: not worth it — the bodies' last step would use up the
	 * margin at once — or not possible). */
	bool park(const shared_ptr<Interaction>& c, Real g, const Vector3r& d, Real R1, Real R2);

	//! once per step, serially, before the InteractionLoop's loop: update the paths, merge the
	//! new parkings, wake the pairs that may touch; with enabled false, wake every parked pair
	//! (once) and park nothing in this step
	void preStep(Scene* scene, bool enabled = true);
	//! wake every pair parked so far, now, from its entries (serial callers only: Python, a
	//! destructor); nothing parks before the next preStep()
	void wakeParked();
	size_t size() const { return parked.size(); }
	long   woken() const { return nWoken; }

private:
	struct Pose {
		Vector3r          pos;
		Quaternionr       ori;
		Real              twoR; // 2 × largest semi-axis; 0 for a sphere (rotation does not move its surface)
		Vector3r          semiAxes;
		shared_ptr<Shape> shape; // the body's Ellipsoid when tracked (held: its address is not reused)
	};
	void wakeAll(Scene* scene);

	std::vector<Real>  path;     // s_i per body id [m]
	std::vector<Real>  lastStep; // the motion bound of body i in its last step [m]; < 0 (or NaN): not tracked
	std::vector<Pose>  poses;    // pose at the last preStep, per body id
	std::vector<Entry> parked;
	std::vector<std::vector<Entry>> fresh; // new parkings, per OpenMP thread
	const Scene*       scene  = nullptr;
	long               iter   = -1; // scene->iter of the last preStep(); parking only in that step
	long               nWoken = 0;
};

} // namespace yade
