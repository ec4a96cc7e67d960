// ellipack: Hertz radii of ellipsoid contacts (see HertzRadii.hpp). A thin adapter: the
// shapes and orientations of the two bodies to the kernel's Hertz contact.
#include "pkg/ellipsoid/HertzRadii.hpp"
#include "pkg/ellipsoid/Ellipsoid.hpp"
#include "pkg/ellipsoid/kernel/Hertz.hpp"

#include <core/Body.hpp>
#include <pkg/common/Sphere.hpp>

namespace yade {

namespace {
	const Shape* shapeOf(const Scene* scene, Body::id_t id)
	{
		if (id < 0 || (size_t)id >= scene->bodies->size()) return nullptr;
		const shared_ptr<Body>& b = (*scene->bodies)[id];
		return (b && b->state) ? b->shape.get() : nullptr;
	}
	Quaternionr orientationOf(const Scene* scene, Body::id_t id) { return (*scene->bodies)[id]->state->ori; }
}

bool hertzContactRadii(const Scene* scene, const Interaction& I, const Vector3r& n, Real& radius1, Real& radius2)
{
	namespace k            = ellipack::kernel;
	const Shape* s1        = shapeOf(scene, I.getId1());
	const Shape* s2        = shapeOf(scene, I.getId2());
	const int    ellipsoid = Ellipsoid::getClassIndexStatic();
	if (!s1 || !s2 || s2->getClassIndex() != ellipsoid) return false;
	// the curvature does not depend on the centre: positions (and periodic shifts) are not needed
	const k::Ellipsoid<Real> e2 { Vector3r::Zero(), orientationOf(scene, I.getId2()).toRotationMatrix(), static_cast<const Ellipsoid*>(s2)->semiAxes };
	k::HertzRadii<Real> h;
	if (s1->getClassIndex() == ellipsoid) {
		const k::Ellipsoid<Real> e1 { Vector3r::Zero(), orientationOf(scene, I.getId1()).toRotationMatrix(), static_cast<const Ellipsoid*>(s1)->semiAxes };
		h = k::hertzEllipsoidEllipsoid(e1, e2, n);
	} else if (s1->getClassIndex() == Sphere::getClassIndexStatic()) {
		h = k::hertzSphereEllipsoid(static_cast<const Sphere*>(s1)->radius, e2, n);
	} else {
		// Wall, Box, Facet: a flat surface (Hertz's half-space; doc/contacts.md for the convention)
		h = k::hertzEllipsoidPlane(e2, n);
	}
	if (!h.contact.valid || !std::isfinite(h.radius1) || !std::isfinite(h.radius2)) return false;
	radius1 = h.radius1;
	radius2 = h.radius2;
	return true;
}

} // namespace yade
