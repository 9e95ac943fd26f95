#!/usr/bin/env python3
"""offcheck.py - an independent checker for the example NPSOFF files.

It is not offc's linter: it is what the examples were verified with while offc's own lint was
being written.  Vocabulary and argument shapes are read from lang/keywords.def and
lang/fields.def, so it checks against the same tables offc uses.  It reports errors and
warnings in the spirit of include/npsoff/rules.def, plus geometry facts (closure, winding,
volume, centroid, bounding box) for each solid.

usage: offcheck.py [-v] FILE.off...      exit status 1 if any file has an error or warning
"""

import math
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TABLES = os.path.normpath(os.path.join(HERE, "..", "..", "lang"))

# Unit words this checker accepts: the brief's lists (fields.def names only the base).
UNITS = {
    "length": {"meters", "meter", "metres", "metre", "feet", "foot", "inches", "inch",
               "centimeters", "millimeters", "kilometers", "yards", "miles"},
    "force": {"newtons", "newton", "lbf", "dynes", "kilonewtons"},   # "pounds" is a mass (rules/bad-unit.off)
    "mass": {"kilos", "kilograms", "kilogram", "grams", "slug", "slugs", "pounds", "lbm"},
    "angle": {"degrees", "degree", "radians", "radian"},
    "time": {"seconds", "second", "minutes", "hours", "milliseconds"},
}

NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*")
NUM_TOKEN_RE = re.compile(r"[-+]?[0-9.][0-9A-Za-z_.+-]*")
C_DECIMAL_RE = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")

PLANAR_TOL = 1e-6     # relative to the polygon's size
NORMAL_TOL = 2e-6     # per component, normals are written with 6 decimals
UNIT_TOL = 1e-4


def load_tables():
    kw = {}
    for line in open(os.path.join(TABLES, "keywords.def")):
        m = re.match(r'\s*KEYWORD\(\s*(\w+)\s*,\s*"([^"]+)"\s*,\s*(\w+)\s*\)', line)
        if m:
            kw[m.group(2)] = (m.group(1), m.group(3))
    id2sp = {v[0]: k for k, v in kw.items()}
    blocks, fields = {}, {}
    text = open(os.path.join(TABLES, "fields.def")).read()
    for m in re.finditer(r'^BLOCKDEF\(\s*(\w+)\s*,\s*(\w+)', text, re.M):
        blocks[id2sp[m.group(1)]] = m.group(2)
    for m in re.finditer(r'^FIELD\(\s*(\w+)\s*,\s*(\w+)\s*,\s*(\w+)\s*,\s*"((?:[^"\\]|\\.)*)"',
                         text, re.M):
        ctx = "TOP" if m.group(1) == "TOP" else id2sp[m.group(1)]
        fields[(ctx, id2sp[m.group(2)])] = (m.group(3) == "REQ", m.group(4).replace('\\"', '"'))
    return kw, blocks, fields


KW, BLOCKS, FIELDS = load_tables()


class Tok:
    __slots__ = ("kind", "text", "val", "line")

    def __init__(self, kind, text, val, line):
        self.kind, self.text, self.val, self.line = kind, text, val, line


class Report:
    def __init__(self, path):
        self.path = path
        self.errors = []
        self.warnings = []
        self.facts = []

    def err(self, line, msg):
        self.errors.append("%s:%s: error: %s" % (self.path, line, msg))

    def warn(self, line, msg):
        self.warnings.append("%s:%s: warning: %s" % (self.path, line, msg))

    def fact(self, msg):
        self.facts.append(msg)


def lex(src, rep):
    toks = []
    i, n, line = 0, len(src), 1
    while i < n:
        c = src[i]
        if c == "\n":
            line += 1
            i += 1
        elif c in " \t\r\f\v":
            i += 1
        elif src.startswith("/*", i):
            start = line
            j = src.find("*/", i + 2)
            body = src[i + 2:j if j >= 0 else n]
            k = body.find("/*")
            while k >= 0:
                rep.warn(start + body.count("\n", 0, k), "'/*' within a comment (comments do not nest)")
                k = body.find("/*", k + 2)
            if j < 0:
                rep.err(start, "comment never closed by '*/'")
                return toks
            line += src.count("\n", i, j)
            i = j + 2
        elif src.startswith("*/", i):
            rep.err(line, "'*/' outside any comment")
            i += 2
        elif c == '"':
            j = src.find('"', i + 1)
            nl = src.find("\n", i + 1)
            if j < 0 or (0 <= nl < j):
                rep.err(line, "string not closed")
                i = nl if nl >= 0 else n
                continue
            toks.append(Tok("str", src[i:j + 1], src[i + 1:j], line))
            i = j + 1
        else:
            m = NAME_RE.match(src, i)
            if m:
                w = m.group(0)
                if w in KW:
                    toks.append(Tok("kw", w, KW[w][1], line))
                elif w in ("yes", "no"):
                    toks.append(Tok("bool", w, w == "yes", line))
                else:
                    toks.append(Tok("name", w, w, line))
                i = m.end()
                continue
            m = NUM_TOKEN_RE.match(src, i)
            if m:
                w = m.group(0)
                if C_DECIMAL_RE.match(w):
                    v = float(w)
                    toks.append(Tok("num", w, v, line))
                    if not math.isfinite(v):
                        rep.err(line, "number %s is not finite" % w)
                else:
                    rep.err(line, "malformed number '%s'" % w)
                    toks.append(Tok("num", w, 0.0, line))
                i = m.end()
                continue
            rep.err(line, "unexpected character %r" % c)
            i += 1
    return toks


class Stmt:
    def __init__(self, kw, line, args):
        self.kw, self.line, self.args = kw, line, args
        self.vals = None     # decoded arguments, after the shape check


class Block:
    def __init__(self, kw, line):
        self.kw, self.line, self.name, self.fields = kw, line, None, []

    def get(self, kw):
        for s in reversed(self.fields):
            if s.kw == kw and s.vals is not None:
                return s.vals
        return None


def parse(toks, rep):
    items = []
    i, n = 0, len(toks)

    def args_from(j):
        k = j
        while k < n and toks[k].kind != "kw":
            k += 1
        return toks[j:k], k

    while i < n:
        t = toks[i]
        if t.kind != "kw":
            rep.err(t.line, "'%s' where a block or statement keyword is expected" % t.text)
            i += 1
            continue
        cls = t.val
        if cls == "BLOCK":
            b = Block(t.text, t.line)
            hdr, i = args_from(i + 1)
            rule = BLOCKS[t.text]
            if hdr:
                if hdr[0].kind == "name" and rule != "NAME_NONE" and len(hdr) == 1:
                    b.name = hdr[0].text
                else:
                    rep.err(t.line, "unexpected arguments after %s" % t.text)
            if rule == "NAME_REQUIRED" and b.name is None:
                rep.err(t.line, "%s needs a name" % t.text)
            closed = False
            while i < n:
                f = toks[i]
                if f.val == "END":
                    closed = True
                    i += 1
                    break
                if f.val != "FIELD":
                    break
                a, i = args_from(i + 1)
                b.fields.append(Stmt(f.text, f.line, a))
            if not closed:
                rep.err(t.line, "%s not closed by defend" % t.text)
            items.append(b)
        elif cls == "TOP":
            a, i = args_from(i + 1)
            items.append(Stmt(t.text, t.line, a))
        elif cls == "END":
            rep.err(t.line, "defend with no open block")
            i += 1
        else:
            rep.err(t.line, "field '%s' outside any block" % t.text)
            a, i = args_from(i + 1)
    return items


def decode(ctx, st, rep):
    """Checks st's arguments against its shape; sets st.vals to a list of decoded values."""
    key = (ctx, st.kw)
    if key not in FIELDS:
        rep.err(st.line, "'%s' is not a field of %s" % (st.kw, ctx))
        return
    shape = FIELDS[key][1].split()
    a = st.args
    vals = []
    pos = 0

    def need(kind, what):
        nonlocal pos
        if pos >= len(a):
            rep.err(st.line, "%s: too few arguments (wanted %s)" % (st.kw, what))
            raise ValueError
        t = a[pos]
        if t.kind != kind:
            rep.err(t.line, "%s: '%s' is not %s" % (st.kw, t.text, what))
            raise ValueError
        pos += 1
        return t

    def count():
        t = need("num", "a count")
        if t.val != int(t.val) or t.val < 0 or not re.match(r"^[0-9]+$", t.text):
            rep.err(t.line, "%s: '%s' is not a whole number" % (st.kw, t.text))
            raise ValueError
        return int(t.val)

    def points(k):
        return [tuple(need("num", "a number").val for _ in range(3)) for _ in range(k)]

    try:
        for slot in shape:
            if slot[0] == "@":
                vals.append(need("name", "a name").text)
            elif slot[0] == "$":
                t = need("name", "a unit word")
                if t.text not in UNITS[slot[1:]]:
                    rep.err(t.line, "'%s' is not a %s unit" % (t.text, slot[1:]))
                vals.append(t.text)
            elif slot == "?":
                vals.append(need("bool", "yes or no").val)
            elif slot == '"':
                vals.append(need("str", "a quoted string").val)
            elif slot[0] == "{":
                t = need("name", "a word")
                words = slot[1:-1].split("|")
                if t.text not in words:
                    rep.err(t.line, "%s: '%s' is not one of %s" % (st.kw, t.text, words))
                vals.append(t.text)
            elif slot[0] == "=":
                t = need("name", slot[1:])
                if t.text != slot[1:]:
                    rep.err(t.line, "%s: expected '%s'" % (st.kw, slot[1:]))
            elif slot == "*poly":
                nrm = tuple(need("num", "a number").val for _ in range(3))
                k = count()
                vals.append((nrm, points(k)))
            elif slot in ("*line", "*verts"):
                k = count()
                vals.append(points(k))
            elif slot == "*faces":
                m = count()
                faces = []
                for _ in range(m):
                    k = count()
                    faces.append([count() for _ in range(k)])
                vals.append(faces)
            else:
                for ch in slot:
                    if ch == "#":
                        vals.append(count())
                    else:
                        vals.append(need("num", "a number").val)
    except ValueError:
        return
    if pos != len(a):
        rep.err(st.line, "%s: %d argument(s) too many" % (st.kw, len(a) - pos))
        return
    st.vals = vals


# ---------------------------------------------------------------- geometry helpers

def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def length(a):
    return math.sqrt(dot(a, a))


def newell(P):
    nx = ny = nz = 0.0
    for i in range(len(P)):
        x1, y1, z1 = P[i]
        x2, y2, z2 = P[(i + 1) % len(P)]
        nx += (y1 - y2) * (z1 + z2)
        ny += (z1 - z2) * (x1 + x2)
        nz += (x1 - x2) * (y1 + y2)
    return (nx, ny, nz)


def check_polygon(P, line, rep, what):
    """Returns the unit Newell normal, or None after reporting a degenerate polygon."""
    if len(set(P)) < 3:
        rep.warn(line, "%s has fewer than 3 distinct vertices" % what)
        return None
    if len(set(P)) != len(P):
        rep.warn(line, "%s repeats a vertex" % what)
    nn = newell(P)
    area2 = length(nn)
    size = max(length(sub(p, q)) for p in P for q in P)
    if area2 <= 1e-12 * size * size:
        rep.warn(line, "%s has zero area" % what)
        return None
    u = tuple(c / area2 for c in nn)
    c = tuple(sum(p[i] for p in P) / len(P) for i in range(3))
    dev = max(abs(dot(sub(p, c), u)) for p in P) / size
    if dev > PLANAR_TOL:
        rep.warn(line, "%s is not planar (deviation %.2e of its size)" % (what, dev))
    return u


def solid_facts(polys, rep, label, line):
    """polys: list of (vertex tuples, line).  Checks closure and winding; returns the solid."""
    edges = {}
    for P, ln in polys:
        for k in range(len(P)):
            e = (P[k], P[(k + 1) % len(P)])
            edges.setdefault(e, []).append(ln)
    bad = 0
    for (a, b), lns in edges.items():
        if len(lns) != 1:
            bad += 1
            if bad <= 5:
                rep.warn(lns[0], "%s: edge %s -> %s traversed %d times in one direction"
                         % (label, a, b, len(lns)))
        elif (b, a) not in edges:
            bad += 1
            if bad <= 5:
                rep.warn(lns[0], "%s: edge %s -> %s has no opposite edge (hole or T-junction)"
                         % (label, a, b))
    vol = 0.0
    cen = [0.0, 0.0, 0.0]
    for P, _ in polys:
        p0 = P[0]
        for k in range(1, len(P) - 1):
            v = dot(p0, cross(P[k], P[k + 1])) / 6.0
            vol += v
            for i in range(3):
                cen[i] += v * (p0[i] + P[k][i] + P[k + 1][i]) / 4.0
    if bad == 0 and vol <= 0:
        rep.warn(line, "%s: closed but wound inward (signed volume %.6g)" % (label, vol))
    allp = [p for P, _ in polys for p in P]
    lo = [min(p[i] for p in allp) for i in range(3)]
    hi = [max(p[i] for p in allp) for i in range(3)]
    if vol != 0:
        cen = [c / vol for c in cen]
    rep.fact("%s: %d polygons, %d edges, %s, volume %.6g, centroid (%.4f, %.4f, %.4f), "
             "box x %.3g..%.3g y %.3g..%.3g z %.3g..%.3g"
             % (label, len(polys), len(edges) // 2,
                "closed and consistently wound" if bad == 0 else "%d bad edges" % bad,
                vol, cen[0], cen[1], cen[2], lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))
    return {"polys": [P for P, _ in polys], "closed": bad == 0, "vol": vol, "cen": cen,
            "lo": lo, "hi": hi}


def on_surface(solid, q, eps=1e-9):
    """True when q lies on one of the solid's polygons."""
    for P in solid["polys"]:
        nn = newell(P)
        ln = length(nn)
        if ln == 0 or abs(dot(sub(q, P[0]), nn)) / ln > eps:
            continue
        for k in range(1, len(P) - 1):
            a, b, c = P[0], P[k], P[k + 1]
            s1 = dot(cross(sub(b, a), sub(q, a)), nn)
            s2 = dot(cross(sub(c, b), sub(q, b)), nn)
            s3 = dot(cross(sub(a, c), sub(q, c)), nn)
            if min(s1, s2, s3) >= -eps * ln:
                return True
    return False


def where(solid, q):
    if on_surface(solid, q):
        return "on the surface of"
    w = winding_number(solid, q)
    return "inside" if w > 0.5 else "OUTSIDE"


def winding_number(solid, q):
    """Generalised winding number of the closed surface about point q (1 inside, 0 outside)."""
    total = 0.0
    for P in solid["polys"]:
        for k in range(1, len(P) - 1):
            a, b, c = sub(P[0], q), sub(P[k], q), sub(P[k + 1], q)
            la, lb, lc = length(a), length(b), length(c)
            num = dot(a, cross(b, c))
            den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb
            total += 2.0 * math.atan2(num, den)
    return total / (4.0 * math.pi)


# ---------------------------------------------------------------- semantic checks

def in01(rep, line, what, vals):
    for v in vals:
        if not 0.0 <= v <= 1.0:
            rep.err(line, "%s %g outside [0, 1]" % (what, v))


def unit_dir(rep, line, what, v):
    L = length(v)
    if abs(L - 1.0) > UNIT_TOL:
        rep.err(line, "%s (%g %g %g) is not a unit vector (length %.6g)" % ((what,) + tuple(v) + (L,)))


def check_mappings(items, defs, rep):
    """Drives every control to the corners of its ranges and checks that each mapped force
    stays within its magnitude constraints and origin range (the signed magnitude is the
    force vector's component along the force's direction)."""
    import itertools
    maps = {}
    for it in items:
        if isinstance(it, Block) and it.kw == "defmapping" and it.get("object") and it.get("force"):
            maps.setdefault((it.get("object")[0], it.get("force")[0]), []).append(it)
    by_force = {}
    for (ctl, frc), ms in maps.items():
        by_force.setdefault(frc, []).extend((ctl, m) for m in ms)
    for frc, lst in by_force.items():
        f = defs["force"].get(frc)
        ctls = {ctl for ctl, _ in lst}
        if f is None or any(c not in defs["control"] for c in ctls):
            continue
        d = f.get("force_direction") or [0.0, 0.0, 0.0]
        mag = (f.get("force_magnitude") or [0.0])[0]
        o = f.get("force_origin") or [0.0, 0.0, 0.0]
        olo, ohi = f.get("force_origin_low") or o, f.get("force_origin_high") or o
        c = f.get("force_magnitude_constraints") or [-math.inf, math.inf]
        # each control's range corners, as deltas from neutral
        ranges = []
        for ctl in sorted(ctls):
            b = defs["control"][ctl]
            for base in ("rotation", "translation"):
                v = b.get(base) or [0.0] * 3
                lo = b.get(base + "_lower") or v
                hi = b.get(base + "_upper") or v
                for i in range(3):
                    ranges.append(((ctl, base, i), sorted({lo[i] - v[i], 0.0, hi[i] - v[i]})))
        keys = [k for k, _ in ranges]
        smin, smax = math.inf, -math.inf
        for combo in itertools.product(*[r for _, r in ranges]):
            delta = dict(zip(keys, combo))
            vec = [d[i] * mag for i in range(3)]
            org = list(o)
            for ctl, m in lst:
                for fname, base, tgt in (("rot_to_force_vector", "rotation", vec),
                                         ("trans_to_force_vector", "translation", vec),
                                         ("rot_to_force_origin", "rotation", org),
                                         ("trans_to_force_origin", "translation", org)):
                    M = m.get(fname)
                    if not M:
                        continue
                    for r in range(3):
                        tgt[r] += sum(M[3 * r + k] * delta[(ctl, base, k)] for k in range(3))
            sgn = dot(vec, d)
            off = length(sub(vec, [sgn * x for x in d]))
            smin, smax = min(smin, sgn), max(smax, sgn)
            if off > 1e-9 * max(1.0, abs(sgn)):
                rep.warn(f.line, "mapped force %s leaves its direction (off-axis %.6g)" % (frc, off))
                break
            if any(org[i] < olo[i] - 1e-9 or org[i] > ohi[i] + 1e-9 for i in range(3)):
                rep.warn(f.line, "mapped force %s origin leaves its range: %s" % (frc, org))
                break
        if smin < c[0] - 1e-9 or smax > c[1] + 1e-9:
            rep.warn(f.line, "mapped force %s reaches %g..%g, outside its constraints %g..%g"
                     % (frc, smin, smax, c[0], c[1]))
        rep.fact("force %s under %s: magnitude %g..%g within constraints %g..%g"
                 % (frc, ", ".join(sorted(ctls)), smin, smax, c[0], c[1]))


def check_file(path, verbose=False):
    rep = Report(path)
    src = open(path, encoding="ascii", errors="replace").read()
    toks = lex(src, rep)
    items = parse(toks, rep)

    defs = {k: {} for k in ("material", "texture", "light", "lmodel", "force", "control",
                            "globalforce")}
    used = {k: set() for k in defs}
    refs = []       # (kind, name, line)
    polys = []      # (points, line) of every defpoly
    solids = []
    have_units = False
    physics = []
    forces = []

    kindof = {"defmaterial": "material", "deflight": "light", "deflmodel": "lmodel",
              "defforce": "force", "defcontrol": "control", "defglobalforce": "globalforce"}
    for it in items:
        if isinstance(it, Block):
            seen = set()
            for f in it.fields:
                if f.kw in seen:
                    rep.warn(f.line, "%s given twice in one %s" % (f.kw, it.kw))
                seen.add(f.kw)
                decode(it.kw, f, rep)
            for (ctx, kw), (req, _) in FIELDS.items():
                if ctx == it.kw and req and kw not in seen:
                    rep.err(it.line, "%s lacks its required field %s" % (it.kw, kw))
            if it.kw in kindof and it.name:
                k = kindof[it.kw]
                if it.name in defs[k]:
                    rep.err(it.line, "%s %s defined twice" % (k, it.name))
                defs[k][it.name] = it
            if it.kw == "defunits":
                have_units = True
            elif it.kw == "defphysics":
                physics.append(it)
            elif it.kw == "defforce":
                forces.append(it)
        else:
            decode("TOP", it, rep)
            if it.vals is None:
                continue
            if it.kw == "deftexture":
                if it.vals[0] in defs["texture"]:
                    rep.err(it.line, "texture %s defined twice" % it.vals[0])
                defs["texture"][it.vals[0]] = it
                tf = os.path.join(os.path.dirname(os.path.abspath(path)), it.vals[1])
                if not os.path.exists(tf):
                    rep.warn(it.line, "texture file %s not found" % it.vals[1])
            elif it.kw in ("setmaterial", "settexture", "setlight", "setlmodel"):
                refs.append((it.kw[3:], it.vals[0], it.line))
            elif it.kw == "defpoly":
                nrm, P = it.vals[0]
                u = check_polygon(P, it.line, rep, "polygon")
                if u is not None:
                    if max(abs(u[i] - nrm[i]) for i in range(3)) > NORMAL_TOL:
                        rep.warn(it.line, "stated normal (%g %g %g) is not the Newell normal "
                                 "(%.6f %.6f %.6f)" % (nrm + u))
                polys.append((P, it.line))
            elif it.kw == "defline":
                if len(it.vals[0]) < 2:
                    rep.warn(it.line, "a line needs at least 2 vertices")
            elif it.kw == "setthreshold":
                brk, bend = it.vals
                if brk <= 0 or bend <= 0:
                    rep.err(it.line, "thresholds must be positive")
                if bend > brk:
                    rep.warn(it.line, "bend threshold above the break threshold")

    if not have_units:
        rep.warn(1, "no defunits block")

    for it in items:
        if not isinstance(it, Block):
            continue
        g = it.get
        L = it.line
        if it.kw == "defmapping":
            if g("object"):
                refs.append(("control", g("object")[0], L))
            if g("force"):
                refs.append(("force", g("force")[0], L))
        elif it.kw == "defmaterial":
            for f in ("emission", "ambient", "diffuse", "specular"):
                if g(f):
                    in01(rep, L, f, g(f))
            if g("shininess") and not 0 <= g("shininess")[0] <= 128:
                rep.err(L, "shininess outside [0, 128]")
            if g("alpha"):
                in01(rep, L, "alpha", g("alpha"))
        elif it.kw == "deflight":
            for f in ("color", "ambient"):
                if g(f):
                    in01(rep, L, f, g(f))
            if g("spot_direction"):
                unit_dir(rep, L, "spot_direction", g("spot_direction"))
            if g("spot_exponent") and not 0 <= g("spot_exponent")[0] <= 128:
                rep.err(L, "spot_exponent outside [0, 128]")
            if g("spot_cutoff"):
                c = g("spot_cutoff")[0]
                if not (0 <= c <= 90 or c == 180):
                    rep.err(L, "spot_cutoff %g not in [0, 90] or 180" % c)
        elif it.kw == "deflmodel":
            if g("ambient"):
                in01(rep, L, "ambient", g("ambient"))
            for f in ("attenuation", "attenuation2"):
                if g(f) and min(g(f)) < 0:
                    rep.err(L, "%s negative" % f)
        elif it.kw == "defcontrol":
            for base in ("translation", "rotation"):
                v = g(base) or [0.0, 0.0, 0.0]
                lo = g(base + "_lower") or v
                hi = g(base + "_upper") or v
                for i in range(3):
                    if lo[i] > hi[i]:
                        rep.err(L, "%s_lower above %s_upper" % (base, base))
                    elif not lo[i] <= v[i] <= hi[i]:
                        rep.err(L, "%s neutral outside its range" % base)
        elif it.kw == "defforce":
            if g("force_direction"):
                unit_dir(rep, L, "force_direction", g("force_direction"))
            o = g("force_origin") or [0.0, 0.0, 0.0]
            lo = g("force_origin_low") or o
            hi = g("force_origin_high") or o
            for i in range(3):
                if lo[i] > hi[i]:
                    rep.err(L, "force_origin_low above force_origin_high in component %d" % i)
                elif not lo[i] <= o[i] <= hi[i]:
                    rep.err(L, "force_origin outside [force_origin_low, force_origin_high]")
            mag = (g("force_magnitude") or [0.0])[0]
            c = g("force_magnitude_constraints")
            if c:
                if c[0] > c[1]:
                    rep.err(L, "force_magnitude_constraints inverted")
                elif not c[0] <= mag <= c[1]:
                    rep.err(L, "force_magnitude %g outside its constraints" % mag)
            if g("force_duration") and g("force_duration")[0] <= 0:
                rep.err(L, "force_duration not positive")
        elif it.kw == "defglobalforce":
            t = (g("force_type") or [None])[0]
            if g("force_direction"):
                unit_dir(rep, L, "force_direction", g("force_direction"))
            if t == "gravity" and g("acceleration") and g("acceleration")[0] <= 0:
                rep.err(L, "gravity acceleration not positive")
            if t == "drag":
                for f in ("linear_drag", "quadratic_drag"):
                    if g(f) and g(f)[0] < 0:
                        rep.err(L, "%s negative" % f)
        elif it.kw == "defphysics":
            loc_lo, loc_hi = g("location_lower"), g("location_upper")
            if loc_lo and loc_hi and any(loc_lo[i] > loc_hi[i] for i in range(3)):
                rep.err(L, "location bounds inverted")
            if loc_lo and any(v > 0 for v in loc_lo):
                rep.err(L, "location_lower is relative and must be <= 0")
            if loc_hi and any(v < 0 for v in loc_hi):
                rep.err(L, "location_upper is relative and must be >= 0")
            o = g("orientation") or [0.0] * 3
            olo, ohi = g("orientation_lower"), g("orientation_upper")
            if olo and ohi:
                for i in range(3):
                    if olo[i] > ohi[i]:
                        rep.err(L, "orientation bounds inverted")
                    elif ohi[i] - olo[i] < 360 and not olo[i] <= o[i] <= ohi[i]:
                        rep.err(L, "orientation outside its bounds")
            for base in ("linear", "angular"):
                v = g(base) or [0.0] * 3
                lo, hi = g(base + "_lower"), g(base + "_upper")
                for i in range(3):
                    if lo and hi and lo[i] > hi[i]:
                        rep.err(L, "%s bounds inverted" % base)
                    if (lo and v[i] < lo[i]) or (hi and v[i] > hi[i]):
                        rep.err(L, "initial %s velocity outside its bounds" % base)
            if g("mass_amount") and g("mass_amount")[0] <= 0:
                rep.err(L, "mass_amount not positive")
            if g("density") and g("density")[0] <= 0:
                rep.err(L, "density not positive")
            if g("elasticity") and not 0 <= g("elasticity")[0] <= 1:
                rep.err(L, "elasticity outside [0, 1]")
            if g("inertia"):
                I = g("inertia")
                if min(I[:3]) <= 0:
                    rep.err(L, "inertia diagonal not positive")
                a, b, c = I[:3]
                if a + b < c or b + c < a or a + c < b:
                    rep.warn(L, "inertia diagonal violates the triangle inequality")
            for f in ("bv_radius", "bv_latitude", "bv_longitude", "bv_vertical"):
                if g(f) and g(f)[0] <= 0:
                    rep.err(L, "%s not positive" % f)
        elif it.kw == "defpmesh":
            verts = g("vertices")
            faces = g("faces")
            if verts is not None and faces is not None:
                verts, faces = verts[0], faces[0]
                ok = True
                mp = []
                for f in faces:
                    if any(i >= len(verts) for i in f):
                        rep.err(L, "pmesh face index out of range")
                        ok = False
                        continue
                    P = [verts[i] for i in f]
                    check_polygon(P, L, rep, "pmesh face")
                    mp.append((P, L))
                if ok:
                    solids.append(solid_facts(mp, rep, "defpmesh %s" % (it.name or ""), L))
        elif it.kw in ("defcylinder", "defcone", "defsphere", "defbox"):
            minq = {"defcylinder": 5, "defcone": 4, "defsphere": 8, "defbox": 6}[it.kw]
            for f in ("radius", "height"):
                if g(f) and g(f)[0] <= 0:
                    rep.err(L, "%s not positive" % f)
            if g("size") and min(g("size")) <= 0:
                rep.err(L, "size not positive")
            if g("quality") and g("quality")[0] < minq:
                rep.err(L, "quality below %d" % minq)
            if g("axis"):
                unit_dir(rep, L, "axis", g("axis"))

    check_mappings(items, defs, rep)

    for kind, name, line in refs:
        if name not in defs[kind]:
            rep.err(line, "%s %s is not defined" % (kind, name))
        used[kind].add(name)
    for kind in ("material", "texture", "light", "lmodel", "control"):
        for name, d in defs[kind].items():
            if name not in used[kind]:
                rep.warn(getattr(d, "line", 1), "%s %s defined but never used" % (kind, name))

    if polys:
        solids.insert(0, solid_facts(polys, rep, "defpoly surface", polys[0][1]))
    hull = solids[0] if solids and solids[0]["closed"] else None
    if hull:
        for ph in physics:
            for f in ("setviewpoint", "mass_center"):
                if ph.get(f):
                    rep.fact("%s %s is %s the hull" % (f, tuple(ph.get(f)), where(hull, tuple(ph.get(f)))))
        for fo in forces:
            if fo.get("force_origin"):
                p = tuple(fo.get("force_origin"))
                rep.fact("force %s origin %s is %s the hull" % (fo.name, p, where(hull, p)))
        for ph in physics:
            for f, axis in (("bv_longitude", 0), ("bv_vertical", 1), ("bv_latitude", 2)):
                if ph.get(f):
                    half = ph.get(f)[0] / 2.0
                    ext = max(abs(hull["lo"][axis]), abs(hull["hi"][axis]))
                    rep.fact("%s %g: geometry reaches %.3f from the origin, %s half-extent %g"
                             % (f, ph.get(f)[0], ext, "within" if ext <= half else "BEYOND", half))
            if ph.get("bv_radius"):
                r = max(length(p) for P in hull["polys"] for p in P)
                rep.fact("bv_radius %g: farthest vertex %.3f from the origin"
                         % (ph.get("bv_radius")[0], r))
    return rep


def main(argv):
    verbose = "-v" in argv
    files = [a for a in argv if a != "-v"]
    bad = 0
    for p in files:
        r = check_file(p, verbose)
        for m in r.errors + r.warnings:
            print(m)
        status = "clean" if not (r.errors or r.warnings) else "%d error(s), %d warning(s)" % (
            len(r.errors), len(r.warnings))
        print("%s: %s" % (p, status))
        if verbose:
            for f in r.facts:
                print("    " + f)
        bad |= bool(r.errors or r.warnings)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
