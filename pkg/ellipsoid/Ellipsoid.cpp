// ellipack: Ellipsoid shape and Bo1_Ellipsoid_Aabb.
#include "pkg/ellipsoid/Ellipsoid.hpp"

#include "pkg/ellipsoid/kernel/Ellipsoid.hpp"

#include <core/Body.hpp>
#include <core/Scene.hpp>

#include <sstream>
#include <stdexcept>

namespace yade {

YADE_PLUGIN((Ellipsoid)(Bo1_Ellipsoid_Aabb));

void Ellipsoid::checkSemiAxes(const Vector3r& s)
{
	for (int i = 0; i < 3; ++i) {
		if (!(std::isfinite(s[i]) && s[i] > 0)) {
			std::ostringstream msg;
			msg.precision(17);
			msg << "Ellipsoid.semiAxes must be finite and > 0 [m], got (" << s[0] << ", " << s[1] << ", " << s[2] << ")";
			throw std::invalid_argument(msg.str());
		}
	}
}

void Ellipsoid::setSemiAxes(const Vector3r& s)
{
	checkSemiAxes(s);
	semiAxes = s;
}

// Called after constructor keywords and after loading: an unset shape (all NaN, the
// default) is allowed to exist, anything else must be valid.
void Ellipsoid::postLoad(Ellipsoid&)
{
	if (!(std::isnan(semiAxes[0]) && std::isnan(semiAxes[1]) && std::isnan(semiAxes[2]))) checkSemiAxes(semiAxes);
}

void Ellipsoid::pyHandleCustomCtorArgs(::boost::python::tuple& args, ::boost::python::dict& kw)
{
	namespace py = ::boost::python;
	if (py::len(args) > 1) throw std::invalid_argument("Ellipsoid takes at most one positional argument, semiAxes=(a,b,c) [m]");
	if (py::len(args) == 1) {
		if (kw.has_key("semiAxes")) throw std::invalid_argument("Ellipsoid: semiAxes given both as positional and keyword argument");
		kw["semiAxes"] = args[0];
		args           = py::tuple();
	}
	if (!kw.has_key("semiAxes")) throw std::invalid_argument("Ellipsoid needs its semi-axes: Ellipsoid(semiAxes=(a,b,c)) [m]");
	py::extract<Vector3r> s(kw["semiAxes"]);
	if (!s.check()) throw std::invalid_argument("Ellipsoid.semiAxes must be a sequence of 3 numbers [m]");
	checkSemiAxes(s());
}

::boost::python::dict Ellipsoid::pyDictCustom() const
{
	::boost::python::dict ret;
	ret["semiAxes"] = ::boost::python::object(semiAxes);
	return ret;
}

void Bo1_Ellipsoid_Aabb::go(const shared_ptr<Shape>& cm, shared_ptr<Bound>& bv, const Se3r& se3, const Body* b)
{
	const Ellipsoid* e = static_cast<const Ellipsoid*>(cm.get());
	// Unreachable from Python (the constructor and the setter validate); a shape made
	// invalid from C++ gets no bound rather than a NaN box (this runs in an OpenMP loop,
	// where an exception would terminate YADE).
	if (!(e->semiAxes.minCoeff() > 0 && e->semiAxes.allFinite())) {
		bv.reset();
		return;
	}
	const bool firstBound = !bv;
	if (firstBound) bv = shared_ptr<Bound>(new Aabb);
	Aabb*      aabb  = static_cast<Aabb*>(bv.get());
	const Real scale = aabbEnlargeFactor > 0 ? aabbEnlargeFactor : 1.;

	// A rotation-invariant box is needed whenever the collider will not re-run before
	// the body has rotated: the bound is swept (its previous sweep length is that of the
	// current collider mode), or this is the first bounding (sweep not known yet), or
	// the body spins in place (targetInterv gives it a zero sweep).
	bool rotationInvariant = false;
	if (rotationSafe) {
		rotationInvariant = firstBound || bv->sweepLength > 0
		        || (b && b->state && b->state->vel == Vector3r::Zero() && b->state->angVel != Vector3r::Zero());
	}

	// Collider coordinates: unsheared frame in periodic cells, world otherwise.
	Matrix3r M = Matrix3r::Identity();
	Vector3r c = se3.position;
	if (scene->isPeriodic) {
		M = scene->cell->getUnshearTrsf();
		c = scene->cell->unshearPt(se3.position);
	}
	// Half-extents of the (linearly mapped) ellipsoid or of its bounding sphere.
	Vector3r half;
	if (rotationInvariant) {
		half = M.rowwise().norm() * e->semiAxes.maxCoeff();
	} else {
		// the kernel's formula holds for any linear map of the ellipsoid, shear included
		const ellipack::kernel::Ellipsoid<Real> mapped { c, M * se3.orientation.toRotationMatrix(), e->semiAxes };
		half = ellipack::kernel::aabbHalfExtents(mapped);
	}
	half *= scale;
	aabb->min = c - half;
	aabb->max = c + half;
}

} // namespace yade
