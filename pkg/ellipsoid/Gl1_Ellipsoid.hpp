// ellipack: Gl1_Ellipsoid, the renderer of Ellipsoid shapes in YADE's Qt/OpenGL view.
// Built only when YADE has QT5 and Qt5Gui, GL, GLU and GLUT development files are found
// (pkg/ellipsoid/CMakeLists.txt); without them ellipack works headless as before.
#pragma once

#include "pkg/ellipsoid/Ellipsoid.hpp"

#include <pkg/common/GLDrawFunctors.hpp>

namespace yade {

/*! Draws an ellipsoid in the body frame (the renderer has applied the body's position and
 *  orientation): a unit-sphere mesh in a display list, scaled by the semi-axes. The mesh's
 *  poles lie on the longest axis, where the curvature is largest (needle tips), and its
 *  resolution follows quality. OpenGL transforms normals by the inverse transpose of the
 *  scaling, so the unit sphere's normals become the ellipsoid's (renormalised by
 *  GL_NORMALIZE). All attributes are static (shared by every ellipsoid), as Gl1_Sphere's. */
class Gl1_Ellipsoid : public GlShapeFunctor {
private:
	static int  solidList, stripedList, wireList; // display lists of the unit sphere (-1: none)
	static int  listSlices;                     // resolution the lists were built with
	static void buildLists(int slices);

public:
	void go(const shared_ptr<Shape>&, const shared_ptr<State>&, bool, const GLViewInfo&) override;
	// clang-format off
	YADE_CLASS_BASE_DOC_STATICATTRS(Gl1_Ellipsoid,GlShapeFunctor,"Renders :yref:`Ellipsoid` (ellipack) in YADE's 3D view: the ellipsoid with the shape's :yref:`color<Shape.color>`, solid or wire, optionally with octant stripes that show its rotation.",
		((Real,quality,1.0,,"Mesh resolution: the unit sphere scaled to the ellipsoid has round(24 quality) slices around the longest axis and half as many stacks (at least 8 × 4). quality > 1 for smoother large grains, < 1 for faster rendering of many."))
		((bool,wire,false,,"Draw every ellipsoid as a wire frame (as the shape's own :yref:`wire<Shape.wire>` flag and the renderer's :yref:`wire<OpenGLRenderer.wire>` do per body / globally)."))
		((bool,stripes,false,,"In solid rendering, darken alternate octants of the body frame (as :yref:`Gl1_Sphere.stripes`), so that spin about the axes is visible."))
	);
	// clang-format on
	RENDERS(Ellipsoid);
};
REGISTER_SERIALIZABLE(Gl1_Ellipsoid);

} // namespace yade
