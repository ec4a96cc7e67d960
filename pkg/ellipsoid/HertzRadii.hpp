// ellipack: ScGeom radii for YADE's Hertz–Mindlin law from the curvature of the contact
// (kernel/Hertz.hpp). Used by the ellipsoid Ig2 functors when hertzRadii is set
// (ellipack.engines(law='hertz')); doc/contacts.md, "Hertz–Mindlin".
#pragma once

#include <core/Interaction.hpp>
#include <core/Scene.hpp>

namespace yade {

/*! radius1, radius2 of the ScGeom of interaction I (body 2 an Ellipsoid; body 1 an
 *  Ellipsoid, a Sphere, or a container: Wall, Box, Facet) touching with the unit normal n
 *  (from body 1 to body 2), such that YADE's Ip2_FrictMat_FrictMat_MindlinPhys, which takes
 *  R = r1 r2/(r1 + r2) and kno = 4/3 E* √R, gets the radius R_H of Hertz's elliptical
 *  contact of the two surfaces: P = 4/3 E* √R_H δ^{3/2} (Johnson, Contact Mechanics, §4.2).
 *  Containers are flat (edges and vertices of boxes and facets too: a sharp edge has no
 *  Hertz solution, and the rigid-edge limit would give no stiffness).
 *  Returns false (radii untouched) for shapes it does not know or a degenerate result;
 *  never throws (it runs in the OpenMP loop of the InteractionLoop). */
bool hertzContactRadii(const Scene* scene, const Interaction& I, const Vector3r& n, Real& radius1, Real& radius2);

} // namespace yade
