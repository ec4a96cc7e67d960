// ellipack: Gl1_Ellipsoid (see Gl1_Ellipsoid.hpp).
#include "pkg/ellipsoid/Gl1_Ellipsoid.hpp"

#include <lib/opengl/OpenGLWrapper.hpp>

#include <cmath>

namespace yade {

YADE_PLUGIN((Gl1_Ellipsoid));

// storage of the static attributes (their defaults are set at class registration)
Real Gl1_Ellipsoid::quality;
bool Gl1_Ellipsoid::wire;
bool Gl1_Ellipsoid::stripes;
int  Gl1_Ellipsoid::solidList   = -1;
int  Gl1_Ellipsoid::stripedList = -1;
int  Gl1_Ellipsoid::wireList    = -1;
int  Gl1_Ellipsoid::listSlices  = -1;

namespace {
	// point of the unit sphere at polar angle th (from +z) and azimuth ph
	Vector3r unitPoint(Real th, Real ph) { return Vector3r(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)); }

	// one latitude band [th0, th1] of the unit sphere as a quad strip, normal = position;
	// striped: the emission of each quad depends on the octant of its centre (Gl1_Sphere's look)
	void band(Real th0, Real th1, int slices, bool striped)
	{
		const Real dph = 2 * M_PI / slices;
		if (!striped) {
			glBegin(GL_QUAD_STRIP);
			for (int j = 0; j <= slices; ++j) {
				const Vector3r p0 = unitPoint(th0, j * dph), p1 = unitPoint(th1, j * dph);
				glNormal3v(p0);
				glVertex3v(p0);
				glNormal3v(p1);
				glVertex3v(p1);
			}
			glEnd();
			return;
		}
		for (int j = 0; j < slices; ++j) {
			const Vector3r c       = unitPoint(0.5 * (th0 + th1), (j + 0.5) * dph);
			const GLfloat  dark[4] = { 0.f, 0.f, 0.f, 1.f }, lit[4] = { 0.25f, 0.25f, 0.25f, 1.f };
			glMaterialfv(GL_FRONT, GL_EMISSION, c[0] * c[1] * c[2] > 0 ? lit : dark);
			glBegin(GL_QUADS);
			for (const auto& tp : { std::make_pair(th0, j), std::make_pair(th1, j), std::make_pair(th1, j + 1), std::make_pair(th0, j + 1) }) {
				const Vector3r p = unitPoint(tp.first, tp.second * dph);
				glNormal3v(p);
				glVertex3v(p);
			}
			glEnd();
		}
		const GLfloat none[4] = { 0.f, 0.f, 0.f, 1.f };
		glMaterialfv(GL_FRONT, GL_EMISSION, none);
	}
}

void Gl1_Ellipsoid::buildLists(int slices)
{
	const int stacks = slices / 2;
	for (int* list : { &solidList, &stripedList, &wireList })
		if (*list >= 0 && glIsList(*list) == GL_TRUE) glDeleteLists(*list, 1);
	solidList = glGenLists(1);
	glNewList(solidList, GL_COMPILE);
	for (int i = 0; i < stacks; ++i)
		band(M_PI * i / stacks, M_PI * (i + 1) / stacks, slices, false);
	glEndList();
	stripedList = glGenLists(1);
	glNewList(stripedList, GL_COMPILE);
	for (int i = 0; i < stacks; ++i)
		band(M_PI * i / stacks, M_PI * (i + 1) / stacks, slices, true);
	glEndList();
	wireList = glGenLists(1);
	glNewList(wireList, GL_COMPILE);
	glutWireSphere(1.0, slices, stacks);
	glEndList();
	listSlices = slices;
}

void Gl1_Ellipsoid::go(const shared_ptr<Shape>& cm, const shared_ptr<State>&, bool wire2, const GLViewInfo&)
{
	const Vector3r& s = static_cast<const Ellipsoid*>(cm.get())->semiAxes;
	if (!(s.allFinite() && s.minCoeff() > 0)) return; // an unset shape: nothing to draw
	const int slices = std::max(8, int(std::round(24 * (std::isfinite(quality) ? quality : 1.))));
	// (re)build when the resolution changed or the lists belong to a closed context
	if (slices != listSlices || glIsList(solidList) != GL_TRUE) buildLists(slices);

	glEnable(GL_NORMALIZE); // normals scaled by the inverse transpose of diag(s)
	glColor3v(cm->color);
	glScale(s[0], s[1], s[2]);
	// poles on the longest axis (the mesh is densest there); the unit sphere is invariant
	int longest;
	s.maxCoeff(&longest);
	if (longest == 0) glRotate(Real(90), Real(0), Real(1), Real(0)); // z -> x
	else if (longest == 1)
		glRotate(Real(-90), Real(1), Real(0), Real(0)); // z -> y
	if (wire || wire2) {
		const GLboolean lit = glIsEnabled(GL_LIGHTING); // lines in the flat shape colour
		glDisable(GL_LIGHTING);
		glCallList(wireList);
		if (lit) glEnable(GL_LIGHTING);
	} else {
		glCallList(stripes ? stripedList : solidList);
	}
}

} // namespace yade

// ---- Python: make a renderer created before ellipack was imported draw ellipsoids ----------
#include <pkg/common/OpenGLRenderer.hpp>

namespace yade {
namespace {
	// OpenGLRenderer::init() collects the GlShapeFunctor classes YADE knows and rebuilds its
	// dispatchers; a renderer made when yade.qt was imported (before ellipack) lacks
	// Gl1_Ellipsoid until then. Called from the Python thread that runs the Qt event loop, so
	// no frame is being drawn meanwhile.
	void refreshRenderer(const shared_ptr<OpenGLRenderer>& renderer)
	{
		if (renderer) renderer->init();
	}
}
void registerGlPython()
{
	boost::python::def("_refreshRenderer", &refreshRenderer, boost::python::arg("renderer"),
	                   "Re-collect the shape renderers of an existing OpenGLRenderer (yade.qt.Renderer()), so that it draws ellipsoids.");
}
} // namespace yade
