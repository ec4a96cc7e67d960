// ellipack: ellipsoid Ig2 functors (see Ig2_Ellipsoid.hpp for the conventions).
#include "pkg/ellipsoid/Ig2_Ellipsoid.hpp"
#include "pkg/ellipsoid/kernel/Polytope.hpp"

#include <core/Interaction.hpp>
#include <core/Scene.hpp>

#include <stdexcept>

namespace yade {

YADE_PLUGIN((EllipsoidIGeomFunctor)(Ig2_Ellipsoid_Ellipsoid_ScGeom)(Ig2_Sphere_Ellipsoid_ScGeom)(Ig2_Wall_Ellipsoid_ScGeom)(Ig2_Box_Ellipsoid_ScGeom)(
        Ig2_Facet_Ellipsoid_ScGeom));

namespace kernel = ellipack::kernel;

EllipsoidIGeomFunctor::Options EllipsoidIGeomFunctor::makeOptions(const string& acc, Real tol, int maxIt, const string& who)
{
	kernel::Accuracy a;
	if (!kernel::parseAccuracy(acc, a)) {
		string names;
		for (const auto& x : kernel::accuracyNames)
			names += string(names.empty() ? "" : ", ") + "'" + x.name + "'";
		throw std::invalid_argument(who + ": accuracy must be one of " + names + ", got '" + acc + "'");
	}
	if (std::isnan(tol) || tol == 0 || tol >= 1) throw std::invalid_argument(who + ": tolerance must be in (0, 1), or negative for the preset's");
	if (maxIt == 0) throw std::invalid_argument(who + ": maxIterations must be > 0, or negative for the preset's");
	Options o = Options::preset(a);
	if (tol > 0) o.tolerance = tol;
	if (maxIt > 0) o.maxIterations = maxIt;
	return o;
}

void EllipsoidIGeomFunctor::postLoad(EllipsoidIGeomFunctor&)
{
	opt                        = makeOptions(accuracy, tolerance, maxIterations, getClassName());
	optForced                  = opt;
	optForced.separationMargin = std::numeric_limits<Real>::infinity();
}

void EllipsoidIGeomFunctor::resetCounters()
{
	nSolves.reset();
	nSeparated.reset();
	nIterations.reset();
	nNotConverged.reset();
	nDegenerate.reset();
}

kernel::Ellipsoid<Real> EllipsoidIGeomFunctor::kernelEllipsoid(const Shape* shape, const State& st, const Vector3r& shift)
{
	return kernel::Ellipsoid<Real> { st.pos + shift, st.ori.toRotationMatrix(), static_cast<const Ellipsoid*>(shape)->semiAxes };
}

// A real interaction's geom holds the previous contact normal; a collider candidate that
// was apart at its last solve holds the separating normal of that solve (see fill()).
const Vector3r* EllipsoidIGeomFunctor::warmNormal(const shared_ptr<Interaction>& c) { return c->geom ? &c->geom->cast<ScGeom>().normal : nullptr; }

bool EllipsoidIGeomFunctor::fill(
        const Result&                  r,
        Real                           radius1,
        Real                           radius2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c,
        bool                           keepHint) const
{
	nSolves += 1;
	nIterations += r.iterations;
	if (r.status == kernel::ContactStatus::IterationCap) nNotConverged += 1;
	else if (r.status == kernel::ContactStatus::Degenerate)
		nDegenerate += 1;
	else if (r.status == kernel::ContactStatus::Separated)
		nSeparated += 1;
	// invalid input (NaN state): never write it into the interaction
	if (!std::isfinite(r.distance) || !r.normal_W.allFinite()) return false;
	const bool fresh = !c->isReal();
	if (fresh && !force && r.distance > 0) {
		// Apart: no interaction. Keep the separating normal in a geom without phys (so the
		// interaction stays non-real): the next solve of this candidate starts from it, and
		// while it still separates the pair, one support evaluation per body proves the pair
		// apart, instead of a cold solve every step. Allocated once per candidate pair; saved
		// and reloaded with the scene (YADE saves interactions that have a geom).
		if (keepHint) {
			if (!c->geom) c->geom = shared_ptr<ScGeom>(new ScGeom());
			c->geom->cast<ScGeom>().normal = r.normal_W;
		}
		return false;
	}
	if (!c->geom) c->geom = shared_ptr<ScGeom>(new ScGeom());
	ScGeom& g          = c->geom->cast<ScGeom>();
	g.contactPoint     = r.point_W;
	g.penetrationDepth = -r.distance;
	g.radius1          = radius1;
	g.radius2          = radius2;
	// fresh: a new contact (no shear history, no rotation of the previous normal)
	g.precompute(state1, state2, scene, c, r.normal_W, fresh, shift2, /*avoidGranularRatcheting*/ false);
	return true;
}

bool EllipsoidIGeomFunctor::separates(
        const Vector3r& n, const Vector3r& d, const Quaternionr& ori1, const Vector3r& s1, const Quaternionr& ori2, const Vector3r& s2) const
{
	// support distances h_i(n) = |S_i R_iᵀ n| (unit n): the plane through c1 + h1 n with normal
	// n separates the bodies if c2 lies beyond it by more than h2
	if (d.dot(n) > s1.cwiseProduct(ori1.conjugate() * n).norm() + s2.cwiseProduct(ori2.conjugate() * n).norm()) {
		countSeparated();
		return true;
	}
	return false;
}

void EllipsoidIGeomFunctor::countSeparated() const
{
	nSolves += 1;
	nSeparated += 1;
}

// Reversed argument order: swap the interaction so that body 1 is the first type, as
// YADE's own Ig2 functors for two different shapes do.
#define ELLIPACK_IG2_GO_REVERSE(Klass)                                                                                                                 \
	bool Klass::goReverse(const shared_ptr<Shape>& cm1, const shared_ptr<Shape>& cm2, const State& state1, const State& state2,                     \
	                      const Vector3r& shift2, const bool& force, const shared_ptr<Interaction>& c)                                              \
	{                                                                                                                                              \
		c->swapOrder();                                                                                                                        \
		return go(cm2, cm1, state2, state1, -shift2, force, c);                                                                                \
	}

// support distance of an ellipsoid (centre c) along the outward direction m at surface point p
static inline Real supportRadius(const Vector3r& p, const Vector3r& c, const Vector3r& m) { return std::abs((p - c).dot(m)); }

// ---------------------------------------------------------------------------------------
bool Ig2_Ellipsoid_Ellipsoid_ScGeom::go(
        const shared_ptr<Shape>&       cm1,
        const shared_ptr<Shape>&       cm2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	if (!c->isReal() && !force) {
		// collider candidate: cheap rejections before any matrix is built
		const Vector3r& s1 = static_cast<const Ellipsoid*>(cm1.get())->semiAxes;
		const Vector3r& s2 = static_cast<const Ellipsoid*>(cm2.get())->semiAxes;
		const Vector3r  d  = state2.pos + shift2 - state1.pos;
		if (d.norm() > s1.maxCoeff() + s2.maxCoeff()) return false; // bounding spheres apart
		if (c->geom && separates(c->geom->cast<ScGeom>().normal, d, state1.ori, s1, state2.ori, s2)) return false;
	}
	const auto     e1 = kernelEllipsoid(cm1.get(), state1, Vector3r::Zero());
	const auto     e2 = kernelEllipsoid(cm2.get(), state2, shift2);
	const Result r = kernel::contactEllipsoidEllipsoid(e1, e2, callOptions(force), warmNormal(c));
	return fill(r, supportRadius(r.p1_W, e1.c_W, r.normal_W), supportRadius(r.p2_W, e2.c_W, r.normal_W), state1, state2, shift2, force, c);
}

ELLIPACK_IG2_GO_REVERSE(Ig2_Ellipsoid_Ellipsoid_ScGeom)

// ---------------------------------------------------------------------------------------
bool Ig2_Sphere_Ellipsoid_ScGeom::go(
        const shared_ptr<Shape>&       cm1,
        const shared_ptr<Shape>&       cm2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const Real radius = static_cast<const Sphere*>(cm1.get())->radius;
	if (!c->isReal() && !force) {
		const Vector3r& s2 = static_cast<const Ellipsoid*>(cm2.get())->semiAxes;
		const Vector3r  d  = state2.pos + shift2 - state1.pos;
		if (d.norm() > radius + s2.maxCoeff()) return false;
		if (c->geom) {
			const Vector3r& n = c->geom->cast<ScGeom>().normal;
			if (d.dot(n) > radius + s2.cwiseProduct(state2.ori.conjugate() * n).norm()) {
				countSeparated();
				return false;
			}
		}
	}
	const auto e = kernelEllipsoid(cm2.get(), state2, shift2);
	const Result r = kernel::contactSphereEllipsoid(state1.pos, radius, e, callOptions(force), warmNormal(c));
	return fill(r, radius, supportRadius(r.p2_W, e.c_W, r.normal_W), state1, state2, shift2, force, c);
}

ELLIPACK_IG2_GO_REVERSE(Ig2_Sphere_Ellipsoid_ScGeom)

// ---------------------------------------------------------------------------------------
bool Ig2_Wall_Ellipsoid_ScGeom::go(
        const shared_ptr<Shape>&       cm1,
        const shared_ptr<Shape>&       cm2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const Wall* wall = static_cast<const Wall*>(cm1.get());
	const auto  e    = kernelEllipsoid(cm2.get(), state2, shift2);
	const int   ax   = wall->axis;
	const Real  dist = e.c_W[ax] - state1.pos[ax];
	Vector3r    n    = Vector3r::Zero();
	n[ax]            = wall->sense == 0 ? (dist > 0 ? 1. : -1.) : (wall->sense > 0 ? 1. : -1.);
	const Result r   = kernel::contactPlaneEllipsoid(state1.pos, n, e);
	const Real   h   = supportRadius(r.p2_W, e.c_W, n);
	return fill(r, h, h, state1, state2, shift2, force, c, /*keepHint: closed form, nothing to warm-start*/ false);
}

ELLIPACK_IG2_GO_REVERSE(Ig2_Wall_Ellipsoid_ScGeom)

// ---------------------------------------------------------------------------------------
bool Ig2_Box_Ellipsoid_ScGeom::go(
        const shared_ptr<Shape>&       cm1,
        const shared_ptr<Shape>&       cm2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const Box* box = static_cast<const Box*>(cm1.get());
	const auto e   = kernelEllipsoid(cm2.get(), state2, shift2);
	if (!c->isReal() && !force && (e.c_W - state1.pos).norm() > box->extents.norm() + e.s.maxCoeff()) return false;
	const Result r = kernel::contactBoxEllipsoid(state1.pos, state1.ori.toRotationMatrix(), box->extents, e, callOptions(force), warmNormal(c));
	const Real   h = supportRadius(r.p2_W, e.c_W, r.normal_W);
	return fill(r, h, h, state1, state2, shift2, force, c);
}

ELLIPACK_IG2_GO_REVERSE(Ig2_Box_Ellipsoid_ScGeom)

// ---------------------------------------------------------------------------------------
bool Ig2_Facet_Ellipsoid_ScGeom::go(
        const shared_ptr<Shape>&       cm1,
        const shared_ptr<Shape>&       cm2,
        const State&                   state1,
        const State&                   state2,
        const Vector3r&                shift2,
        const bool&                    force,
        const shared_ptr<Interaction>& c)
{
	const Facet*    facet = static_cast<const Facet*>(cm1.get());
	const auto      e     = kernelEllipsoid(cm2.get(), state2, shift2);
	const Matrix3r  R     = state1.ori.toRotationMatrix();
	const Vector3r  v0    = state1.pos + R * facet->vertices[0];
	const Vector3r  v1    = state1.pos + R * facet->vertices[1];
	const Vector3r  v2    = state1.pos + R * facet->vertices[2];
	if (!c->isReal() && !force) {
		// facet's circumscribing sphere about its centroid vs the ellipsoid's bounding sphere
		const Vector3r g = (v0 + v1 + v2) / 3.;
		const Real     rf = std::sqrt(std::max({ (v0 - g).squaredNorm(), (v1 - g).squaredNorm(), (v2 - g).squaredNorm() }));
		if ((e.c_W - g).norm() > rf + e.s.maxCoeff()) return false;
	}
	const Result r = kernel::contactTriangleEllipsoid(v0, v1, v2, e, callOptions(force), warmNormal(c));
	const Real   h = supportRadius(r.p2_W, e.c_W, r.normal_W);
	// the facet's "radius" is twice the grain's, as Ig2_Facet_Sphere_ScGeom gives it 2r
	return fill(r, 2 * h, h, state1, state2, shift2, force, c);
}

ELLIPACK_IG2_GO_REVERSE(Ig2_Facet_Ellipsoid_ScGeom)

} // namespace yade
