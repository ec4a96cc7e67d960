"""Analysis of packings of ellipsoids, on plain NumPy arrays.

Everything here works on a :class:`Snapshot` (arrays only, no YADE), so it
can be tested on analytic configurations and used on saved ``.npz`` files.
:func:`snapshot_from_scene` is the only function that touches YADE.

Units are those of the snapshot (SI in our studies: lengths [m], velocities
[m/s]); fractions and order parameters are dimensionless.

Conventions
-----------
* ``semi_axes[i] = (a, b, c)`` are the semi-axes along the body axes of grain
  ``i``; a sphere of radius r has ``(r, r, r)``.
* ``rotations[i] = R_WB`` maps body to world: its columns are the body axes in
  the world frame, so the grain is ``{x : |S^-1 R^T (x - c)| <= 1}`` with
  ``S = diag(a, b, c)``, i.e. the image of the unit ball under
  ``x = c + R S u``.
* ``contact_pairs`` are indices into the grain arrays (not YADE ids), and only
  grain--grain contacts; contacts with walls/facets are listed separately in
  ``wall_contacts`` (index of the grain, one entry per contact).
* Windows are axis-aligned boxes ``(lo, hi)``.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

__all__ = [
    "Snapshot", "ellipsoid_volume", "equivalent_diameter", "aabb_half_extents",
    "default_window", "volume_inside_window", "packing_fraction", "void_ratio",
    "packing_fraction_profile", "contact_counts", "find_rattlers",
    "coordination", "rdf", "symmetry_axes", "orientation_order",
    "fabric_tensor", "summary", "write_json", "write_csv", "write_summary_csvs",
    "snapshot_from_scene",
]


# --------------------------------------------------------------------------
# data model
# --------------------------------------------------------------------------

@dataclass
class Snapshot:
    """State of a packing: N grains, M grain--grain contacts.

    Optional arrays default to zeros/empty of the right shape, so a snapshot
    can be built from centres and shapes alone.
    """

    ids: np.ndarray                      # (N,) int, YADE body ids
    centers: np.ndarray                  # (N,3) [m]
    semi_axes: np.ndarray                # (N,3) [m], along body axes
    rotations: np.ndarray                # (N,3,3) R_WB, columns = body axes
    family: Optional[np.ndarray] = None  # (N,) int
    velocities: Optional[np.ndarray] = None       # (N,3) [m/s]
    contact_pairs: Optional[np.ndarray] = None    # (M,2) int, grain indices
    contact_normals: Optional[np.ndarray] = None  # (M,3), unit, from 1 to 2
    contact_points: Optional[np.ndarray] = None   # (M,3) [m]
    container: Optional[dict] = None
    gravity_axis: int = 2
    wall_contacts: Optional[np.ndarray] = None    # (K,) int, grain indices

    def __post_init__(self):
        self.centers = np.asarray(self.centers, dtype=float).reshape(-1, 3)
        n = len(self.centers)
        self.ids = (np.arange(n) if self.ids is None
                    else np.asarray(self.ids, dtype=np.int64).reshape(n))
        self.semi_axes = np.asarray(self.semi_axes, dtype=float).reshape(n, 3)
        if self.rotations is None:
            self.rotations = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        self.rotations = np.asarray(self.rotations, dtype=float).reshape(n, 3, 3)
        self.family = (np.zeros(n, dtype=np.int64) if self.family is None
                       else np.asarray(self.family, dtype=np.int64).reshape(n))
        self.velocities = (np.zeros((n, 3)) if self.velocities is None
                           else np.asarray(self.velocities, dtype=float).reshape(n, 3))
        self.contact_pairs = (np.zeros((0, 2), dtype=np.int64) if self.contact_pairs is None
                              else np.asarray(self.contact_pairs, dtype=np.int64).reshape(-1, 2))
        m = len(self.contact_pairs)
        self.contact_normals = (np.full((m, 3), np.nan) if self.contact_normals is None
                                else np.asarray(self.contact_normals, dtype=float).reshape(m, 3))
        self.contact_points = (np.full((m, 3), np.nan) if self.contact_points is None
                               else np.asarray(self.contact_points, dtype=float).reshape(m, 3))
        self.wall_contacts = (np.zeros(0, dtype=np.int64) if self.wall_contacts is None
                              else np.asarray(self.wall_contacts, dtype=np.int64).reshape(-1))
        self.gravity_axis = int(self.gravity_axis)

    @property
    def n_grains(self) -> int:
        return len(self.centers)

    @property
    def n_contacts(self) -> int:
        return len(self.contact_pairs)

    def subset(self, mask) -> "Snapshot":
        """Grains selected by ``mask`` (bool or index array), with the contacts
        among them re-indexed; wall contacts of kept grains are kept."""
        idx = np.arange(self.n_grains)[mask]
        new = -np.ones(self.n_grains, dtype=np.int64)
        new[idx] = np.arange(len(idx))
        keep = (new[self.contact_pairs] >= 0).all(axis=1) if self.n_contacts else np.zeros(0, bool)
        wk = new[self.wall_contacts] if len(self.wall_contacts) else self.wall_contacts
        return Snapshot(self.ids[idx], self.centers[idx], self.semi_axes[idx],
                        self.rotations[idx], self.family[idx], self.velocities[idx],
                        new[self.contact_pairs[keep]], self.contact_normals[keep],
                        self.contact_points[keep], self.container, self.gravity_axis,
                        wk[wk >= 0])

    def to_npz(self, path) -> None:
        """Save to a compressed ``.npz`` (container stored as JSON text)."""
        np.savez_compressed(
            path, ids=self.ids, centers=self.centers, semi_axes=self.semi_axes,
            rotations=self.rotations, family=self.family, velocities=self.velocities,
            contact_pairs=self.contact_pairs, contact_normals=self.contact_normals,
            contact_points=self.contact_points, wall_contacts=self.wall_contacts,
            gravity_axis=np.int64(self.gravity_axis),
            container=np.array(json.dumps(_jsonable(self.container))))

    @classmethod
    def from_npz(cls, path) -> "Snapshot":
        with np.load(path, allow_pickle=False) as z:
            kw = {k: z[k] for k in z.files if k not in ("container", "gravity_axis")}
            container = json.loads(str(z["container"])) if "container" in z.files else None
            g = int(z["gravity_axis"]) if "gravity_axis" in z.files else 2
        return cls(container=container, gravity_axis=g, **kw)


# --------------------------------------------------------------------------
# single-grain geometry
# --------------------------------------------------------------------------

def ellipsoid_volume(semi_axes) -> np.ndarray:
    """Volume 4/3 pi a b c [m^3] of ellipsoids with semi-axes (..., 3)."""
    s = np.asarray(semi_axes, dtype=float)
    return 4.0 / 3.0 * np.pi * np.prod(s, axis=-1)


def equivalent_diameter(semi_axes) -> np.ndarray:
    """Volume-equivalent sphere diameter d = 2 (a b c)^(1/3) [m]."""
    s = np.asarray(semi_axes, dtype=float)
    return 2.0 * np.cbrt(np.prod(s, axis=-1))


def aabb_half_extents(semi_axes, rotations) -> np.ndarray:
    """Half-extents (N,3) of the axis-aligned bounding boxes of ellipsoids.

    h_i = sqrt(sum_j (R_ij s_j)^2), which is also the exact support distance
    of the ellipsoid along world axis i.
    """
    B = np.asarray(rotations, float) * np.asarray(semi_axes, float)[..., None, :]
    return np.sqrt(np.einsum("...ij,...ij->...i", B, B))


# --------------------------------------------------------------------------
# windows and volumes
# --------------------------------------------------------------------------

def _grain_bounds(snap: Snapshot):
    h = aabb_half_extents(snap.semi_axes, snap.rotations)
    return snap.centers - h, snap.centers + h


def default_window(snap: Snapshot, margin: Optional[float] = None, margin_diameters: float = 2.0):
    """Interior measurement window ``(lo, hi)`` away from walls and free top.

    The window is the container shrunk by ``margin`` (default
    ``margin_diameters`` times the mean equivalent diameter: with the largest one,
    a mixture of sizes 1 : 5 in a container a few large grains wide has no
    interior left) on every side;
    along the gravity axis its top is the top of the pack (highest grain
    extremity, if lower than the container top) minus the margin.  For a
    cylinder the lateral extent is the square inscribed in the shrunk circle
    (half-side (R - margin)/sqrt(2)).  Without a container the grains'
    overall bounding box is shrunk the same way.
    """
    if margin is None:
        margin = margin_diameters * float(np.mean(equivalent_diameter(snap.semi_axes)))
    glo, ghi = _grain_bounds(snap)
    c = snap.container
    if c is None:
        lo, hi = glo.min(axis=0), ghi.max(axis=0)
    elif c["kind"] == "box":
        lo, hi = np.asarray(c["lo"], float).copy(), np.asarray(c["hi"], float).copy()
    elif c["kind"] == "cylinder":
        cx, cy = c["center"]
        r = float(c["radius"])
        lo = np.array([cx - r, cy - r, c["zlo"]], float)
        hi = np.array([cx + r, cy + r, c["zhi"]], float)
    else:
        raise ValueError(f"unknown container kind {c['kind']!r}")
    g = snap.gravity_axis
    hi[g] = min(hi[g], ghi[:, g].max())
    lo, hi = lo + margin, hi - margin
    if c is not None and c["kind"] == "cylinder":
        half = (float(c["radius"]) - margin) / np.sqrt(2.0)
        ctr = np.asarray(c["center"], float)
        lat = [a for a in range(3) if a != 2]
        lo[lat], hi[lat] = ctr - half, ctr + half
    if np.any(hi <= lo):
        raise ValueError(f"empty default window lo={lo} hi={hi}: the margin {margin} m leaves no interior "
                         "(pass a smaller margin or an explicit window)")
    return lo, hi


def _cap_fraction(t):
    """Fraction of the unit ball on the side u.w > t of a plane (|w| = 1).

    Cap volume pi (1 - t)^2 (2 + t) / 3 over 4 pi / 3.
    """
    t = np.clip(t, -1.0, 1.0)
    return (1.0 - t) ** 2 * (2.0 + t) / 4.0


def _disk_polygon_area(verts, rho):
    """Area of the disk |x| <= rho intersected with the convex polygon
    ``verts`` (..., n, 2), either orientation.

    Sum over the edges (a, b) of the signed area of disk ∩ triangle(0, a, b):
    the part of the edge inside the circle contributes a triangle, the parts
    outside a circular sector.
    """
    a = verts
    b = np.roll(verts, -1, axis=-2)
    d = b - a
    r2 = (rho ** 2)[..., None]
    A = np.einsum("...i,...i->...", d, d)
    Bh = np.einsum("...i,...i->...", a, d)
    C = np.einsum("...i,...i->...", a, a) - r2
    disc = Bh ** 2 - A * C
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = np.clip(np.where(disc > 0, (-Bh - sq) / A, 0.0), 0.0, 1.0)
        s2 = np.clip(np.where(disc > 0, (-Bh + sq) / A, 0.0), 0.0, 1.0)
    p1 = a + s1[..., None] * d
    p2 = a + s2[..., None] * d

    def cross(p, q):
        return p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0]

    def sector(p, q):
        return 0.5 * r2 * np.arctan2(cross(p, q), p[..., 0] * q[..., 0] + p[..., 1] * q[..., 1])

    return np.abs((sector(a, p1) + 0.5 * cross(p1, p2) + sector(p2, b)).sum(axis=-1))


def _box_fraction_slices(B, c, lo, hi, n_gauss=16, chunk=128):
    """Fraction of each ellipsoid x = c + B u (|u| <= 1) inside box [lo, hi].

    In the unit ball the box is the slab set t_lo_k <= w_k.u <= t_hi_k (w_k
    unit rows of B).  Slices normal to w_0 are disks of radius sqrt(1 - z^2)
    and the other two slabs cut each one along a parallelogram whose
    vertices move linearly with z: the slice area is exact
    (:func:`_disk_polygon_area`).  It is smooth in z except where a vertex
    crosses the circle or an edge touches it (roots of quadratics in z,
    computed); between those breakpoints a ``n_gauss``-point Gauss--Legendre
    rule after the substitution z = z0 + dz tau^2 (3 - 2 tau), which removes
    the (z - z*)^(3/2) endpoint behaviour, integrates the area.
    """
    x, wq = np.polynomial.legendre.leggauss(n_gauss)
    tau = 0.5 * (x + 1.0)
    phi, dphi = tau * tau * (3.0 - 2.0 * tau), 3.0 * tau * (1.0 - tau) * wq
    far = 2.0                   # |t| >= 1: plane misses the ball; keep vertices finite
    out = np.empty(len(c))
    for s in range(0, len(c), chunk):
        Bc, cc = B[s:s + chunk], c[s:s + chunk]
        h = np.linalg.norm(Bc, axis=2)
        w = Bc / h[..., None]
        tlo = np.clip((lo - cc) / h, -far, far)
        thi = np.clip((hi - cc) / h, -far, far)
        w0 = w[:, 0]
        helper = np.where(np.abs(w0[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        e1 = np.cross(w0, helper)
        e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
        e2 = np.cross(w0, e1)
        beta = np.einsum("gkj,gj->gk", w[:, 1:], w0)
        P = np.stack([np.einsum("gkj,gj->gk", w[:, 1:], e1),
                      np.einsum("gkj,gj->gk", w[:, 1:], e2)], axis=-1)
        Pinv = np.linalg.inv(P)
        # parallelogram (lo1,lo2), (hi1,lo2), (hi1,hi2), (lo1,hi2): v = P^-1 (t - z beta)
        T = np.stack([np.stack([tlo[:, 1], tlo[:, 2]], -1), np.stack([thi[:, 1], tlo[:, 2]], -1),
                      np.stack([thi[:, 1], thi[:, 2]], -1), np.stack([tlo[:, 1], thi[:, 2]], -1)],
                     axis=1)
        V0 = np.einsum("gij,gvj->gvi", Pinv, T)
        V1 = np.broadcast_to(-np.einsum("gij,gj->gi", Pinv, beta)[:, None, :], V0.shape)
        za = np.maximum(-1.0, tlo[:, 0])
        zb = np.maximum(za, np.minimum(1.0, thi[:, 0]))
        # breakpoints: |V0 + z V1|^2 = 1 - z^2 ; (t - z beta)^2 = |p|^2 (1 - z^2)
        pn2 = np.einsum("gki,gki->gk", P, P)
        qa = np.concatenate([np.einsum("gvi,gvi->gv", V1, V1) + 1.0, np.ones((len(cc), 4))], 1)
        qb = np.concatenate([2.0 * np.einsum("gvi,gvi->gv", V0, V1),
                             -2.0 * tlo[:, 1:] * beta, -2.0 * thi[:, 1:] * beta], 1)
        qc = np.concatenate([np.einsum("gvi,gvi->gv", V0, V0) - 1.0,
                             tlo[:, 1:] ** 2 - pn2, thi[:, 1:] ** 2 - pn2], 1)
        disc = qb * qb - 4.0 * qa * qc
        sq = np.sqrt(np.maximum(disc, 0.0))
        roots = np.concatenate([(-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)], 1)
        roots = np.where(np.concatenate([disc, disc], 1) > 0, roots, za[:, None])
        roots = np.clip(roots, za[:, None], zb[:, None])
        zs = np.sort(np.concatenate([za[:, None], roots, zb[:, None]], 1), axis=1)
        z0, dz = zs[:, :-1, None], np.diff(zs, axis=1)[..., None]
        z = z0 + dz * phi                                   # (g, pieces, n_gauss)
        rho = np.sqrt(np.maximum(1.0 - z * z, 0.0))
        verts = V0[:, None, None] + z[..., None, None] * V1[:, None, None]
        area = _disk_polygon_area(verts, rho)
        out[s:s + chunk] = (area * dz * dphi).sum(axis=(1, 2)) / (4.0 * np.pi / 3.0)
    return out


def volume_inside_window(snap: Snapshot, lo, hi, n_gauss: int = 16, per_grain: bool = False):
    """Volume [m^3] of the grain parts inside the axis-aligned box [lo, hi].

    Method, per grain (h = exact support distances along the world axes,
    :func:`aabb_half_extents`):

    * entirely inside (c - h >= lo and c + h <= hi) or separated along one
      axis: exact (full volume or 0);
    * crossed by exactly one window plane: exact closed form, the spherical
      cap of the unit ball cut at t / |S R^T m| (``_cap_fraction``);
    * crossed by two or more planes (window edges and corners): slices of
      the unit ball with exact disk-parallelogram areas, integrated by
      Gauss--Legendre between the computed breakpoints
      (``_box_fraction_slices``).  **Accuracy** with the default
      ``n_gauss=16``: absolute error of each grain's volume fraction below
      1e-7 (2e-8 measured against the closed form on 2000 random
      single-plane cuts; 8 nodes give 5e-6, 32 give 5e-11); checked against
      Monte Carlo on corner cuts in ``tests/python/test_analysis.py``.

    Returns the total volume, or the per-grain volumes (N,) if ``per_grain``.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = snap.centers
    h = aabb_half_extents(snap.semi_axes, snap.rotations)
    vol = ellipsoid_volume(snap.semi_axes)
    frac = np.zeros(len(c))
    cut_lo = (c - h < lo) & (c + h > lo)        # plane x_k = lo_k crosses grain
    cut_hi = (c - h < hi) & (c + h > hi)
    apart = ((c + h <= lo) | (c - h >= hi)).any(axis=1)
    ncut = cut_lo.sum(axis=1) + cut_hi.sum(axis=1)
    inside = (ncut == 0) & ~apart
    frac[inside] = 1.0
    one = (ncut == 1) & ~apart
    if one.any():
        i = np.nonzero(one)[0]
        k = np.argmax(cut_lo[i] | cut_hi[i], axis=1)
        is_lo = cut_lo[i, k]
        plane = np.where(is_lo, lo[k], hi[k])
        t = (plane - c[i, k]) / h[i, k]
        # keep x_k > lo (cap beyond t) or x_k < hi (complement of that cap)
        frac[i] = np.where(is_lo, _cap_fraction(t), 1.0 - _cap_fraction(t))
    many = (ncut >= 2) & ~apart
    if many.any():
        i = np.nonzero(many)[0]
        B = snap.rotations[i] * snap.semi_axes[i][:, None, :]
        frac[i] = _box_fraction_slices(B, c[i], lo, hi, n_gauss)
    v = frac * vol
    return v if per_grain else float(v.sum())


def packing_fraction(snap: Snapshot, window=None, **kw) -> float:
    """Solid fraction phi = V_solid / V_window in an axis-aligned window.

    ``window`` is ``(lo, hi)``; default :func:`default_window` (container
    shrunk by two largest equivalent diameters, top below the pack surface),
    so wall layering and the loose free surface are excluded.  Grain volumes
    are cut exactly by the window, see :func:`volume_inside_window` (``kw``
    goes there).
    """
    lo, hi = default_window(snap) if window is None else window
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return volume_inside_window(snap, lo, hi, **kw) / float(np.prod(hi - lo))


def void_ratio(snap_or_phi, window=None, **kw) -> float:
    """Void ratio e = (1 - phi) / phi, from a snapshot (see
    :func:`packing_fraction`) or directly from a packing fraction."""
    phi = (float(snap_or_phi) if np.isscalar(snap_or_phi)
           else packing_fraction(snap_or_phi, window, **kw))
    return (1.0 - phi) / phi


def packing_fraction_profile(snap: Snapshot, axis: Optional[int] = None, nbins: int = 20,
                             extent=None, window=None, **kw):
    """Packing fraction in ``nbins`` slabs stacked along ``axis``.

    Laterally the slabs span ``window`` (default :func:`default_window`, i.e.
    away from the side walls); along ``axis`` (default the gravity axis) they
    cover ``extent = (zmin, zmax)``, default from the lowest to the highest
    grain extremity, so the wall layering at the bottom and the free surface
    show up.  Returns ``(z_centres, phi)`` ([m], [-]).
    """
    axis = snap.gravity_axis if axis is None else int(axis)
    lo, hi = default_window(snap) if window is None else window
    lo, hi = np.asarray(lo, float).copy(), np.asarray(hi, float).copy()
    if extent is None:
        glo, ghi = _grain_bounds(snap)
        extent = (glo[:, axis].min(), ghi[:, axis].max())
    edges = np.linspace(extent[0], extent[1], nbins + 1)
    phi = np.empty(nbins)
    for b in range(nbins):
        lo[axis], hi[axis] = edges[b], edges[b + 1]
        phi[b] = volume_inside_window(snap, lo, hi, **kw) / float(np.prod(hi - lo))
    return 0.5 * (edges[1:] + edges[:-1]), phi


# --------------------------------------------------------------------------
# contacts
# --------------------------------------------------------------------------

def contact_counts(snap: Snapshot, walls: bool = False) -> np.ndarray:
    """Contacts per grain (N,): grain--grain, plus grain--wall if ``walls``."""
    n = snap.n_grains
    k = np.bincount(snap.contact_pairs.ravel(), minlength=n)
    if walls:
        k = k + np.bincount(snap.wall_contacts, minlength=n)
    return k


def find_rattlers(n_grains: int, pairs, min_contacts: int = 4, wall_counts=None) -> np.ndarray:
    """Boolean mask of rattlers, removed iteratively.

    A grain with fewer than ``min_contacts`` contacts cannot be in stable
    mechanical equilibrium in 3D (frictionless: d + 1 = 4, Donev, Torquato &
    Stillinger 2004, PRE 71 011105); removing it can leave neighbours below
    the threshold, so removal repeats until no grain changes.  ``wall_counts``
    (N,) adds contacts with fixed walls, which never get removed.
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    extra = np.zeros(n_grains, np.int64) if wall_counts is None else np.asarray(wall_counts)
    rattler = np.zeros(n_grains, dtype=bool)
    while True:
        live = ~(rattler[pairs[:, 0]] | rattler[pairs[:, 1]])
        k = np.bincount(pairs[live].ravel(), minlength=n_grains) + extra
        new = (k < min_contacts) & ~rattler
        if not new.any():
            return rattler
        rattler |= new


def coordination(snap: Snapshot, exclude_rattlers: bool = True, min_contacts: int = 2,
                 walls: bool = True, window=None) -> dict:
    """Mean coordination number and contact-number distribution.

    * ``Z_all`` = 2 M / N: grain--grain contacts over all grains;
    * ``Z_with_walls``: each grain's grain--grain plus wall contacts, averaged;
    * ``Z_nonrattler``: rattlers (:func:`find_rattlers`, threshold
      ``min_contacts``, wall contacts counting as constraints iff ``walls``)
      are removed iteratively and Z is averaged over the remaining grains,
      counting only contacts between them (the usual "Z of the backbone");
    * ``Z_mechanical`` = (2C - N1) / (N - N0 - N1), Thornton 2000,
      Geotechnique 50(1) 43-53 (N0, N1: grains with 0 and 1 contacts);
    * ``Z`` is ``Z_nonrattler`` if ``exclude_rattlers`` else ``Z_all``
      (with walls counted if ``walls``).

    Defaults (``min_contacts=2``, ``walls=True``): a frictional grain settled under
    gravity needs at least two contacts to be held, and the container's walls and
    floor hold grains as well as grains do. (The frictionless isostatic rule is
    ``min_contacts=4, walls=False``; applied to a wall-supported frictional pack it
    prunes the contact graph from the walls inwards and can leave no grain at all.)

    Grains near walls: their wall contacts are kept out of Z unless
    ``walls=True``.  With ``window`` (``(lo, hi)``, or ``'default'`` for
    :func:`default_window`) only grains whose centres lie in the window are
    averaged; their contacts with grains outside still count and rattlers are
    found on the whole packing first, so the window only selects, never cuts
    the contact graph.

    ``distribution`` is the histogram of contact numbers of the averaged
    grains (all of them, rattlers included): ``k``, ``count``, ``fraction``.
    """
    n = snap.n_grains
    wc = np.bincount(snap.wall_contacts, minlength=n)
    k_gg = contact_counts(snap)
    k_w = k_gg + wc
    rattler = find_rattlers(n, snap.contact_pairs, min_contacts, wc if walls else None)
    live = ~(rattler[snap.contact_pairs[:, 0]] | rattler[snap.contact_pairs[:, 1]])
    k_nr = np.bincount(snap.contact_pairs[live].ravel(), minlength=n) + (wc if walls else 0)
    sel = np.ones(n, bool)
    if window is not None:
        lo, hi = default_window(snap) if isinstance(window, str) else window
        sel = ((snap.centers >= lo) & (snap.centers <= hi)).all(axis=1)
    k_sel = (k_w if walls else k_gg)[sel]
    nsel = int(sel.sum())
    n0, n1 = int((k_sel == 0).sum()), int((k_sel == 1).sum())
    mean = lambda a: float(a.mean()) if len(a) else float("nan")
    z_all = mean(k_gg[sel])
    z_nr = mean(k_nr[sel & ~rattler])
    denom = nsel - n0 - n1
    hist = np.bincount(k_sel) if nsel else np.zeros(1, np.int64)
    return {
        "Z": z_nr if exclude_rattlers else mean(k_sel),
        "Z_all": z_all,
        "Z_with_walls": mean(k_w[sel]),
        "Z_nonrattler": z_nr,
        "Z_mechanical": (float(k_sel.sum() - n1) / denom) if denom > 0 else float("nan"),
        "n_grains": nsel,
        "n_contacts": snap.n_contacts,
        "n_wall_contacts": int(len(snap.wall_contacts)),
        "n_rattlers": int((rattler & sel).sum()),
        "rattler_fraction": float((rattler & sel).sum() / nsel) if nsel else float("nan"),
        "min_contacts": int(min_contacts),
        "walls_counted": bool(walls),
        "rattler_mask": rattler,
        "counts": k_sel,
        "distribution": {"k": np.arange(len(hist)), "count": hist,
                         "fraction": hist / max(nsel, 1)},
    }


# --------------------------------------------------------------------------
# structure
# --------------------------------------------------------------------------

def rdf(snap: Snapshot, dr: Optional[float] = None, rmax: Optional[float] = None,
        window=None) -> dict:
    """Radial distribution function g(r) of the grain centres.

    ``d`` is the mean equivalent diameter 2 (a b c)^(1/3); defaults
    ``dr = 0.02 d`` and ``rmax = min(5 d, a quarter of the smallest window
    side)``.  Sampling region W = ``window`` (default :func:`default_window`,
    away from walls and the free surface), number density rho = N_W / |W|.
    Only centres at least ``rmax`` inside W are reference particles, so every
    shell lies in W and no edge correction is needed; then

        g(r_k) = n_k / (N_ref rho 4/3 pi (r_{k+1}^3 - r_k^3)),

    which is 1 for an ideal gas.  Pairs are counted with
    ``cKDTree.count_neighbors``.  ``coordination_integral`` is the running
    number of neighbours rho * integral g 4 pi r^2 dr (= cumulative n / N_ref).
    """
    d = float(np.mean(equivalent_diameter(snap.semi_axes)))
    lo, hi = default_window(snap) if window is None else window
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    dr = 0.02 * d if dr is None else float(dr)
    if rmax is None:
        rmax = min(5.0 * d, 0.25 * float(np.min(hi - lo)))
    nb = int(np.floor(rmax / dr + 1e-9))
    edges = dr * np.arange(nb + 1)
    c = snap.centers
    in_w = ((c >= lo) & (c <= hi)).all(axis=1)
    rho = in_w.sum() / float(np.prod(hi - lo))
    rmax = edges[-1]
    ref = ((c >= lo + rmax) & (c <= hi - rmax)).all(axis=1)
    n_ref = int(ref.sum())
    if n_ref == 0:
        raise ValueError("no reference particle: rmax too large for the window")
    cum = cKDTree(c).count_neighbors(cKDTree(c[ref]), edges).astype(float)
    cum -= n_ref                      # self pairs at distance 0
    n_k = np.diff(cum)
    shell = 4.0 / 3.0 * np.pi * np.diff(edges ** 3)
    g = n_k / (n_ref * rho * shell)
    r = 0.5 * (edges[1:] + edges[:-1])
    return {"r": r, "g": g, "r_over_d": r / d, "edges": edges, "dr": dr, "rmax": rmax,
            "d_mean": d, "number_density": float(rho), "n_reference": n_ref,
            "coordination_integral": cum[1:] / n_ref}


def symmetry_axes(semi_axes, rotations, rel_tol: float = 1e-3):
    """Unit symmetry axis of each grain in the world frame, and a validity mask.

    The axis is the body axis of the longest semi-axis for prolate grains
    (two shorter axes equal within ``rel_tol``) and for triaxial grains, and
    of the shortest semi-axis for oblate grains (two longer equal).  Spheres
    (all equal) have no axis: mask False.
    """
    s = np.asarray(semi_axes, float)
    R = np.asarray(rotations, float)
    order = np.argsort(s, axis=1)
    ss = np.take_along_axis(s, order, axis=1)          # ascending
    eq_low = (ss[:, 1] - ss[:, 0]) <= rel_tol * ss[:, 2]
    eq_high = (ss[:, 2] - ss[:, 1]) <= rel_tol * ss[:, 2]
    sphere = eq_low & eq_high
    oblate = eq_high & ~eq_low
    k = np.where(oblate, order[:, 0], order[:, 2])
    u = np.take_along_axis(R, k[:, None, None].repeat(3, axis=1), axis=2)[..., 0]
    return u, ~sphere


def orientation_order(snap: Snapshot, axis: Optional[int] = None, rel_tol: float = 1e-3) -> dict:
    """Nematic order of the grains' symmetry axes (see :func:`symmetry_axes`).

    ``S = <P2(cos theta)> = <(3 cos^2 theta - 1)/2>`` with theta the angle to
    world axis ``axis`` (default the gravity axis): 1 all along it, -1/2 all
    perpendicular, 0 isotropic (std 1/sqrt(5 N)).  ``Q = <(3 u u - I)/2>``
    is the nematic tensor; its largest eigenvalue ``lambda_max`` is the
    usual order parameter independent of a reference axis and its
    eigenvector is the ``director``.  Spheres are left out (``n_used``).
    """
    axis = snap.gravity_axis if axis is None else int(axis)
    u, ok = symmetry_axes(snap.semi_axes, snap.rotations, rel_tol)
    u = u[ok]
    if len(u) == 0:
        nan3 = np.full(3, np.nan)
        return {"S": float("nan"), "Q": np.full((3, 3), np.nan), "lambda_max": float("nan"),
                "director": nan3, "n_used": 0, "axis": axis}
    cos = u[:, axis]
    S = float(np.mean(1.5 * cos ** 2 - 0.5))
    Q = 1.5 * np.einsum("ni,nj->ij", u, u) / len(u) - 0.5 * np.eye(3)
    w, v = np.linalg.eigh(Q)
    director = v[:, -1] * np.sign(v[axis, -1] or 1.0)
    return {"S": S, "Q": Q, "lambda_max": float(w[-1]), "eigenvalues": w,
            "director": director, "n_used": int(len(u)), "axis": axis}


def fabric_tensor(snap: Snapshot, normals=None) -> dict:
    """Contact-normal fabric F = <n (x) n> (trace 1) and its anisotropy.

    With F' = F - I/3 the deviator, ``a_ij = 15/2 F'_ij`` are the
    coefficients of the second-order fit E(n) = (1 + a_ij n_i n_j) / (4 pi)
    of the normal distribution (Rothenburg & Bathurst 1989, Geotechnique
    39(4) 601-614); ``a = sqrt(2/3 a_ij a_ij)`` is its scalar magnitude
    (for an axisymmetric fabric about z, E = (1 + a P2(cos theta))/(4 pi)),
    ``J2 = 1/2 F'_ij F'_ij``, and ``a_vertical = a_gg`` (gravity axis g) is
    > 0 when contacts are preferentially vertical.  Grain--grain contacts
    only (or ``normals`` (M,3) given).
    """
    n = snap.contact_normals if normals is None else np.asarray(normals, float)
    n = n[np.isfinite(n).all(axis=1)]
    if len(n) == 0:
        raise ValueError("no contact normals")
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    F = np.einsum("mi,mj->ij", n, n) / len(n)
    Fd = F - np.trace(F) / 3.0 * np.eye(3)
    a_ij = 7.5 * Fd
    w, v = np.linalg.eigh(F)
    g = snap.gravity_axis
    return {"F": F, "eigenvalues": w, "eigenvectors": v, "deviator": Fd, "a_ij": a_ij,
            "a": float(np.sqrt(2.0 / 3.0 * np.sum(a_ij * a_ij))),
            "J2": float(0.5 * np.sum(Fd * Fd)), "a_vertical": float(a_ij[g, g]),
            "n_contacts": int(len(n))}


# --------------------------------------------------------------------------
# summary and files
# --------------------------------------------------------------------------

def summary(snap: Snapshot, window=None, nbins_profile: int = 20, arrays: bool = True) -> dict:
    """All scalar measures of a packing in one dict (JSON-ready with
    :func:`write_json`).  With ``arrays`` also g(r), the contact-number
    distribution and the packing profile."""
    lo, hi = default_window(snap) if window is None else (np.asarray(window[0], float),
                                                           np.asarray(window[1], float))
    d = equivalent_diameter(snap.semi_axes)
    s = np.sort(snap.semi_axes, axis=1)
    phi = packing_fraction(snap, (lo, hi))
    fam, fam_n = np.unique(snap.family, return_counts=True)
    out = {
        "n_grains": snap.n_grains, "n_contacts": snap.n_contacts,
        "families": {int(f): int(k) for f, k in zip(fam, fam_n)},
        "d_mean": float(d.mean()), "d_min": float(d.min()), "d_max": float(d.max()),
        "aspect_ratio_mean": float(np.mean(s[:, 2] / s[:, 0])),
        "window": {"lo": lo, "hi": hi},
        "packing_fraction": phi, "void_ratio": (1.0 - phi) / phi,
    }
    co = coordination(snap)
    out["coordination"] = {k: v for k, v in co.items()
                           if k not in ("rattler_mask", "counts", "distribution")}
    oo = orientation_order(snap)
    out["orientation"] = {k: oo[k] for k in ("S", "lambda_max", "director", "n_used")}
    if np.isfinite(snap.contact_normals).all(axis=1).any():
        fb = fabric_tensor(snap)
        out["fabric"] = {k: fb[k] for k in ("F", "a", "J2", "a_vertical")}
    if arrays:
        out["coordination"]["distribution"] = co["distribution"]
        try:
            g = rdf(snap, window=(lo, hi))
            out["rdf"] = {k: g[k] for k in ("r", "g", "dr", "d_mean", "n_reference")}
        except ValueError:
            out["rdf"] = None
        z, p = packing_fraction_profile(snap, nbins=nbins_profile, window=(lo, hi))
        out["profile"] = {"axis": snap.gravity_axis, "z": z, "phi": p}
    return out


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None                       # JSON has no NaN
    return x


def write_json(d: dict, path) -> None:
    """Write a (nested) dict with NumPy values as JSON (NaN -> null)."""
    with open(path, "w") as f:
        json.dump(_jsonable(d), f, indent=1)


def write_csv(path, columns: dict, comment: Optional[str] = None) -> None:
    """Write equal-length 1-D arrays as CSV columns, header = dict keys
    (e.g. ``{'r_m': r, 'g': g}``); ``comment`` lines start with '#'."""
    names = list(columns)
    cols = [np.asarray(columns[k]).ravel() for k in names]
    if len({len(c) for c in cols}) > 1:
        raise ValueError("columns of different lengths")
    with open(path, "w", newline="") as f:
        if comment:
            for line in comment.splitlines():
                f.write(f"# {line}\n")
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*cols):
            w.writerow([v.item() if isinstance(v, np.generic) else v for v in row])


def write_summary_csvs(summ: dict, prefix) -> list:
    """Write the arrays of a :func:`summary` as ``<prefix>_rdf.csv`` (r [m],
    r/d, g), ``<prefix>_coordination.csv`` (k, count, fraction) and
    ``<prefix>_profile.csv`` (z [m], phi); returns the paths written."""
    out = []
    if summ.get("rdf"):
        r = np.asarray(summ["rdf"]["r"])
        out.append(f"{prefix}_rdf.csv")
        write_csv(out[-1], {"r_m": r, "r_over_d": r / summ["rdf"]["d_mean"], "g": summ["rdf"]["g"]},
                  comment=f"g(r), dr = {summ['rdf']['dr']:.6g} m, "
                          f"{summ['rdf']['n_reference']} reference grains")
    dist = summ.get("coordination", {}).get("distribution")
    if dist is not None:
        out.append(f"{prefix}_coordination.csv")
        write_csv(out[-1], dist, comment="contact numbers of the grains (rattlers included)")
    if summ.get("profile"):
        out.append(f"{prefix}_profile.csv")
        write_csv(out[-1], {"z_m": summ["profile"]["z"], "phi": summ["profile"]["phi"]},
                  comment=f"packing fraction in slabs along axis {summ['profile']['axis']}")
    return out


# --------------------------------------------------------------------------
# YADE adapter
# --------------------------------------------------------------------------

def snapshot_from_scene(O=None, container=None, families=None, gravity_axis: int = 2) -> Snapshot:
    """Snapshot of the current YADE scene.

    Grains are the dynamic bodies whose shape is ``Ellipsoid`` (semi-axes
    ``shape.semiAxes``, body frame) or ``Sphere`` (``shape.radius``); other
    bodies (walls, facets, clumps, and grains that are not ``dynamic`` --
    in YADE that includes those with all six DOFs blocked) are not grains.  Real
    interactions between two grains become ``contact_pairs`` with
    ``geom.normal`` (from id1 to id2) and ``geom.contactPoint``; those between
    a grain and a non-grain become ``wall_contacts``.  ``families`` maps body
    id -> family (int), default 0.  ``container`` is passed through (see
    :class:`Snapshot`).
    """
    if O is None:
        from yade.wrapper import Omega
        O = Omega()
    ids, pos, semi, quat, vel = [], [], [], [], []
    for b in O.bodies:
        if b is None or not b.dynamic or b.isClump:
            continue
        name = b.shape.__class__.__name__
        if name == "Ellipsoid":
            s = b.shape.semiAxes
            semi.append([float(s[0]), float(s[1]), float(s[2])])
        elif name == "Sphere":
            semi.append([float(b.shape.radius)] * 3)
        else:
            continue
        ids.append(b.id)
        pos.append([float(v) for v in b.state.pos])
        vel.append([float(v) for v in b.state.vel])
        q = b.state.ori                 # Eigen storage order: x, y, z, w
        quat.append([float(q[0]), float(q[1]), float(q[2]), float(q[3])])
    ids = np.asarray(ids, dtype=np.int64)
    index = {int(i): k for k, i in enumerate(ids)}
    R = Rotation.from_quat(np.asarray(quat).reshape(-1, 4)).as_matrix() if len(ids) else np.zeros((0, 3, 3))
    pairs, normals, points, walls = [], [], [], []
    for i in O.interactions:
        if not i.isReal:
            continue
        k1, k2 = index.get(i.id1), index.get(i.id2)
        if k1 is not None and k2 is not None:
            pairs.append((k1, k2))
            normals.append([float(v) for v in i.geom.normal])
            points.append([float(v) for v in i.geom.contactPoint])
        elif k1 is not None or k2 is not None:
            walls.append(k1 if k1 is not None else k2)
    fam = np.zeros(len(ids), dtype=np.int64)
    if families:
        fam = np.array([int(families.get(int(i), 0)) for i in ids], dtype=np.int64)
    return Snapshot(ids, np.asarray(pos).reshape(-1, 3), np.asarray(semi).reshape(-1, 3), R,
                    fam, np.asarray(vel).reshape(-1, 3),
                    np.asarray(pairs, dtype=np.int64).reshape(-1, 2),
                    np.asarray(normals).reshape(-1, 3), np.asarray(points).reshape(-1, 3),
                    container, gravity_axis, np.asarray(walls, dtype=np.int64))
