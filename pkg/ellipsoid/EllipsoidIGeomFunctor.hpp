// ellipack: the common base of the ellipsoid Ig2 functors (Ig2_*_Ellipsoid_ScGeom*.hpp): the
// contact solver's options, its outcome counters, and what every functor's go() shares (the
// casts, the ScGeom fill, the kept separating normal, the reversed call, the ScGeom6D
// variant). The functors are thin adapters: each has only its pre-filter and its call of the
// contact kernel (pkg/ellipsoid/kernel/), then fill().
#pragma once

#include "pkg/common/OrderedIGeomFunctor.hpp"
#include "pkg/ellipsoid/Ellipsoid.hpp"
#include "pkg/ellipsoid/kernel/Contact.hpp"

#include <lib/base/openmp-accu.hpp>
#include <pkg/dem/ScGeom.hpp>

#include <vector>

namespace yade {

//! Outcome counts of the contact solves of one thread, on a cache line of its own (so that
//! two threads never write to the same line).
struct alignas(64) EllipsoidSolveCounts {
	long long solves = 0, iterations = 0, notConverged = 0, degenerate = 0, separated = 0;
};

/*! The solve counters of one functor: one slot per OpenMP thread, each written by its thread
 * only (no shared counter, no atomic), summed when read. YADE runs the Ig2 functors in an
 * OpenMP loop; the slots are sized to omp_get_max_threads() when the functor is made, as
 * YADE's own OpenMPAccumulator. Read and reset outside parallel sections only. */
class EllipsoidSolveCounters {
	std::vector<EllipsoidSolveCounts> slots;
	size_t                            last; // slots.size() - 1

public:
	EllipsoidSolveCounters();
	//! the calling thread's slot (a thread beyond the slots made shares the last one, so with
	//! one slot, made when OpenMP allowed one thread, every thread gets it: no look-up)
	EllipsoidSolveCounts& local()
	{
#ifdef YADE_OPENMP
		if (last == 0) return slots[0];
		const size_t t = (size_t)omp_get_thread_num();
		return slots.data()[t < last ? t : last];
#else
		return slots[0];
#endif
	}
	EllipsoidSolveCounts sum() const;
	void                 reset();
};

/*! Options, counters and the shared ScGeom filling of ellipack's Ig2 functors.
 *
 * Conventions of the ScGeom produced (all functors):
 *  - normal: unit, from body 1 to body 2, the common normal of the minimum-distance
 *    solution; penetrationDepth = -(signed distance), positive when overlapping;
 *  - contactPoint: midpoint of the two surface points (deepest points when overlapping);
 *  - radius1, radius2: support distance of each ellipsoid along the normal,
 *    h_i = |(p_i - c_i)·n| (the radius for a sphere); a wall or box gets the
 *    ellipsoid's h and a facet 2h, as YADE's Ig2_*_Sphere give them r and 2r. FrictPhys
 *    takes kn from these at contact creation (kn = 2 E1 h1 E2 h2 / (E1 h1 + E2 h2)), so
 *    a needle touched on its tip is stiffer than touched on its side, by a/b;
 *  - shear increment and relative velocity from the true branch vectors
 *    (precompute with avoidGranularRatcheting = false); use
 *    Law2_ScGeom_FrictPhys_CundallStrack(sphericalBodies=False).
 */
class EllipsoidIGeomFunctor : public OrderedIGeomFunctor {
public:
	using Options = ellipack::kernel::ContactOptions<Real>;
	using Result  = ellipack::kernel::ContactResult<Real>;
	//! The arguments of one go() call (body 2 is the ellipsoid), and what every functor derives from them.
	struct Call {
		const State&                   state1;
		const State&                   state2;
		const Vector3r&                shift2;
		const bool&                    force;
		const shared_ptr<Interaction>& c;
		const Vector3r                 c2        = state2.pos + shift2; // body 2's centre, in body 1's periodic image
		const bool                     candidate = !c->isReal() && !force; // a collider candidate: may be rejected
	};
	Options opt;       // derived from accuracy/tolerance/maxIterations in postLoad (read-only in go())
	Options optForced; // the same without the early exit on separation (force=True requests)

	mutable EllipsoidSolveCounters counts;
	// produce ScGeom6D (set by EllipsoidScGeom6DOf, the *_ScGeom6D subclasses; not an attribute, so that the
	// saved form of the ScGeom functors, and the scenes saved with them, stay as they were)
	bool scGeom6D = false;

	void postLoad(EllipsoidIGeomFunctor&);
	//! options of a preset (kernel::accuracyNames: 'balanced', 'exact'), overridden by tolerance/maxIterations when > 0;
	//! throws std::invalid_argument naming the bad value
	static Options makeOptions(const string& accuracy, Real tolerance, int maxIterations, const string& who);
	void resetCounters();
	long getSolves() const { return (long)counts.sum().solves; }
	long getIterations() const { return (long)counts.sum().iterations; }
	long getNotConverged() const { return (long)counts.sum().notConverged; }
	long getDegenerate() const { return (long)counts.sum().degenerate; }
	long getSeparated() const { return (long)counts.sum().separated; }

protected:
	// Common tail of every go(): count, decide whether an interaction exists, fill the ScGeom.
	// keepHint: a candidate found apart keeps the separating normal for its next solve.
	bool fill(const Result& r, Real radius1, Real radius2, const Call& p, bool keepHint = true) const;
	// Does the separating normal kept by a candidate (if any) still separate it, g(n) > 0 of
	// the kernel (d = c2 - c1, h1, h2 the support distances along n)? Counted as a solve
	// ending Separated.
	bool keptNormalSeparates(const shared_ptr<Interaction>& c, const Vector3r& d, Real h1, const Ellipsoid::Prepared& q2) const
	{
		if (!c->geom) return false;
		const Vector3r& n = static_cast<const ScGeom*>(c->geom.get())->normal;
		if (!(ellipack::kernel::distanceLowerBound(n, d, h1, ellipack::kernel::supportDistance(q2.M_W, n)) > 0)) return false;
		countSeparated();
		return true;
	}
	// the same test for two ellipsoids, returning g(n) of the kept normal: > 0 proves the pair
	// apart by that margin (counted as a solve ending Separated); otherwise not (0 when none is kept)
	Real keptNormalMargin(const shared_ptr<Interaction>& c, const Vector3r& d, const Ellipsoid::Prepared& q1, const Ellipsoid::Prepared& q2) const
	{
		if (!c->geom) return 0;
		const Vector3r& n = static_cast<const ScGeom*>(c->geom.get())->normal;
		Real            h1, h2;
		ellipack::kernel::supportDistances(q1.M_W, q2.M_W, n, h1, h2);
		const Real g = ellipack::kernel::distanceLowerBound(n, d, h1, h2);
		if (!(g > 0)) return 0;
		countSeparated();
		return g;
	}
	// an empty geom of the kind this functor produces (ScGeom6D with scGeom6D)
	shared_ptr<IGeom> newGeom() const { return scGeom6D ? shared_ptr<IGeom>(new ScGeom6D()) : shared_ptr<IGeom>(new ScGeom()); }
	// count a solve proven apart without the kernel
	void countSeparated() const
	{
		EllipsoidSolveCounts& n = counts.local();
		++n.solves;
		++n.separated;
	}
	// solver options of one call: an interaction requested with force=True gets the converged
	// distance even when the bodies are apart (no early exit on separation)
	const Options& callOptions(bool force) const { return force ? optForced : opt; }
	// previous normal (from body 1 to body 2) of a real interaction, or the separating normal
	// kept by a candidate found apart, for the warm start
	// (a real interaction's geom holds the previous contact normal; a collider candidate that
	// was apart at its last solve holds the separating normal of that solve, see fill())
	static const Vector3r* warmNormal(const shared_ptr<Interaction>& c) { return c->geom ? &static_cast<const ScGeom*>(c->geom.get())->normal : nullptr; }

public:
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(EllipsoidIGeomFunctor,IGeomFunctor,"Common base of ellipack's ellipsoid :yref:`IGeomFunctor` classes: the accuracy setting of the minimum-distance contact solver and its outcome counters. The warm start of each solve is the interaction's previous :yref:`normal<ScGeom.normal>`; a collider candidate found apart keeps its separating normal in a geom without phys (it stays non-real), so that while the pair stays apart each step costs two support evaluations instead of a cold solve.",
		((string,accuracy,ellipack::kernel::defaultAccuracy,Attr::triggerPostLoad,"Contact-solver preset (names: ``ellipack.scene.accuracies()``): ``'balanced'`` (tolerance 1e-6 of the smaller semi-axis on the contact-point mismatch, ≤ 20 steps; depth error ~1e-12), ``'exact'`` (1e-12, ≤ 60 steps). Measured cost and error of each: doc/kernel.md, doc/performance.md. There is no ``'fast'``: it was not faster in a scene (doc/performance.md); loosen ``tolerance``/``maxIterations`` instead."))
		((Real,tolerance,-1,Attr::triggerPostLoad,"Convergence tolerance relative to the smaller semi-axis [-]; negative: the preset's."))
		((int,maxIterations,-1,Attr::triggerPostLoad,"Newton steps allowed per solve; negative: the preset's."))
		// ---- Hertz radii (HertzRadii.hpp) ----
		((bool,hertzRadii,false,,"Fill :yref:`ScGeom.radius1`, :yref:`radius2<ScGeom.radius2>` from the curvature of both surfaces at the contact, once when the contact is created, so that :yref:`Ip2_FrictMat_FrictMat_MindlinPhys` (R = r1 r2/(r1 + r2)) gets the radius of Hertz's elliptical contact (Johnson, Contact Mechanics, ch. 4; containers count as flat), instead of the support distances every step. Set by ``ellipack.engines(law='hertz')``; doc/contacts.md."))
		// ----
		,
		/*ctor*/ postLoad(*this);,
		/*py*/ .add_property("nSolves",&EllipsoidIGeomFunctor::getSolves,"Contact solves since the last :yref:`resetCounters<EllipsoidIGeomFunctor.resetCounters>`.")
		.add_property("nIterations",&EllipsoidIGeomFunctor::getIterations,"Total Newton iterations of those solves.")
		.add_property("nNotConverged",&EllipsoidIGeomFunctor::getNotConverged,"Solves that stopped at the iteration cap (values bounded: distance is a lower bound).")
		.add_property("nDegenerate",&EllipsoidIGeomFunctor::getDegenerate,"Solves with coincident centres or invalid input.")
		.add_property("nSeparated",&EllipsoidIGeomFunctor::getSeparated,"Solves that proved the pair apart and stopped early (bounding spheres, centre line, or the separating normal kept from the candidate's previous solve).")
		.def("resetCounters",&EllipsoidIGeomFunctor::resetCounters,"Set all counters to zero.")
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(EllipsoidIGeomFunctor);

/*! The go() of the functor Derived for (Shape1, Ellipsoid): the casts, then
 * Derived::contact(const Shape1&, const Ellipsoid&, const Call&), which holds what is the
 * functor's own (its pre-filter, its kernel call, its radii) and ends in fill(). Derived names
 * EllipsoidIGeomFunctor as its base in YADE_CLASS_* (a plain C++ base between them). */
template <class Derived, class Shape1> class EllipsoidIGeomFunctorOf : public EllipsoidIGeomFunctor {
public:
	bool go(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,
	        const bool& force, const shared_ptr<Interaction>& c) override
	{
		return static_cast<const Derived*>(this)->contact(
		        *static_cast<const Shape1*>(cm1.get()), *static_cast<const Ellipsoid*>(cm2.get()), Call { state1, state2, shift2, force, c });
	}
};

/*! The ScGeom6D variant of the ellipsoid functor Functor: the same go(), producing ScGeom6D
 * (relative rotations tracked: bending and twist from the orientations at contact creation,
 * ScGeom6D::precomputeRotations), for laws with contact moments such as
 * Law2_ScGeom6D_CohFrictPhys_CohesionMoment; each is named as YADE's Ig2_Sphere_Sphere_ScGeom6D
 * and names Functor as its base in YADE_CLASS_*. Used by ellipack.engines(law='rolling'). */
template <class Functor> class EllipsoidScGeom6DOf : public Functor {
public:
	EllipsoidScGeom6DOf() { this->scGeom6D = true; }
};

} // namespace yade
