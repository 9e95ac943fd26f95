"""hulls.py - the closed hulls of the example aircraft and the AUV, built with offmesh.

Object frame everywhere (as the paper's defphysics comments use it): X longitudinal with the
nose toward +X, Y vertical (up), Z lateral with the right wing toward +Z (so 'left' is -Z, as
the paper's left_jet_engine at z = -0.8 has it).
"""

from offmesh import Mesh, loft, section, section10, box_extrusion


def _side_face(lo_x, hi_x, z, ylo, yhi):
    """A predicate for the fuselage side face at lateral z spanning x and y exactly."""
    def pred(P):
        xs = sorted({p[0] for p in P})
        ys = sorted({p[1] for p in P})
        return (len(P) == 4 and all(abs(p[2] - z) < 1e-9 for p in P)
                and abs(xs[0] - lo_x) < 1e-9 and abs(xs[-1] - hi_x) < 1e-9
                and abs(ys[0] - ylo) < 1e-9 and abs(ys[-1] - yhi) < 1e-9)
    return pred


def _top_face(lo_x, hi_x, y, zlo, zhi):
    def pred(P):
        xs = sorted({p[0] for p in P})
        zs = sorted({p[2] for p in P})
        return (len(P) == 4 and all(abs(p[1] - y) < 1e-9 for p in P)
                and abs(xs[0] - lo_x) < 1e-9 and abs(xs[-1] - hi_x) < 1e-9
                and abs(zs[0] - zlo) < 1e-9 and abs(zs[-1] - zhi) < 1e-9)
    return pred


def _surface(m, root_x, root_y, z_root, tip_x, tip_y, z_tip, tag):
    """Extrudes the side face at z_root (x in root_x, y in root_y) out to z_tip, both sides."""
    for sgn in (1, -1):
        fi = m.find(_side_face(root_x[0], root_x[1], sgn * z_root, root_y[0], root_y[1]))
        move = box_extrusion((root_x[0], root_y[0]), (root_x[1], root_y[1]),
                             (tip_x[0], tip_y[0]), (tip_x[1], tip_y[1]), 2, sgn * z_tip)
        m.extrude(fi, move, tag)


def _fin(m, root_x, y_root, half_root, tip_x, y_tip, half_tip, tag):
    fi = m.find(_top_face(root_x[0], root_x[1], y_root, -half_root, half_root))
    move = box_extrusion((root_x[0], -half_root), (root_x[1], half_root),
                         (tip_x[0], -half_tip), (tip_x[1], half_tip), 1, y_tip)
    m.extrude(fi, move, tag)


def su25():
    """SU-25 Frogfoot, metres.  Nose at x = +7.6, tail at x = -8.4 (16.0 m; the real aircraft
    is 15.5 m), span 14.2 m, fin tip 3.3 m above the fuselage datum.  The engine nacelles
    widen the fuselage from the intakes (x = +2.0) back to the nozzles (x = -4.0), whose faces
    are the rectangles z = 0.5..1.1, y = 0.0..1.0 on each side: their centres are the paper's
    force origins (-4.0, 0.5, -/+0.8)."""
    m = Mesh()
    S = section10
    # station    x     yt    a     yu    w     ym    yl    b     yb
    nose = (7.6, 0.15, 0.0)
    secs = [
        S(6.2, 0.60, 0.25, 0.40, 0.45, 0.20, 0.0, 0.30, -0.45),   # radome
        S(5.0, 0.95, 0.35, 0.60, 0.60, 0.35, 0.0, 0.45, -0.85),   # windscreen base
        S(4.2, 1.50, 0.25, 0.90, 0.65, 0.50, 0.0, 0.50, -1.00),   # canopy top (pilot's eye)
        S(3.2, 1.40, 0.25, 0.95, 0.65, 0.60, 0.0, 0.50, -1.05),   # canopy rear
        S(2.6, 1.10, 0.30, 1.00, 0.65, 0.60, 0.0, 0.45, -1.05),   # fuselage ahead of intakes
        S(2.6, 1.10, 0.30, 1.00, 1.10, 0.60, 0.0, 0.45, -1.05),   # intake faces (step out)
        S(2.3, 1.10, 0.30, 1.00, 1.10, 0.60, 0.0, 0.45, -1.05),   # wing root leading edge
        S(-1.2, 1.08, 0.30, 1.00, 1.10, 0.60, 0.0, 0.45, -0.95),  # wing root trailing edge
        S(-4.0, 1.05, 0.30, 1.00, 1.10, 0.60, 0.0, 0.40, -0.70),  # nacelle ends
        S(-4.0, 1.05, 0.30, 1.00, 0.50, 0.60, 0.0, 0.40, -0.70),  # nozzle faces (step in)
        S(-5.4, 1.00, 0.15, 0.85, 0.35, 0.65, 0.20, 0.25, -0.20), # tail boom, fin/tailplane root
        S(-7.8, 1.00, 0.15, 0.85, 0.35, 0.65, 0.35, 0.20, 0.10),
        S(-8.4, 0.90, 0.10, 0.80, 0.25, 0.60, 0.40, 0.15, 0.30, wm=0.28),  # tail cone cap
    ]
    loft(m, secs, "body", nose=nose)
    # wings: root chord 3.5 m, 0.4 m thick, on the nacelle sides; tip chord 1.4 m, 20 degree
    # leading-edge sweep, slight anhedral
    _surface(m, (-1.2, 2.3), (0.6, 1.0), 1.1, (-1.4, 0.0), (0.47, 0.61), 7.1, "wing")
    # tailplane on the boom sides
    _surface(m, (-7.8, -5.4), (0.65, 0.85), 0.35, (-7.9, -6.9), (0.75, 0.83), 2.4, "wing")
    # fin on the boom top
    _fin(m, (-7.8, -5.4), 1.0, 0.15, (-8.2, -7.2), 3.3, 0.05, "wing")
    m.flip_if_inside_out()
    return m


def jet():
    """A generic twin-engine fighter, metres.  Nose at x = +8.0, tail at x = -6.8 (14.8 m),
    span 10.0 m, fin tip 3.6 m up.  The two engines sit side by side in the rear fuselage;
    the tail cap at x = -6.8 is the nozzle plane and the nozzles are centred on it at
    (y = 0.0, z = -/+0.55).  These are design coordinates: make_examples.py moves the hull
    (and every point it places on it) so that its centroid falls on the origin."""
    m = Mesh()
    S = section10
    nose = (8.0, 0.0, 0.0)
    # station    x     yt    a     yu    w     ym    yl     b     yb
    secs = [
        S(6.5, 0.35, 0.15, 0.20, 0.30, 0.00, -0.15, 0.15, -0.30),   # radome
        S(4.6, 0.65, 0.25, 0.30, 0.45, 0.05, -0.20, 0.25, -0.45),   # windscreen base
        S(3.8, 1.15, 0.20, 0.55, 0.50, 0.10, -0.25, 0.30, -0.50),   # canopy top (pilot's eye)
        S(2.4, 1.00, 0.22, 0.60, 0.55, 0.10, -0.30, 0.35, -0.55),   # canopy rear
        S(1.8, 0.75, 0.35, 0.50, 0.60, 0.10, -0.30, 0.40, -0.55),   # ahead of the intakes
        S(1.8, 0.75, 0.35, 0.50, 1.10, 0.10, -0.30, 0.40, -0.55),   # intake faces (step out)
        S(1.2, 0.75, 0.35, 0.50, 1.10, 0.10, -0.30, 0.40, -0.55),   # wing root leading edge
        S(-3.2, 0.70, 0.35, 0.50, 1.10, 0.10, -0.30, 0.40, -0.50),  # wing root trailing edge
        S(-4.6, 0.60, 0.30, 0.45, 1.10, 0.25, -0.45, 0.80, -0.50),  # tailplane and fin roots
        S(-6.6, 0.60, 0.30, 0.45, 1.10, 0.25, -0.45, 0.80, -0.50),
        S(-6.8, 0.55, 0.30, 0.42, 1.05, 0.25, -0.42, 0.75, -0.48, wm=1.08),  # nozzle plane
    ]
    loft(m, secs, "body", nose=nose)
    # wings: root chord 4.4 m, 0.4 m thick; tip chord 1.2 m at z = 5.0, leading edge swept
    _surface(m, (-3.2, 1.2), (-0.30, 0.10), 1.1, (-3.6, -2.4), (-0.17, -0.03), 5.0, "wing")
    # tailplanes on the engine-bay sides: root chord 2.0 m, tips at z = 2.9
    _surface(m, (-6.6, -4.6), (0.25, 0.45), 1.1, (-7.0, -6.0), (0.30, 0.40), 2.9, "wing")
    # fin on the engine-bay top
    _fin(m, (-6.6, -4.6), 0.60, 0.30, (-7.2, -6.2), 3.6, 0.08, "wing")
    m.flip_if_inside_out()
    return m


def auv():
    """An NPS AUV II-like vehicle, feet: 7.2 ft long (x = -3.6 .. +3.6), 1.4 ft wide, 0.84 ft
    high: a flat-sided twelve-sided hull with a rounded bow, a tapered stern and four stern
    fins (two planes, two rudders) built on small flats of the stern sections."""
    m = Mesh()

    def sec(x, h, w, f=0.05, t=0.06):
        # top fin flat +/-f at height h, shoulders, a side flat +/-t about y = 0 at half-width w
        return section(x, [(h, f), (0.9 * h, 0.7 * w), (t, w), (-t, w),
                           (-0.9 * h, 0.7 * w), (-h, f)])
    nose = (3.6, 0.0, 0.0)
    secs = [
        sec(3.45, 0.20, 0.30),
        sec(3.1, 0.36, 0.60),
        sec(2.6, 0.42, 0.70),
        sec(-1.8, 0.42, 0.70),
        sec(-2.6, 0.32, 0.52),          # fin roots from here ...
        sec(-3.3, 0.32, 0.52),          # ... to here
        sec(-3.6, 0.20, 0.34, f=0.04, t=0.05),   # stern cap (screws on it)
    ]
    loft(m, secs, "hull", nose=nose)
    _surface(m, (-3.3, -2.6), (-0.06, 0.06), 0.52, (-3.3, -2.9), (-0.025, 0.025), 1.15, "fin")
    _fin(m, (-3.3, -2.6), 0.32, 0.05, (-3.3, -2.9), 0.85, 0.02, "fin")
    _fin(m, (-3.3, -2.6), -0.32, 0.05, (-3.3, -2.9), -0.85, 0.02, "fin")
    m.flip_if_inside_out()
    return m
