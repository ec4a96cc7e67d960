// ellipack: Ig2_Ellipsoid_Ellipsoid_ScGeom and Ig2_Ellipsoid_Ellipsoid_ScGeom6D (see the header).
#include "pkg/ellipsoid/Ig2_Ellipsoid_Ellipsoid_ScGeom.hpp"
#include "pkg/ellipsoid/kernel/Overlap.hpp"

#include <core/BodyContainer.hpp>
#include <core/Interaction.hpp>
#include <core/InteractionContainer.hpp>
#include <core/Scene.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#ifdef YADE_OPENMP
#include <omp.h>
#endif

namespace yade {

YADE_PLUGIN((Ig2_Ellipsoid_Ellipsoid_ScGeom)(Ig2_Ellipsoid_Ellipsoid_ScGeom6D)(EllipsoidParkingCb));

namespace kernel = ellipack::kernel;

bool Ig2_Ellipsoid_Ellipsoid_ScGeom::go(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,
        const bool& force, const shared_ptr<Interaction>& c)
{
	const Ellipsoid* E1 = static_cast<const Ellipsoid*>(cm1.get());
	const Ellipsoid* E2 = static_cast<const Ellipsoid*>(cm2.get());
	// The commonest call of an elongated pour: a collider candidate (!force, not real) that
	// kept a separating normal, both bodies' caches current, and the normal still separates
	// the pair (solve() below makes the same test on the same data, so which of the two
	// makes it changes no result nor count).
	if (!force && c->geom && !c->phys && !(E1->isSphere() && E2->isSphere()) && E1->preparedHolds(state1.ori) && E2->preparedHolds(state2.ori)) {
		const Vector3r d(state2.pos + shift2 - state1.pos);
		const Real     g = keptNormalMargin(c, d, E1->prepared, E2->prepared);
		if (g > 0) {
			parkApart(c, g, d, E1->prepared.sMax, E2->prepared.sMax);
			return false;
		}
		return solve<true>(cm1, cm2, state1, state2, shift2, force, c);
	}
	return solve<false>(cm1, cm2, state1, state2, shift2, force, c);
}

void Ig2_Ellipsoid_Ellipsoid_ScGeom::setParking(bool on)
{
	parking = on;
	parkedPairs.wakeParked(); // now (Python runs between steps): off takes effect even if no step follows
}

EllipsoidParkingCb::~EllipsoidParkingCb()
{
	// a loop that loses this callback (callbacks reassigned, the loop replaced or gone) would
	// never wake the pairs parked so far: wake them now (the entries hold their interactions)
	if (functor) functor->wakeParked();
}

template <bool keptTried>
__attribute__((noinline)) bool Ig2_Ellipsoid_Ellipsoid_ScGeom::solve(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1,
        const State& state2, const Vector3r& shift2, const bool& force, const shared_ptr<Interaction>& c)
{
	const Ellipsoid*           E1 = static_cast<const Ellipsoid*>(cm1.get());
	const Ellipsoid*           E2 = static_cast<const Ellipsoid*>(cm2.get());
	const Call                 p { state1, state2, shift2, force, c };
	const Vector3r             d = p.c2 - state1.pos;
	Ellipsoid::Prepared        l1, l2;
	const Ellipsoid::Prepared* q1 = nullptr;
	const Ellipsoid::Prepared* q2 = nullptr;
	if (p.candidate) {
		// Collider candidate, cheap rejections first. Most candidates (pairs whose boxes
		// overlap, 3-4 per grain) kept a separating normal at their last solve: try it first,
		// it rejects ~3/4 of them. Then the bounding spheres (exact for two spheres). Either
		// rejection leaves the interaction untouched: which one fires changes no result. (Two
		// spheres seldom keep one: a pair passing their bounding spheres is in contact.)
		if (c->geom && !(E1->isSphere() && E2->isSphere())) {
			q1 = &E1->preparedAt(state1.ori, l1);
			q2 = &E2->preparedAt(state2.ori, l2);
			// (keptTried: go() found the caches current, so q1, q2 are the caches and the test
			// on them has failed already)
			if (!keptTried) {
				const Real g = keptNormalMargin(c, d, *q1, *q2);
				if (g > 0) {
					parkApart(c, g, d, q1->sMax, q2->sMax);
					return false;
				}
			}
		}
		const Real R1 = kernel::boundingRadius(E1->semiAxes), R2 = kernel::boundingRadius(E2->semiAxes);
		if (!kernel::boundingSpheresOverlap(d, R1, R2)) {
			parkApart(c, d.norm() - R1 - R2, d, R1, R2);
			return false;
		}
	}
	if (E1->isSphere() && E2->isSphere()) { // closed form, no per-body data
		const Result r = kernel::contactSphereSphere(state1.pos, E1->semiAxes[0], p.c2, E2->semiAxes[0], callOptions(force));
		return fill(r, r.h1, r.h2, p);
	}
	if (!q1) {
		q1 = &E1->preparedAt(state1.ori, l1);
		q2 = &E2->preparedAt(state2.ori, l2);
	}
	const Result r = kernel::contactEllipsoidEllipsoid(state1.pos, *q1, p.c2, *q2, callOptions(force), warmNormal(c));
	if (fill(r, r.h1, r.h2, p)) return true;
	// a candidate found apart keeps the normal of r (fill): g at it is r.distance
	if (p.candidate && r.distance > 0 && c->geom) parkApart(c, r.distance, d, q1->sMax, q2->sMax);
	return false;
}


// ---- ParkedCandidates (ParkedCandidates.hpp) ----

namespace {
	// upward-biased sum s + delta: never below the exact sum despite rounding (see the header)
	inline Real addMotion(Real s, Real delta) { return s + delta * (1 + 1e-9) + 4 * std::numeric_limits<Real>::epsilon() * s; }
	// the rotation bound 2 R |dq| holds for unit quaternions (YADE normalises them every step;
	// one set from Python may not be)
	inline bool unitOrientation(const State& st) { return std::abs(st.ori.squaredNorm() - 1) <= 1e-10; }
	inline int  threadIndex()
	{
#ifdef YADE_OPENMP
		return omp_get_thread_num();
#else
		return 0;
#endif
	}
	inline int threadCount()
	{
#ifdef YADE_OPENMP
		return std::max(1, omp_get_max_threads());
#else
		return 1;
#endif
	}
}

bool ParkedCandidates::park(const shared_ptr<Interaction>& c, Real g, const Vector3r& d, Real R1, Real R2)
{
	const Body::id_t i = c->getId1(), j = c->getId2();
	if (i < 0 || j < 0 || (size_t)std::max(i, j) >= path.size()) return false;
	const Real li = lastStep[i], lj = lastStep[j];
	if (!(li >= 0 && lj >= 0)) return false; // a body not tracked (or NaN)
	const Real si = path[i], sj = path[j];
	const Real slack  = 1e-12 * (d.norm() + R1 + R2) + 64 * std::numeric_limits<Real>::epsilon() * (si + sj);
	const Real budget = g - slack;
	if (!(budget > 2 * (li + lj))) return false; // the last step's motion would use it up at once
	if (c->cellDist != Vector3i::Zero()) return false;
	const int t = threadIndex();
	if (t < 0 || (size_t)t >= fresh.size()) return false;
	std::vector<Entry>& v = fresh[t];
	if (v.size() == v.capacity()) return false; // never allocate in the contact path
	v.push_back(Entry { c, si + sj + budget, i, j });
	c->functorCache.geomExists = false;
	return true;
}

void ParkedCandidates::wakeParked()
{
	for (const Entry& e : parked)
		e.I->functorCache.geomExists = true;
	nWoken += (long)parked.size();
	parked.clear();
	for (auto& v : fresh) {
		for (const Entry& e : v)
			e.I->functorCache.geomExists = true;
		nWoken += (long)v.size();
		v.clear();
	}
	iter = -1; // nothing parks before the next preStep(), which then starts afresh
}

__attribute__((noinline, cold)) void ParkedCandidates::wakeAll(Scene* s)
{
	for (const auto& I : *s->interactions)
		if (!I->functorCache.geomExists && I->functorCache.geom) I->functorCache.geomExists = true;
	wakeParked(); // and the entries, detached ones too (harmless)
}

void ParkedCandidates::preStep(Scene* s, bool enabled)
{
	if (!enabled) { // parking off (setParking woke what was parked): park nothing
		iter = -1;
		return;
	}
	const bool continuous = (s == scene && iter >= 0 && s->iter == iter + 1);
	if (!continuous) wakeAll(s);
	scene = s;
	// 1. the paths, from the actual poses
	const BodyContainer& bodies = *s->bodies;
	const size_t         n      = bodies.size();
	if (path.size() < n) {
		path.resize(n, 0);
		lastStep.resize(n, -1);
		poses.resize(n);
	}
	const int ellipsoidIndex = Ellipsoid::getClassIndexStatic();
	bool      structural     = false; // a tracked body's geometry changed: every bound is void
	for (size_t k = 0; k < n; ++k) {
		const Body* b  = bodies[k].get();
		const Shape* sh = b ? b->shape.get() : nullptr;
		Pose&        p  = poses[k];
		// the common case: a tracked body with the same shape object (held by p.shape, so its
		// address cannot be reused) and the same semi-axes
		// (and a unit orientation: the rotation bound 2 R |dq| holds for unit quaternions; YADE
		// normalises them every step, a non-unit one set from Python is not tracked)
		if (continuous && sh && sh == p.shape.get() && lastStep[k] >= 0 && static_cast<const Ellipsoid*>(sh)->semiAxes == p.semiAxes && unitOrientation(*b->state)) {
			const State& st    = *b->state;
			const Real   delta = (st.pos - p.pos).norm() + (p.twoR > 0 ? p.twoR * (st.ori.coeffs() - p.ori.coeffs()).norm() : Real(0));
			path[k]            = addMotion(path[k], delta);
			lastStep[k]        = delta; // NaN: not tracked (its pairs wake below, never park again)
			p.pos              = st.pos;
			p.ori              = st.ori;
			continue;
		}
		// (re)start, or not an ellipsoid: no entry of this body may survive
		structural     = structural || (continuous && lastStep[k] >= 0);
		const Ellipsoid* e = (sh && sh->getClassIndex() == ellipsoidIndex) ? static_cast<const Ellipsoid*>(sh) : nullptr;
		if (!e || !(e->semiAxes.minCoeff() > 0 && e->semiAxes.allFinite()) || !unitOrientation(*b->state)) {
			p.shape.reset();
			lastStep[k] = -1;
			continue;
		}
		p.shape    = b->shape;
		p.pos      = b->state->pos;
		p.ori      = b->state->ori;
		p.semiAxes = e->semiAxes;
		p.twoR     = e->isSphere() ? Real(0) : 2 * e->semiAxes.maxCoeff();
		if (!std::isfinite(path[k])) path[k] = 0; // (a NaN path woke its pairs in the step it appeared)
		lastStep[k] = 0;
	}
	if (structural) wakeAll(s);
	// 2. the parkings of the last step, then the wakes
	for (auto& v : fresh) {
		parked.insert(parked.end(), std::make_move_iterator(v.begin()), std::make_move_iterator(v.end()));
		v.clear();
	}
	size_t m = parked.size();
	for (size_t k = 0; k < m;) {
		Entry& e = parked[k];
		if (!(path[e.id1] + path[e.id2] < e.wakeAt)) { // also for NaN
			e.I->functorCache.geomExists = true;
			++nWoken;
			if (k != m - 1) e = std::move(parked[m - 1]);
			parked.pop_back();
			--m;
		} else
			++k;
	}
	// 3. room for this step's parkings in every thread's list (no allocation in go())
	const size_t want  = s->interactions->size() + 16;
	const size_t nThr  = (size_t)threadCount();
	if (fresh.size() != nThr) fresh.resize(nThr);
	for (auto& v : fresh)
		if (v.capacity() < want) v.reserve(want + want / 2);
	iter = s->iter;
}

} // namespace yade
