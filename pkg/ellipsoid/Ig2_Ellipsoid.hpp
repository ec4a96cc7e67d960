// ellipack: interaction-geometry functors of ellipsoids with ellipsoids, walls, boxes,
// facets and spheres. Thin adapters: unpack the States, call the contact kernel
// (pkg/ellipsoid/kernel/), fill a ScGeom (or ScGeom6D), call ScGeom::precompute.
#pragma once

#include "pkg/ellipsoid/Ellipsoid.hpp"
#include "pkg/ellipsoid/kernel/Contact.hpp"

#include <lib/base/openmp-accu.hpp>

#include <vector>
#include <pkg/common/Box.hpp>
#include <pkg/common/Facet.hpp>
#include <pkg/common/Sphere.hpp>
#include <pkg/common/Wall.hpp>
#include <pkg/dem/ScGeom.hpp>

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
class EllipsoidIGeomFunctor : public IGeomFunctor {
public:
	using Options = ellipack::kernel::ContactOptions<Real>;
	using Result  = ellipack::kernel::ContactResult<Real>;
	Options opt;       // derived from accuracy/tolerance/maxIterations in postLoad (read-only in go())
	Options optForced; // the same without the early exit on separation (force=True requests)

	mutable EllipsoidSolveCounters counts;
	// produce ScGeom6D (set by the *_ScGeom6D subclasses; not an attribute, so that the
	// saved form of the ScGeom functors, and the scenes saved with them, stay as they were)
	bool scGeom6D = false;

	void postLoad(EllipsoidIGeomFunctor&);
	//! options of a preset ('fast', 'balanced', 'exact'), overridden by tolerance/maxIterations when > 0;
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
	bool fill(const Result& r, Real radius1, Real radius2, const State& state1, const State& state2, const Vector3r& shift2, const bool& force,
	          const shared_ptr<Interaction>& c, bool keepHint = true) const;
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
	bool keptNormalSeparates(const shared_ptr<Interaction>& c, const Vector3r& d, const Ellipsoid::Prepared& q1, const Ellipsoid::Prepared& q2) const
	{
		if (!c->geom) return false;
		const Vector3r& n = static_cast<const ScGeom*>(c->geom.get())->normal;
		Real            h1, h2;
		ellipack::kernel::supportDistances(q1.M_W, q2.M_W, n, h1, h2);
		if (!(ellipack::kernel::distanceLowerBound(n, d, h1, h2) > 0)) return false;
		countSeparated();
		return true;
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
		((string,accuracy,"balanced",Attr::triggerPostLoad,"Contact-solver preset (names: ``ellipack.scene.accuracies()``): ``'balanced'`` (tolerance 1e-6 of the smaller semi-axis on the contact-point mismatch, ≤ 20 steps; depth error ~1e-12), ``'exact'`` (1e-12, ≤ 60 steps). Measured cost and error of each: doc/kernel.md, doc/performance.md. There is no ``'fast'``: it was not faster in a scene (doc/performance.md); loosen ``tolerance``/``maxIterations`` instead."))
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

#define ELLIPACK_IG2_GO_DECL                                                                                                                           \
	bool go(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,                \
	        const bool& force, const shared_ptr<Interaction>& c) override;                                                                             \
	bool goReverse(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,         \
	               const bool& force, const shared_ptr<Interaction>& c) override;

class Ig2_Ellipsoid_Ellipsoid_ScGeom : public EllipsoidIGeomFunctor {
	// everything but go()'s short path (out of line, so that the short path needs no frame
	// for the solver's locals; go()'s arguments, so that go() ends in a jump to it);
	// keptTried: the kept normal was tested on the cached data and does not separate the pair
	template <bool keptTried>
	__attribute__((noinline)) bool solve(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,
	           const bool& force, const shared_ptr<Interaction>& c);

public:
	ELLIPACK_IG2_GO_DECL
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Ellipsoid_Ellipsoid_ScGeom,EllipsoidIGeomFunctor,"Ellipsoid–ellipsoid :yref:`ScGeom` by the minimum-distance (common-normal) algorithm (see :yref:`EllipsoidIGeomFunctor` for conventions).");
	// clang-format on
	FUNCTOR2D(Ellipsoid, Ellipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Ellipsoid, Ellipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Ellipsoid_Ellipsoid_ScGeom);

class Ig2_Sphere_Ellipsoid_ScGeom : public EllipsoidIGeomFunctor {
public:
	ELLIPACK_IG2_GO_DECL
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Sphere_Ellipsoid_ScGeom,EllipsoidIGeomFunctor,"Sphere–ellipsoid :yref:`ScGeom` (the ellipsoid–ellipsoid solver with equal axes for the sphere; radius1 is the sphere radius).");
	// clang-format on
	FUNCTOR2D(Sphere, Ellipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Sphere, Ellipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Sphere_Ellipsoid_ScGeom);

class Ig2_Wall_Ellipsoid_ScGeom : public EllipsoidIGeomFunctor {
public:
	ELLIPACK_IG2_GO_DECL
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Wall_Ellipsoid_ScGeom,EllipsoidIGeomFunctor,"Wall–ellipsoid :yref:`ScGeom`, closed form: the ellipsoid's support point along the wall normal. The wall's :yref:`sense<Wall.sense>` is honoured as in :yref:`Ig2_Wall_Sphere_ScGeom` (sense 0: the side of the ellipsoid centre).");
	// clang-format on
	FUNCTOR2D(Wall, Ellipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Wall, Ellipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Wall_Ellipsoid_ScGeom);

class Ig2_Box_Ellipsoid_ScGeom : public EllipsoidIGeomFunctor {
public:
	ELLIPACK_IG2_GO_DECL
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Box_Ellipsoid_ScGeom,EllipsoidIGeomFunctor,"Box–ellipsoid :yref:`ScGeom`: ellipsoid outside a solid (possibly rotated) box, touching a face, an edge or a corner; an ellipsoid whose centre is inside is pushed out through the face of least push-out, as :yref:`Ig2_Box_Sphere_ScGeom` does. Containers are made of such boxes (e.g. ``yade.utils.aabbWalls``).");
	// clang-format on
	FUNCTOR2D(Box, Ellipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Box, Ellipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Box_Ellipsoid_ScGeom);

class Ig2_Facet_Ellipsoid_ScGeom : public EllipsoidIGeomFunctor {
public:
	ELLIPACK_IG2_GO_DECL
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Facet_Ellipsoid_ScGeom,EllipsoidIGeomFunctor,"Facet–ellipsoid :yref:`ScGeom`: the two-sided triangle's face, edge and vertex regions (so meshes such as ``yade.geom.facetCylinder`` work as containers).");
	// clang-format on
	FUNCTOR2D(Facet, Ellipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Facet, Ellipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Facet_Ellipsoid_ScGeom);

/*! The same functors producing ScGeom6D (relative rotations tracked: bending and twist
 * from the orientations at contact creation, ScGeom6D::precomputeRotations), for laws with
 * contact moments such as Law2_ScGeom6D_CohFrictPhys_CohesionMoment; named as YADE's
 * Ig2_Sphere_Sphere_ScGeom6D. Used by ellipack.engines(law='rolling'). */
#define ELLIPACK_IG2_6D(Base, Shape1, Shape2)                                                                                                          \
	class Base##6D : public Base {                                                                                                                 \
	public:                                                                                                                                        \
		YADE_CLASS_BASE_DOC_ATTRS_CTOR(Base##6D, Base,                                                                                         \
		                               "As :yref:`" #Base "`, producing :yref:`ScGeom6D` (bending and twist since the contact was made: "   \
		                               ":yref:`ScGeom6D.precomputeRotations`), for laws with contact moments such as "                      \
		                               ":yref:`Law2_ScGeom6D_CohFrictPhys_CohesionMoment`. Used by ``ellipack.engines(law='rolling')``.", \
		                               /*attrs*/, /*ctor*/ scGeom6D = true;);                                                               \
		FUNCTOR2D(Shape1, Shape2);                                                                                                             \
		DEFINE_FUNCTOR_ORDER_2D(Shape1, Shape2);                                                                                               \
	};                                                                                                                                             \
	REGISTER_SERIALIZABLE(Base##6D);

// clang-format off
ELLIPACK_IG2_6D(Ig2_Ellipsoid_Ellipsoid_ScGeom, Ellipsoid, Ellipsoid)
ELLIPACK_IG2_6D(Ig2_Sphere_Ellipsoid_ScGeom, Sphere, Ellipsoid)
ELLIPACK_IG2_6D(Ig2_Wall_Ellipsoid_ScGeom, Wall, Ellipsoid)
ELLIPACK_IG2_6D(Ig2_Box_Ellipsoid_ScGeom, Box, Ellipsoid)
ELLIPACK_IG2_6D(Ig2_Facet_Ellipsoid_ScGeom, Facet, Ellipsoid)
// clang-format on

/*! Wall–sphere ScGeom6D, which YADE does not have (it has Ig2_Sphere_Sphere_ScGeom6D,
 * Ig2_Box_Sphere_ScGeom6D, Ig2_Facet_Sphere_ScGeom6D): the geometry of YADE's
 * Ig2_Wall_Sphere_ScGeom (normal along the wall axis, radii (r, r), contact point half-way
 * into the overlap) plus the relative rotations, so that spheres in walled boxes can use
 * laws with contact moments next to ellipsoids (``ellipack.engines(law='rolling')``). */
class Ig2_Wall_Sphere_ScGeom6D : public IGeomFunctor {
public:
	bool go(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,
	        const bool& force, const shared_ptr<Interaction>& c) override;
	bool goReverse(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,
	               const bool& force, const shared_ptr<Interaction>& c) override;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(Ig2_Wall_Sphere_ScGeom6D,IGeomFunctor,"Wall–sphere :yref:`ScGeom6D`: the geometry of :yref:`Ig2_Wall_Sphere_ScGeom` with bending and twist tracked (:yref:`ScGeom6D.precomputeRotations`), for :yref:`Law2_ScGeom6D_CohFrictPhys_CohesionMoment` in walled containers. Set by ``ellipack.engines(law='rolling')``.",
		((bool,noRatch,true,,"Relative velocity from the radius, not the contact point, as :yref:`Ig2_Wall_Sphere_ScGeom.noRatch`."))
	);
	// clang-format on
	FUNCTOR2D(Wall, Sphere);
	DEFINE_FUNCTOR_ORDER_2D(Wall, Sphere);
};
REGISTER_SERIALIZABLE(Ig2_Wall_Sphere_ScGeom6D);

} // namespace yade
