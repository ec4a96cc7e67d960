// ellipack: Ig2_Ellipsoid_Ellipsoid_ScGeom (the ellipsoid–ellipsoid ScGeom) and its ScGeom6D subclass
// (conventions of the ScGeom: EllipsoidIGeomFunctor.hpp).
#pragma once

#include "pkg/ellipsoid/EllipsoidIGeomFunctor.hpp"
#include "pkg/ellipsoid/ParkedCandidates.hpp"

#include <core/Callbacks.hpp>

namespace yade {

class Ig2_Ellipsoid_Ellipsoid_ScGeom : public EllipsoidIGeomFunctor {
	// everything but go()'s short path (out of line, so that the short path needs no frame
	// for the solver's locals; go()'s arguments, so that go() ends in a jump to it);
	// keptTried: the kept normal was tested on the cached data and does not separate the pair
	template <bool keptTried>
	__attribute__((noinline)) bool solve(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2,
	                                     const Vector3r& shift2, const bool& force, const shared_ptr<Interaction>& c);
	// candidates proven apart, skipped by YADE's loop until they may touch (ParkedCandidates.hpp)
	ParkedCandidates parkedPairs;
	// not an attribute (not saved: a reloaded scene starts with parking on and nothing parked),
	// so that the saved form of this functor and of the scenes saved with it stays as it was
	bool parking = true;
	// the candidate c was just proven apart by margin g (> 0) at centre offset d
	void parkApart(const shared_ptr<Interaction>& c, Real g, const Vector3r& d, Real R1, Real R2)
	{
		if (parking && parkedPairs.active(scene->iter)) parkedPairs.park(c, g, d, R1, R2);
	}

public:
	bool go(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2, const Vector3r& shift2,
	        const bool& force, const shared_ptr<Interaction>& c) override;
	//! the parking's once-per-step work (EllipsoidParkingCb::stepInit, before the loop)
	void parkingStep(Scene* s) { parkedPairs.preStep(s, parking); }
	//! wake every pair parked so far (serial: from Python or a destructor, between steps)
	void wakeParked() { parkedPairs.wakeParked(); }
	bool getParking() const { return parking; }
	void setParking(bool on);
	long getParked() const { return (long)parkedPairs.size(); }
	long getWoken() const { return parkedPairs.woken(); }
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(Ig2_Ellipsoid_Ellipsoid_ScGeom,EllipsoidIGeomFunctor,"Ellipsoid–ellipsoid :yref:`ScGeom` by the minimum-distance (common-normal) algorithm (see :yref:`EllipsoidIGeomFunctor` for conventions). A collider candidate proven apart is *parked* (:yref:`parking<Ig2_Ellipsoid_Ellipsoid_ScGeom.parking>`) when an :yref:`EllipsoidParkingCb` of the same :yref:`InteractionLoop` wakes it (``ellipack.engines()`` adds one): YADE's loop skips it until its two bodies could have moved by the margin that proved it apart, which leaves every result bitwise as it is without parking (doc/performance.md).",
		/*attrs*/,
		/*ctor*/,
		/*py*/ .add_property("parking",&Ig2_Ellipsoid_Ellipsoid_ScGeom::getParking,&Ig2_Ellipsoid_Ellipsoid_ScGeom::setParking,"Park the collider candidates proven apart (default True): :yref:`InteractionLoop` skips such a pair (``Interaction.functorCache.geomExists`` false, its short path) until the paths of its two bodies since then, :math:`\\sum |\\Delta x| + 2 R_{max} |\\Delta q|` from their actual poses at each step, reach the margin; every result is bitwise the one without parking, only :yref:`nSolves<EllipsoidIGeomFunctor.nSolves>` and nSeparated count fewer solves. Not saved (a loaded scene starts with True); switching it off wakes every parked pair at once.")
		.add_property("nParked",&Ig2_Ellipsoid_Ellipsoid_ScGeom::getParked,"Candidates parked now (after the last step's wakes; the parkings of the last step are merged at the start of the next).")
		.add_property("nWoken",&Ig2_Ellipsoid_Ellipsoid_ScGeom::getWoken,"Parked candidates woken since the functor was made.")
	);
	// clang-format on
	FUNCTOR2D(Ellipsoid, Ellipsoid);
	DEFINE_FUNCTOR_ORDER_2D(Ellipsoid, Ellipsoid);
};
REGISTER_SERIALIZABLE(Ig2_Ellipsoid_Ellipsoid_ScGeom);

/*! The per-step hook of the parking: YADE's InteractionLoop calls its callbacks' stepInit()
 * once per step, serially, before its loop (IGeomFunctor::preStep is no longer called by
 * YADE's loop); this one does the functor's parking step and asks for no per-interaction call. */
class EllipsoidParkingCb : public IntrCallback {
public:
	~EllipsoidParkingCb() override;
	FuncPtr stepInit() override
	{
		if (functor) functor->parkingStep(scene);
		return nullptr;
	}
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(EllipsoidParkingCb,IntrCallback,"Wakes the parked collider candidates of :yref:`functor<EllipsoidParkingCb.functor>` at the start of each step of the :yref:`InteractionLoop` whose :yref:`callbacks<InteractionLoop.callbacks>` hold it (ellipack; ``ellipack.engines()`` puts one in its loop). Without it the functor parks nothing; when it is destroyed (the loop's callbacks reassigned, the loop replaced) it wakes every pair parked so far. A callback taken out of the loop but kept alive by a Python variable wakes nothing: set the functor's parking to False first. Costs one call per step; no call per interaction.",
		((shared_ptr<Ig2_Ellipsoid_Ellipsoid_ScGeom>,functor,,,"The ellipsoid–ellipsoid functor of the same loop."))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(EllipsoidParkingCb);

class Ig2_Ellipsoid_Ellipsoid_ScGeom6D : public EllipsoidScGeom6DOf<Ig2_Ellipsoid_Ellipsoid_ScGeom> {
	// clang-format off
	YADE_CLASS_BASE_DOC(Ig2_Ellipsoid_Ellipsoid_ScGeom6D,Ig2_Ellipsoid_Ellipsoid_ScGeom,"As :yref:`Ig2_Ellipsoid_Ellipsoid_ScGeom`, producing :yref:`ScGeom6D` (bending and twist since the contact was made: :yref:`ScGeom6D.precomputeRotations`), for laws with contact moments such as :yref:`Law2_ScGeom6D_CohFrictPhys_CohesionMoment`. Used by ``ellipack.engines(law='rolling')``.");
	// clang-format on
};
REGISTER_SERIALIZABLE(Ig2_Ellipsoid_Ellipsoid_ScGeom6D);

} // namespace yade
