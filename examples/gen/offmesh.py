"""offmesh.py - a tiny polygon-mesh kit for writing the NPSOFF examples.

Meshes are built from operations that keep a closed surface closed:
  loft     a tube through cross-sections, capped by an apex fan or a polygon
  extrude  replace a face by a displaced copy plus one side quad per edge
Vertices are welded by their printed coordinates (6 decimals), so what is checked is what is
written.  Non-planar quads are split into triangles; faces that collapse are dropped.
"""

import math


def fmt(v):
    """A coordinate as written to the file: at most 6 decimals, no trailing zeros, no -0."""
    s = "%.6f" % v
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    s = s.rstrip("0")
    if s.endswith("."):
        s += "0"
    return s


def fmt6(v):
    """A number with exactly 6 decimals (normals), no -0."""
    s = "%.6f" % v
    if s.startswith("-") and float(s) == 0.0:
        s = s[1:]
    return s


def snap(p):
    return tuple(float(fmt(c)) for c in p)


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a):
    return math.sqrt(dot(a, a))


def newell(pts):
    nx = ny = nz = 0.0
    n = len(pts)
    for i in range(n):
        x1, y1, z1 = pts[i]
        x2, y2, z2 = pts[(i + 1) % n]
        nx += (y1 - y2) * (z1 + z2)
        ny += (z1 - z2) * (x1 + x2)
        nz += (x1 - x2) * (y1 + y2)
    return (nx, ny, nz)


def planarity(pts):
    """Largest distance of a vertex from the Newell plane, divided by the polygon's size."""
    n = newell(pts)
    ln = norm(n)
    if ln == 0:
        return float("inf")
    n = (n[0] / ln, n[1] / ln, n[2] / ln)
    c = tuple(sum(p[i] for p in pts) / len(pts) for i in range(3))
    size = max(norm(sub(p, q)) for p in pts for q in pts)
    return max(abs(dot(sub(p, c), n)) for p in pts) / size


class Mesh:
    def __init__(self):
        self.verts = []       # snapped coordinates
        self.index = {}       # coordinate -> vertex index
        self.faces = []       # [list of vertex indices, tag]

    def v(self, p):
        p = snap(p)
        i = self.index.get(p)
        if i is None:
            i = len(self.verts)
            self.verts.append(p)
            self.index[p] = i
        return i

    def add(self, pts, tag):
        """Adds a face given by coordinates: collapses repeats, splits non-planar quads."""
        idx = [self.v(p) for p in pts]
        out = []
        for i in idx:
            if not out or out[-1] != i:
                out.append(i)
        while len(out) > 1 and out[0] == out[-1]:
            out.pop()
        if len(out) < 3:
            return
        if len(set(out)) != len(out):
            raise ValueError("face pinches: %r" % (out,))
        P = [self.verts[i] for i in out]
        if norm(newell(P)) < 1e-12:
            return   # a face lying flat on a line: its edges collapse onto neighbours
        if len(out) == 4 and planarity(P) > 1e-9:
            # split along the diagonal that keeps the surface convex there: a rule that does
            # not depend on vertex order, so mirror-image quads split as mirror images
            a, b, c, d = out
            pa, pb, pc, pd = P
            if dot(newell([pa, pb, pc]), sub(pd, pa)) < 0:
                tris = [[a, b, c], [a, c, d]]
            else:
                tris = [[b, c, d], [b, d, a]]
            for t in tris:
                self.faces.append([t, tag])
            return
        if len(out) > 4 and planarity(P) > 1e-9:
            raise ValueError("non-planar polygon of %d vertices" % len(out))
        self.faces.append([out, tag])

    def find(self, pred):
        hits = [i for i, (f, _) in enumerate(self.faces) if pred([self.verts[j] for j in f])]
        if len(hits) != 1:
            raise ValueError("find: %d faces match" % len(hits))
        return hits[0]

    def extrude(self, fi, move, tag):
        """Replaces face fi by the face of moved vertices, joined by side quads."""
        f, _ = self.faces[fi]
        new = [move(self.verts[i]) for i in f]
        old = [self.verts[i] for i in f]
        del self.faces[fi]
        n = len(f)
        for k in range(n):
            a, b = old[k], old[(k + 1) % n]
            a2, b2 = new[k], new[(k + 1) % n]
            self.add([a, b, b2, a2], tag)
        self.add(new, tag)

    def translate(self, d):
        """Moves every vertex by d (use short decimals so coordinates stay exact)."""
        self.verts = [snap((p[0] + d[0], p[1] + d[1], p[2] + d[2])) for p in self.verts]
        self.index = {p: i for i, p in enumerate(self.verts)}

    def volume_centroid(self):
        vol = 0.0
        c = [0.0, 0.0, 0.0]
        for f, _ in self.faces:
            p0 = self.verts[f[0]]
            for k in range(1, len(f) - 1):
                a, b = self.verts[f[k]], self.verts[f[k + 1]]
                v = dot(p0, cross(a, b)) / 6.0
                vol += v
                for i in range(3):
                    c[i] += v * (p0[i] + a[i] + b[i]) / 4.0
        return vol, [x / vol for x in c]

    def signed_volume(self):
        vol = 0.0
        for f, _ in self.faces:
            p0 = self.verts[f[0]]
            for k in range(1, len(f) - 1):
                vol += dot(p0, cross(self.verts[f[k]], self.verts[f[k + 1]])) / 6.0
        return vol

    def flip_if_inside_out(self):
        if self.signed_volume() < 0:
            for face in self.faces:
                face[0].reverse()


def loft(mesh, sections, tag, nose=None, tail_cap=True):
    """sections: lists of points, same count, nose first.  nose: an apex point or None."""
    n = len(sections[0])
    if nose is not None:
        s = sections[0]
        for k in range(n):
            mesh.add([nose, s[(k + 1) % n], s[k]], tag)
    else:
        mesh.add(list(reversed(sections[0])), tag)
    for i in range(len(sections) - 1):
        s, t = sections[i], sections[i + 1]
        for k in range(n):
            k2 = (k + 1) % n
            mesh.add([s[k], s[k2], t[k2], t[k]], tag)
    if tail_cap:
        mesh.add(list(sections[-1]), tag)


def section(x, right):
    """A section at station x, symmetric in z: right = [(y, z), ...] from the top down, z > 0;
    the left half is its mirror image, bottom up."""
    r = [(x, y, z) for y, z in right]
    return r + [(x, y, -z) for _, y, z in reversed(r)]


def section10(x, yt, a, yu, w, ym, yl, b, yb, wm=None):
    """A ten-vertex fuselage section: top flat (half-width a at height yt), a vertical side at
    z = w from yu down to yl split at ym (wm, if given, bulges that middle vertex), a bottom
    flat (half-width b at yb)."""
    if wm is None:
        wm = w
    return section(x, [(yt, a), (yu, w), (ym, wm), (yl, w), (yb, b)])


def box_extrusion(root_lo, root_hi, tip_lo, tip_hi, axis, tip_coord):
    """A move() for extrude(): maps a root face spanning [root_lo, root_hi] in its two in-plane
    axes onto a tip spanning [tip_lo, tip_hi] at coordinate tip_coord along axis.  Edges along
    the in-plane axes stay parallel, so every side face is a planar trapezoid."""
    ax = [i for i in range(3) if i != axis]

    def move(p):
        q = [0.0, 0.0, 0.0]
        q[axis] = tip_coord
        for j, i in enumerate(ax):
            t = (p[i] - root_lo[j]) / (root_hi[j] - root_lo[j])
            q[i] = tip_lo[j] + t * (tip_hi[j] - tip_lo[j])
        return tuple(q)
    return move


def write_polys(out, mesh, tag_order, set_stmt, indent=""):
    """Writes the mesh as defpoly statements grouped by tag: set_stmt(tag) precedes each group."""
    count = 0
    for tag in tag_order:
        faces = [f for f, t in mesh.faces if t == tag]
        if not faces:
            continue
        out.append(set_stmt(tag))
        for f in faces:
            P = [mesh.verts[i] for i in f]
            nn = newell(P)
            ln = norm(nn)
            nn = tuple(c / ln for c in nn)
            out.append("defpoly %s %s %s %d" % (fmt6(nn[0]), fmt6(nn[1]), fmt6(nn[2]), len(P)))
            for p in P:
                out.append("    %s %s %s" % tuple(fmt(c) for c in p))
            count += 1
    return count


def write_pmesh(out, mesh, name, per_line=1):
    out.append("defpmesh %s" % name if name else "defpmesh")
    out.append("vertices %d" % len(mesh.verts))
    for p in mesh.verts:
        out.append("    %s %s %s" % tuple(fmt(c) for c in p))
    out.append("faces %d" % len(mesh.faces))
    for f, _ in mesh.faces:
        out.append("    %d  %s" % (len(f), " ".join(str(i) for i in f)))
    out.append("defend")
    return len(mesh.faces)
