#!/usr/bin/env python3
"""make_examples.py - writes examples/{su25,jet,cube,breakable_cube,auv,primitives,car}.off and
checker.rgb.

    python3 examples/gen/make_examples.py          (from anywhere)
    python3 examples/gen/offcheck.py -v examples/*.off

The .off files are committed; this script is how their geometry was built (closed,
outward-wound, planar faces with Newell normals) and can rebuild them after an edit.
tests/golden/paper_sample.off is NOT generated: it is the paper's text as printed.
"""

import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True   # keep examples/gen free of __pycache__
sys.path.insert(0, HERE)
OUT = os.path.normpath(os.path.join(HERE, ".."))

import hulls  # noqa: E402
from offmesh import Mesh, fmt, fmt6, write_polys, write_pmesh  # noqa: E402


def v3(p):
    return " ".join(fmt(c) for c in p)


def bv_lines(mesh, indent="    "):
    """bv_* values that enclose the geometry whether read as full extents centred on the
    origin or as half extents: twice the farthest reach along each axis, rounded up."""
    reach = [max(abs(p[i]) for p in mesh.verts) for i in range(3)]
    r = max(math.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2) for p in mesh.verts)
    up = lambda v: math.ceil(v * 2.0) / 2.0   # next half metre/foot
    return [indent + "bv_radius %s" % fmt(up(r + 0.25)),
            indent + "bv_latitude %s" % fmt(up(2 * reach[2] + 0.25)),
            indent + "bv_longitude %s" % fmt(up(2 * reach[0] + 0.25)),
            indent + "bv_vertical %s" % fmt(up(2 * reach[1] + 0.25))]


def write(name, lines):
    path = os.path.join(OUT, name)
    with open(path, "w") as f:
        f.write("\n".join(lines).rstrip("\n") + "\n")
    return path


# --------------------------------------------------------------------------- su25.off

def su25():
    m = hulls.su25()
    vol, cen = m.volume_centroid()
    L = []
    L += [
        "/* su25.off - an SU-25 Frogfoot Soviet ground attack aircraft.",
        " *",
        " * The NPSNET paper's \"Off File Sample\" made whole (the fragment as printed, with its",
        " * unclosed comments, is tests/golden/paper_sample.off).  Units, object characteristics",
        " * and materials are the paper's; the repairs are marked REPAIRED where they are made.",
        " * Added: the right engine (the mirror image of the left one) and a closed low-poly hull",
        " * (fuselage with canopy, engine nacelles, wings, tailplane and fin) in metres.",
        " *",
        " * Object frame: X longitudinal with the nose toward +X, Y vertical (up), Z lateral with",
        " * the right wing toward +Z, so the left engine is the one at z = -0.8.",
        " * Written by examples/gen/make_examples.py (hull: examples/gen/hulls.py).",
        " */",
        "",
        "/* These are ALL of the required units of measure. */",
        "defunits",
        "    /* All lengths are in meters. Other length choices are available. */",
        "    dimension meters",
        "    /* All force magnitudes are in newtons. Other force choices are available. */",
        "    force newtons",
        "    /* All mass amounts are in kilograms. Other mass choices are available. */",
        "    mass kilos",
        "defend",
        "",
        "/* These are ALL of the required object characteristics. */",
        "defphysics",
        "    /* This object's initial position is (X,Y,Z) in meters relative from the environment's",
        "       center. Unless otherwise specified, all triples are X,Y,Z respective. */",
        "    location 0.00 0.00 0.00",
        "    /* The object's position is constrained to a one meter level square, relative from the",
        "       object's initial position. */",
        "    location_lower -1.00 -0.00 -1.00",
        "    location_upper 1.00 0.00 1.00",
        "    /* This object's initial orientation (Roll, Yaw, Pitch) in degrees. */",
        "    orientation 0.00 0.00 0.00",
        "    /* The object's orientation is unconstrained (a range of a full turn). */",
        "    orientation_lower 0.00 0.00 0.00",
        "    orientation_upper 360.00 360.00 360.00",
        "    /* The object's initial linear velocity in meters/second. */",
        "    linear 0.00 0.00 0.00",
        "    /* The object's linear velocity is constrained to: 0.00 to 1000.0 longitudinal,",
        "       +/- 1000.0 vertical and +/- 500.0 latitudinal. */",
        "    linear_lower 0.00 -1000.00 -500.00",
        "    linear_upper 1000.00 1000.00 500.00",
        "    /* The object's initial angular velocity in degrees per second. */",
        "    angular 0.00 0.00 0.00",
        "    /* The object's angular velocity is constrained to: +/-10.00 longitudinal, vertical",
        "       and latitudinal. */",
        "    angular_lower -10.00 -10.00 -10.00",
        "    angular_upper 10.00 10.00 10.00",
        "    /* The object's center of mass and amount in kilos.  (The hull below, at uniform",
        "       density, has its centroid at (%.2f, %.2f, %.2f) and a volume of %.1f cubic"
        % (cen[0], cen[1], abs(cen[2]), vol),
        "       meters; the declared centre of mass lies inside it.) */",
        "    mass_amount 25000.00",
        "    mass_center 0.00 0.00 0.00",
        "    /* The object's ability to absorb local forces. (0.0 is perfectly inelastic) */",
        "    elasticity 0.80",
        "    /* The dimensions of the object's bounding volume (e.g. for collision detection). The",
        "       volume dimensions are calculated if this data is omitted.  The hull spans",
        "       x -8.4..7.6, y -1.05..3.3, z -7.1..7.1: inside these extents centred on the",
        "       origin. */",
        "    bv_radius 30.00",
        "    bv_latitude 15.00",
        "    bv_longitude 20.00",
        "    bv_vertical 8.0",
        "    /* The location of the object's local viewpoint: the pilot's eye, under the canopy.",
        "       REPAIRED: the sample's setviewpoint 0.00 38.241650 0.00 is 38 m above the",
        "       origin, outside the bounding volume (and its comment was never closed, so the",
        "       printed sample loses the field and the defend after it). */",
        "    setviewpoint 4.20 1.20 0.00",
        "defend",
        "",
        "/* These are ALL of the required force characteristics for this force.",
        "   The left engine's thrust, at the centre of its exhaust nozzle (the nozzle faces are",
        "   the rectangles z = 0.5..1.1, y = 0.0..1.0 at x = -4.0 on either side of the hull).",
        "   REPAIRED: the sample's force_origin_low 0.0 0.0 0.0 / force_origin_high",
        "   -4.5 0.5 -0.8 is inverted in X and excludes the origin in Y and Z.  The range the",
        "   paper describes - the point of thrust moving up to 0.5 m aft, behind the nozzle, in",
        "   afterburner - is low -4.5 0.5 -0.8, high -4.0 0.5 -0.8.",
        "   REPAIRED: the sample's force_direction -1.0 0.0 0.0 points aft; the paper says the",
        "   engine forces are \"initially directed forward (direction of the reactive force)\",",
        "   and forward is +X here (the linear velocity may range 0 to 1000 longitudinally only,",
        "   and the afterburner range lies toward -X), so the direction is 1.0 0.0 0.0. */",
        "defforce left_jet_engine",
        "    force_type non-deforming",
        "    force_origin -4.0 0.5 -0.8",
        "    force_origin_low -4.5 0.5 -0.8",
        "    force_origin_high -4.0 0.5 -0.8",
        "    force_direction 1.0 0.0 0.0",
        "    force_magnitude 8000.0",
        "    force_magnitude_constraints 0.0 10000",
        "    asleep no",
        "defend",
        "",
        "/* The right engine: the left one mirrored across the plane z = 0. */",
        "defforce right_jet_engine",
        "    force_type non-deforming",
        "    force_origin -4.0 0.5 0.8",
        "    force_origin_low -4.5 0.5 0.8",
        "    force_origin_high -4.0 0.5 0.8",
        "    force_direction 1.0 0.0 0.0",
        "    force_magnitude 8000.0",
        "    force_magnitude_constraints 0.0 10000",
        "    asleep no",
        "defend",
        "",
        "/* The next two definitions specify a polygon lighting/shading characteristic:",
        "   su25mat0 for the fuselage and nacelles, su25mat1 for the wings, tailplane and fin. */",
        "defmaterial su25mat0",
        "    emission 0.00 0.00 0.00",
        "    ambient 0.047059 0.086275 0.047059",
        "    diffuse 0.235294 0.431373 0.235294",
        "    specular 0.00 0.00 0.00",
        "    shininess 0.00",
        "    alpha 1.00",
        "defend",
        "",
        "defmaterial su25mat1",
        "    emission 0.00 0.00 0.00",
        "    ambient 0.047059 0.094118 0.047059",
        "    diffuse 0.235294 0.470588 0.235294",
        "    specular 0.00 0.00 0.00",
        "    shininess 0.00",
        "    alpha 1.00",
        "defend",
        "",
        "/* The hull: one closed surface of %d polygons, every edge shared by exactly two of" % len(m.faces),
        "   them and every polygon counter-clockwise seen from outside, so that its mass, centre",
        "   of mass and inertia can be computed from it.  Each defpoly gives its normal, its",
        "   number of vertices and the vertex coordinates.",
        "   The sample's one polygon (normal 0.875439 -0.483329 0.00, vertices 40.142231 6.476233",
        "   1.029732 / 39.087486 4.565808 -1.076130 / 40.142231 6.476233 -1.029732) is left out:",
        "   its normal does match its winding, but its vertices lie about 40 m forward of the",
        "   origin, beyond bv_radius 30 and bv_longitude 20 and 32 m ahead of this hull's nose -",
        "   it belongs to the original model's own, uncentred frame - and a lone triangle cannot",
        "   close up with the rest of a hull it shares no edges with.  (As printed it also lacks",
        "   its vertex count.) */",
        "",
        "/* A particular lighting/shading characteristic is activated: the fuselage",
        "   (nose cone, canopy, intakes, nacelles, nozzle faces, tail boom and tail cone). */",
    ]
    body = []
    n = write_polys(body, m, ["body", "wing"],
                    lambda t: "setmaterial su25mat0" if t == "body" else
                    "\n/* The wings, tailplane and fin. */\nsetmaterial su25mat1")
    for line in body:
        L += line.split("\n")
    return write("su25.off", L), n


# --------------------------------------------------------------------------- jet.off

def jet():
    m = hulls.jet()
    vol, cen = m.volume_centroid()
    # put the centroid of the (uniform-density) hull on the origin, in centimetre steps
    d = (-round(cen[0], 2), -round(cen[1], 2), 0.0)
    m.translate(d)
    vol, cen = m.volume_centroid()
    P = lambda p: (p[0] + d[0], p[1] + d[1], p[2] + d[2])   # design frame -> file frame
    nozzle_l, nozzle_r = P((-6.8, 0.0, -0.55)), P((-6.8, 0.0, 0.55))
    ail_l, ail_r = P((-3.2, -0.10, -4.0)), P((-3.2, -0.10, 4.0))
    stab = P((-5.8, 0.35, 0.0))
    wing = P((-d[0], -0.10, 0.0))       # x = 0: through the centre of mass
    drag = P((-d[0], 0.0, 0.0))         # x = 0, on the thrust line (the nozzles' height)
    rudder = P((-6.2, 2.0, 0.0))
    eye = P((3.8, 0.85, 0.0))
    nose = P((8.0, 0.0, 0.0))

    def engine(side, o):
        lo = (o[0] - 0.5, o[1], o[2])
        cruise = (o[0] - 0.25, o[1], o[2])
        return [
            "/* The %s engine: thrust at the centre of its nozzle, directed forward (the" % side,
            "   reactive force), zero at idle, 80 kN at full afterburner.  The point of thrust",
            "   may move 0.5 m aft, behind the nozzle, in afterburner (the throttle moves it).",
            "   Its own values are those of the throttle's neutral, cruise: 40 kN, 0.25 m aft. */",
            "defforce %s_engine" % side,
            "    force_type non-deforming",
            "    force_origin %s" % v3(cruise),
            "    force_origin_low %s" % v3(lo),
            "    force_origin_high %s" % v3(o),
            "    force_direction 1.0 0.0 0.0",
            "    force_magnitude 40000.0",
            "    force_magnitude_constraints 0.0 80000.0",
            "    asleep no",
            "defend",
            "",
        ]

    def aileron(side, o):
        return [
            "/* The %s aileron: the lift of the outer %s wing, 10 kN at neutral stick; the" % (side, side),
            "   stick's roll moves it between 0 and 20 kN. */",
            "defforce %s_aileron" % side,
            "    force_origin %s" % v3(o),
            "    force_direction 0.0 1.0 0.0",
            "    force_magnitude 10000.0",
            "    force_magnitude_constraints 0.0 20000.0",
            "defend",
            "",
        ]

    L = [
        "/* jet.off - a generic twin-engine jet fighter with Layer 3 action control.",
        " *",
        " * The paper's example of action control (\"Objects And Action Control\"): three forces",
        " * describe two ailerons and one stabilizer, driven by one input source, the pilot's",
        " * stick - its lateral rotation (roll) moves the ailerons, its longitudinal rotation",
        " * (pitch) the stabilizer - and further mappings for the throttle and the rudder pedals",
        " * make the airplane fully controllable from input-device position and rotation.",
        " *",
        " * Object frame: X longitudinal with the nose toward +X, Y up, Z lateral with the right",
        " * wing toward +Z.  Rotations are (roll, yaw, pitch) about (X, Y, Z), right-handed:",
        " * positive roll lowers the right wing, positive yaw turns the nose left, positive",
        " * pitch raises the nose.",
        " *",
        " * How its forces are sized.  It is trimmed for straight and level flight at 150 m/s,",
        " * with the throttle at cruise (its neutral pose: half of its 0.1 m travel) and the",
        " * stick and pedals neutral, under standard gravity (the global force below).  In the",
        " * paper's force model a local force is a constant vector in the object's frame until",
        " * a control moves it: lift and drag do not change with speed, so they are sized for",
        " * this one flight condition, where the trim is exact.",
        " *   - Weight: 16000 kg x 9.80665 m/s^2 = 156906.4 N, down.",
        " *   - Lift: the wing's own 144406.4 N through the centre of mass (x = 0), and the",
        " *     ailerons' (the outer wings) 10 kN each at x = -1.56 m, less the stabilizer's",
        " *     7.5 kN of down-force at x = -4.16 m: 144406.4 + 20000 - 7500 = 156906.4 N, up.",
        " *   - Pitch: the ailerons' lift, 1.56 m behind the centre of mass, lowers the nose by",
        " *     1.56 x 20000 = 31200 N m; the stabilizer's down-force, 4.16 m behind it, raises",
        " *     it by 4.16 x 7500 = 31200 N m.  The stick's +/-20 degrees of pitch move the",
        " *     down-force between 2.5 and 12.5 kN: +/-20800 N m, nose up or down.",
        " *   - Thrust and drag: each engine gives 40 kN at cruise, and the airframe's drag,",
        " *     80 kN aft, takes the 80 kN away.  Both act 0.15 m below the centre of mass, so",
        " *     they balance in pitch as they do in force.  Full throttle (0.1 m, 160 kN)",
        " *     accelerates the jet at 5 m/s^2 and raises the nose by 0.15 x 80000 = 12000 N m;",
        " *     idle (0 m, no thrust) slows it at 5 m/s^2 and lowers the nose as much.",
        " *   - Roll and yaw: the forces are symmetric about the X-Y plane, so they give none.",
        " * So `offc sim examples/jet.off --duration 60` flies 9000 m straight on, its height",
        " * and attitude unchanged (tests/unit/test_drive.c, test_level_flight); the Mover",
        " * Tool's drive starts from there.  A slower or faster jet has the same lift: it does",
        " * not stall, and it does not climb; a designer adds forces a control moves to model",
        " * more (flaps, spoilers), as the paper does.",
        " *",
        " * Test-drive (tests/unit/test_drive.c checks each against its mapping's moments):",
        " *   offc sim examples/jet.off --control stick.rot=0,0,20     stick back: nose up",
        " *   offc sim examples/jet.off --control stick.rot=20,0,0     stick right: roll right",
        " *   offc sim examples/jet.off --control pedals.rot=0,20,0    left pedal: nose left",
        " *   offc sim examples/jet.off --control throttle.trans=0.1,0,0   full throttle: 5 m/s^2",
        " *   offc sim examples/jet.off --control throttle.trans=0,0,0     idle: -5 m/s^2",
        " * (degrees and metres; add @TIME to move a control later in the run).",
        " * Written by examples/gen/make_examples.py (hull: examples/gen/hulls.py).",
        " */",
        "",
        "/* Units: SI, angles in degrees. */",
        "defunits",
        "    dimension meters",
        "    force newtons",
        "    mass kilograms",
        "    angle degrees",
        "    time seconds",
        "defend",
        "",
        "/* The jet's physique, initial state and motion bounds. */",
        "defphysics",
        "    /* Created in flight: 150 m/s straight and level. */",
        "    location 0.0 0.0 0.0",
        "    location_lower -100000.0 -1000.0 -100000.0",
        "    location_upper 100000.0 15000.0 100000.0",
        "    orientation 0.0 0.0 0.0",
        "    /* Roll and yaw unconstrained (a full turn), pitch within +/-90 degrees. */",
        "    orientation_lower -180.0 -180.0 -90.0",
        "    orientation_upper 180.0 180.0 90.0",
        "    linear 150.0 0.0 0.0",
        "    linear_lower 0.0 -200.0 -50.0",
        "    linear_upper 600.0 200.0 50.0",
        "    angular 0.0 0.0 0.0",
        "    angular_lower -180.0 -30.0 -60.0",
        "    angular_upper 180.0 30.0 60.0",
        "    /* 16 tonnes.  The hull's uniform-density centroid is on the origin (%.3f, %.3f,"
        % (cen[0], cen[1]),
        "       %.3f) and so is the declared centre of mass.  The inertia tensor, kg m^2 about"
        % abs(cen[2]),
        "       the centre of mass (Ixx Iyy Izz Ixy Ixz Iyz), is a fighter's, not the uniform",
        "       hull's: the fuel, engines and equipment make the real mass far from uniform.",
        "       Ixy is the tensor's entry, -(integral of x y dm): a fighter's aerospace product",
        "       of inertia Ixz (z down) of 1500 is +1500 here, as the hull's own sign says. */",
        "    mass_amount 16000.0",
        "    mass_center 0.0 0.0 0.0",
        "    inertia 35000.0 210000.0 185000.0 1500.0 0.0 0.0",
        "    elasticity 0.3",
        "    /* Bounding volume: the hull spans x %s..%s, y %s..%s, z %s..%s. */"
        % tuple(fmt(v) for v in (min(p[0] for p in m.verts), max(p[0] for p in m.verts),
                                 min(p[1] for p in m.verts), max(p[1] for p in m.verts),
                                 min(p[2] for p in m.verts), max(p[2] for p in m.verts))),
    ] + bv_lines(m) + [
        "    /* Its DIS entity type (SISO-REF-010): a platform (1) of the air (2), United States",
        "       (225), fighter/air defence (1); subcategory, specific and extra unset. */",
        "    dis_entity_type 1 2 225 1 0 0 0",
        "    /* The pilot's eye, under the canopy. */",
        "    setviewpoint %s" % v3(eye),
        "defend",
        "",
        "/* Standard gravity, which the forces below are sized against. */",
        "defglobalforce gravity",
        "    force_type gravity",
        "    force_direction 0.0 -1.0 0.0",
        "    acceleration 9.80665",
        "defend",
        "",
    ]
    L += engine("left", nozzle_l) + engine("right", nozzle_r)
    L += [
        "/* The wing's lift: what the ailerons and the stabilizer leave of the weight, through",
        "   the centre of mass (the wing's centre of pressure is on it), so it turns nothing. */",
        "defforce wing_lift",
        "    force_origin %s" % v3(wing),
        "    force_direction 0.0 1.0 0.0",
        "    force_magnitude 144406.4",
        "defend",
        "",
    ]
    L += aileron("left", ail_l) + aileron("right", ail_r)
    L += [
        "/* The stabilizer: the horizontal tail's down-force, 7.5 kN at neutral stick (what",
        "   trims the ailerons' pitching moment); pulling the stick back (positive pitch) adds",
        "   down-force and raises the nose. */",
        "defforce stabilizer",
        "    force_origin %s" % v3(stab),
        "    force_direction 0.0 -1.0 0.0",
        "    force_magnitude 7500.0",
        "    force_magnitude_constraints 0.0 15000.0",
        "defend",
        "",
        "/* The airframe's drag: what the engines give at cruise, aft, on the thrust line. */",
        "defforce drag",
        "    force_origin %s" % v3(drag),
        "    force_direction -1.0 0.0 0.0",
        "    force_magnitude 80000.0",
        "defend",
        "",
        "/* The rudder: the fin's side force, zero at neutral pedals.  Its magnitude is signed -",
        "   a negative magnitude pushes along -Z - so one force serves both pedals. */",
        "defforce rudder",
        "    force_origin %s" % v3(rudder),
        "    force_direction 0.0 0.0 1.0",
        "    force_magnitude 0.0",
        "    force_magnitude_constraints -5000.0 5000.0",
        "defend",
        "",
        "/* The controls: their neutral poses and ranges. */",
        "/* The stick rotates +/-20 degrees in roll (lateral) and in pitch (longitudinal). */",
        "defcontrol stick",
        "    rotation 0.0 0.0 0.0",
        "    rotation_lower -20.0 0.0 -20.0",
        "    rotation_upper 20.0 0.0 20.0",
        "defend",
        "",
        "/* The throttle lever travels 0.1 m forward, from idle (0) to full afterburner; its",
        "   neutral pose is cruise, half way, where the engines' thrust is their own values. */",
        "defcontrol throttle",
        "    translation 0.05 0.0 0.0",
        "    translation_lower 0.0 0.0 0.0",
        "    translation_upper 0.1 0.0 0.0",
        "defend",
        "",
        "/* The rudder pedals, as a yaw rotation of +/-20 degrees (left pedal positive: nose left). */",
        "defcontrol pedals",
        "    rotation 0.0 0.0 0.0",
        "    rotation_lower 0.0 -20.0 0.0",
        "    rotation_upper 0.0 20.0 0.0",
        "defend",
        "",
        "/* The mappings.  Each 3x3 matrix (row-major) takes the change of the control's",
        "   rotation (roll, yaw, pitch) or translation (x, y, z) from neutral to the change of",
        "   the force's origin or vector (x, y, z); matrices left out are zero. */",
        "",
        "/* Stick roll: +20 degrees (stick right) adds 10 kN of lift to the left wing and takes",
        "   10 kN from the right one: 500 N per degree, opposite signs. */",
        "defmapping stick_roll_left",
        "    object stick",
        "    force left_aileron",
        "    rot_to_force_vector 0.0 0.0 0.0  500.0 0.0 0.0  0.0 0.0 0.0",
        "defend",
        "",
        "defmapping stick_roll_right",
        "    object stick",
        "    force right_aileron",
        "    rot_to_force_vector 0.0 0.0 0.0  -500.0 0.0 0.0  0.0 0.0 0.0",
        "defend",
        "",
        "/* Stick pitch: +20 degrees (stick back) adds 5 kN of tail down-force (-Y), -20 takes",
        "   5 kN away: 250 N per degree. */",
        "defmapping stick_pitch",
        "    object stick",
        "    force stabilizer",
        "    rot_to_force_vector 0.0 0.0 0.0  0.0 0.0 -250.0  0.0 0.0 0.0",
        "defend",
        "",
        "/* Throttle: 0.1 m of lever travel gives 80 kN along each engine's direction (+X),",
        "   800000 N per metre, and moves the point of thrust 0.5 m aft (-5 m per metre): from",
        "   cruise, 0.05 m back to idle takes the 40 kN away, 0.05 m on doubles it. */",
        "defmapping throttle_left",
        "    object throttle",
        "    force left_engine",
        "    trans_to_force_origin -5.0 0.0 0.0  0.0 0.0 0.0  0.0 0.0 0.0",
        "    trans_to_force_vector 800000.0 0.0 0.0  0.0 0.0 0.0  0.0 0.0 0.0",
        "defend",
        "",
        "defmapping throttle_right",
        "    object throttle",
        "    force right_engine",
        "    trans_to_force_origin -5.0 0.0 0.0  0.0 0.0 0.0  0.0 0.0 0.0",
        "    trans_to_force_vector 800000.0 0.0 0.0  0.0 0.0 0.0  0.0 0.0 0.0",
        "defend",
        "",
        "/* Pedals: +20 degrees of yaw (nose left) pushes the tail right (+Z) with 5 kN: 250 N",
        "   per degree. */",
        "defmapping pedals_rudder",
        "    object pedals",
        "    force rudder",
        "    rot_to_force_vector 0.0 0.0 0.0  0.0 0.0 0.0  0.0 250.0 0.0",
        "defend",
        "",
        "/* Materials: a light grey airframe and darker flying surfaces. */",
        "defmaterial jet_airframe",
        "    ambient 0.12 0.13 0.14",
        "    diffuse 0.55 0.58 0.62",
        "    specular 0.20 0.20 0.20",
        "    shininess 20.0",
        "defend",
        "",
        "defmaterial jet_surfaces",
        "    ambient 0.08 0.09 0.10",
        "    diffuse 0.40 0.43 0.47",
        "    specular 0.10 0.10 0.10",
        "    shininess 10.0",
        "defend",
        "",
        "/* The hull: one closed, outward-wound surface of %d polygons.  Nose at %s." % (len(m.faces), v3(nose)),
        "   The fuselage: radome, canopy, intake faces, engine bay, and the nozzle plane (the",
        "   tail cap, with both nozzles on it). */",
    ]
    body = []
    n = write_polys(body, m, ["body", "wing"],
                    lambda t: "setmaterial jet_airframe" if t == "body" else
                    "\n/* The wings, tailplanes and fin. */\nsetmaterial jet_surfaces")
    for line in body:
        L += line.split("\n")
    return write("jet.off", L), n, {"nozzles": (nozzle_l, nozzle_r), "ailerons": (ail_l, ail_r),
                                    "stab": stab, "rudder": rudder, "eye": eye}


# --------------------------------------------------------------------------- cube.off

def cube():
    m = Mesh()
    h = 0.5
    c = [(x, y, z) for x in (-h, h) for y in (-h, h) for z in (-h, h)]
    # each face counter-clockwise seen from outside
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    for q in quads:
        m.add([c[i] for i in q], "cube")
    m.flip_if_inside_out()
    L = [
        "/* cube.off - the simplest complete NPSOFF object: a 1 m cube centred on the origin.",
        " * Six quadrilaterals, each counter-clockwise seen from outside with its outward normal;",
        " * every edge is shared by two of them, so the cube is a closed solid whose mass",
        " * (density x 1 cubic metre = 700 kg), centre of mass (the origin) and inertia",
        " * (m a^2 / 6 = 116.67 kg m^2 about each axis) can be computed from it. */",
        "",
        "defunits",
        "    dimension meters",
        "    force newtons",
        "    mass kilograms",
        "    angle degrees",
        "    time seconds",
        "defend",
        "",
        "/* Only the density is given: mass, centre of mass and inertia are computed. */",
        "defphysics",
        "    density 700.0",
        "    elasticity 0.5",
        "defend",
        "",
        "defmaterial cube_wood",
        "    ambient 0.15 0.10 0.05",
        "    diffuse 0.70 0.50 0.25",
        "    specular 0.05 0.05 0.05",
        "    shininess 5.0",
        "    alpha 1.0",
        "defend",
        "",
    ]
    n = write_polys(L, m, ["cube"], lambda t: "setmaterial cube_wood")
    return write("cube.off", L), n


# ------------------------------------------------------------------ breakable_cube.off

def breakable_cube():
    """The cube of README's --explode tour (and of tests/unit/test_sim.c): a 2 m shell of
    6 kg whose +X face, written last, breaks at 100 N/m^2 and bends at 10 N/m^2."""
    m = Mesh()
    h = 1.0
    c = [(x, y, z) for x in (-h, h) for y in (-h, h) for z in (-h, h)]
    quads = [(0, 1, 3, 2), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3), (4, 6, 7, 5)]
    for i, q in enumerate(quads):
        m.add([c[k] for k in q], "face" if i == 5 else "walls")
    m.flip_if_inside_out()
    # A thin shell of side s: I = 5 m s^2 / 18 about each axis through the centre.
    inertia = fmt(5.0 * 6.0 * 2.0 ** 2 / 18.0)
    L = [
        "/* breakable_cube.off - a 2 m cube with a breakable face, for deforming forces.",
        " * A shell of 6 kg (thin walls, so its mass and inertia are stated: I = 5 m s^2 / 18",
        " * about each axis).  Its five walls keep the default thresholds, which are infinite:",
        " * an explosion only pushes them.  Its +X face, last, follows 'setthreshold': a",
        " * pressure of 100 N/m^2 breaks it into shards, 10 N/m^2 bends it.  Try",
        " *   offc sim examples/breakable_cube.off --duration 1 --explode 2,0,0,1000@0.5",
        " * 1000 N at 1 m from the face breaks it (6,0,0 bends it, 21,0,0 only pushes it). */",
        "",
        "defunits",
        "    dimension meters",
        "    force newtons",
        "    mass kilograms",
        "    angle degrees",
        "    time seconds",
        "defend",
        "",
        "defphysics",
        "    mass_amount 6.0",
        "    mass_center 0.0 0.0 0.0",
        "    inertia %s %s %s 0.0 0.0 0.0" % (inertia, inertia, inertia),
        "    elasticity 0.5",
        "defend",
        "",
        "defmaterial crate_board",
        "    ambient 0.15 0.12 0.08",
        "    diffuse 0.60 0.48 0.30",
        "    specular 0.05 0.05 0.05",
        "    shininess 5.0",
        "    alpha 1.0",
        "defend",
        "",
    ]
    n = write_polys(L, m, ["walls", "face"],
                    lambda t: "setmaterial crate_board" if t == "walls"
                    else "setthreshold break 100.0 bend 10.0")
    return write("breakable_cube.off", L), n


# --------------------------------------------------------------------------- auv.off

G_FT = 9.80665 / 0.3048          # 32.174049 ft/s^2
SEAWATER = 64.0                  # lbf per cubic foot


def auv():
    m = hulls.auv()
    vol, cen = m.volume_centroid()
    buoy = round(SEAWATER * vol, 1)
    weight = buoy - 1.0
    mass = round(weight / G_FT, 3)
    L = [
        "/* auv.off - an autonomous underwater vehicle in the manner of the NPS AUV II.",
        " *",
        " * The paper cites the NPS AUV work (Jurewicz 1989) as the physically-based simulation",
        " * whose dynamics were hard-coded; here they are data.  The file is written in US",
        " * customary units - feet, pounds-force, slugs - so every number below is converted",
        " * when it is read: lengths x 0.3048 m, forces x 4.448222 N, masses x 14.593903 kg,",
        " * accelerations x 0.3048 m/s^2, and so on.",
        " *",
        " * Object frame: X forward (bow toward +X), Y up, Z to starboard (right).",
        " * Written by examples/gen/make_examples.py (hull: examples/gen/hulls.py).",
        " */",
        "",
        "defunits",
        "    dimension feet",
        "    force lbf",
        "    mass slug",
        "    angle degrees",
        "    time seconds",
        "defend",
        "",
        "/* The vehicle.  It starts 20 ft deep and may not rise above the surface; it may dive",
        "   200 ft deeper and range 3000 ft in any horizontal direction. */",
        "defphysics",
        "    location 0.0 0.0 0.0",
        "    location_lower -3000.0 -200.0 -3000.0",
        "    location_upper 3000.0 20.0 3000.0",
        "    orientation 0.0 0.0 0.0",
        "    orientation_lower -30.0 -180.0 -45.0",
        "    orientation_upper 30.0 180.0 45.0",
        "    /* Up to 6 ft/s (3.5 knots) ahead, 1 ft/s astern. */",
        "    linear 0.0 0.0 0.0",
        "    linear_lower -1.0 -2.0 -1.0",
        "    linear_upper 6.0 2.0 1.0",
        "    angular 0.0 0.0 0.0",
        "    angular_lower -30.0 -30.0 -30.0",
        "    angular_upper 30.0 30.0 30.0",
        "    /* %.3f slug is %.1f lbf of weight, 1 lbf less than the buoyancy below (the hull's"
        % (mass, mass * G_FT),
        "       %.3f cubic feet of sea water at 64 lbf per cubic foot), so the vehicle floats"
        % vol,
        "       up slowly if its thrusters fail.  The centre of mass sits 0.05 ft below the",
        "       hull's centroid (%.3f, %.3f, %.3f), the centre of buoyancy, which keeps it"
        % (cen[0], abs(cen[1]), abs(cen[2])),
        "       upright. */",
        "    mass_amount %s" % fmt(mass),
        "    mass_center %s" % v3((round(cen[0], 2), -0.05, 0.0)),
        "    elasticity 0.2",
        "    /* The bow camera. */",
        "    setviewpoint 3.3 0.1 0.0",
        "defend",
        "",
        "/* The two stern screws, on the stern cap either side of the centre line: forward",
        "   thrust up to 15 lbf each, reverse up to 5 lbf (a negative magnitude acts against",
        "   the direction). */",
    ]
    for side, z in (("port", -0.2), ("starboard", 0.2)):
        L += [
            "defforce %s_screw" % side,
            "    force_origin -3.6 0.0 %s" % fmt(z),
            "    force_direction 1.0 0.0 0.0",
            "    force_magnitude 0.0",
            "    force_magnitude_constraints -5.0 15.0",
            "defend",
            "",
        ]
    L += [
        "/* Four tunnel thrusters through the hull, two vertical and two lateral, each",
        "   reversible: +/-6 lbf. */",
    ]
    for name, x, d in (("bow_vertical", 2.4, "0.0 1.0 0.0"), ("stern_vertical", -2.2, "0.0 1.0 0.0"),
                       ("bow_lateral", 2.2, "0.0 0.0 1.0"), ("stern_lateral", -2.4, "0.0 0.0 1.0")):
        L += [
            "defforce %s_thruster" % name,
            "    force_origin %s 0.0 0.0" % fmt(x),
            "    force_direction %s" % d,
            "    force_magnitude 0.0",
            "    force_magnitude_constraints -6.0 6.0",
            "defend",
            "",
        ]
    L += [
        "/* The environment.  Gravity: 32.174049 ft/s^2 is standard gravity, 9.80665 m/s^2. */",
        "defglobalforce gravity",
        "    force_type gravity",
        "    force_direction 0.0 -1.0 0.0",
        "    acceleration %.6f" % G_FT,
        "defend",
        "",
        "/* Buoyancy, as a constant upward push: the weight of the sea water the hull displaces. */",
        "defglobalforce buoyancy",
        "    force_type constant",
        "    force_direction 0.0 1.0 0.0",
        "    force_magnitude %s" % fmt(buoy),
        "defend",
        "",
        "/* Water drag: 1.0 lbf per ft/s plus 0.9 lbf per (ft/s)^2, so the two screws' 30 lbf",
        "   balance the drag at about 5.3 ft/s. */",
        "defglobalforce water_drag",
        "    force_type drag",
        "    linear_drag 1.0",
        "    quadratic_drag 0.9",
        "defend",
        "",
        "defmaterial auv_grey",
        "    ambient 0.10 0.10 0.10",
        "    diffuse 0.50 0.52 0.55",
        "    specular 0.30 0.30 0.30",
        "    shininess 30.0",
        "defend",
        "",
        "/* The hull: one closed, outward-wound mesh of %d faces - a rounded bow, a flat-sided" % len(m.faces),
        "   twelve-sided body, a tapered stern, two stern planes and two rudders.  Faces list",
        "   their vertices (indices from 0) counter-clockwise seen from outside. */",
        "setmaterial auv_grey",
    ]
    n = write_pmesh(L, m, "auv_hull")
    return write("auv.off", L), n, (vol, cen, buoy, mass)


# --------------------------------------------------------------------------- primitives.off

def tetrahedron():
    m = Mesh()
    a, b, c, d = (3.0, 0.0, -0.5), (4.0, 0.0, -0.5), (3.5, 0.0, 0.5), (3.5, 1.0, -0.1)
    for f in ((a, c, b), (a, b, d), (b, c, d), (c, a, d)):
        m.add(list(f), "t")
    m.flip_if_inside_out()
    return m


def primitives():
    t = tetrahedron()
    L = [
        "/* primitives.off - every parametrized primitive, an indexed mesh and a line, with",
        " * materials, a texture, two lights, a lighting model and deformation thresholds.",
        " * The shapes stand in a row along X, apart from one another, on the plane y = 0.",
        " */",
        "",
        "defunits",
        "    dimension meters",
        "    force newtons",
        "    mass kilograms",
        "    angle degrees",
        "    time seconds",
        "defend",
        "",
        "/* Aluminium throughout: the masses are computed from the closed shapes. */",
        "defphysics",
        "    density 2700.0",
        "    elasticity 0.6",
        "defend",
        "",
        "/* A white sun, directional (w = 0: it shines from the direction 1 2 1.5). */",
        "deflight sun",
        "    color 1.0 1.0 0.95",
        "    ambient 0.1 0.1 0.1",
        "    position 1.0 2.0 1.5 0.0",
        "defend",
        "",
        "/* A spot lamp 3 m above the sphere, pointing down, 30 degree half-angle. */",
        "deflight lamp",
        "    color 1.0 0.9 0.7",
        "    ambient 0.0 0.0 0.0",
        "    position 0.0 3.0 0.0 1.0",
        "    spot_direction 0.0 -1.0 0.0",
        "    spot_exponent 10.0",
        "    spot_cutoff 30.0",
        "defend",
        "",
        "defmaterial red_plastic",
        "    ambient 0.10 0.02 0.02",
        "    diffuse 0.70 0.10 0.10",
        "    specular 0.50 0.50 0.50",
        "    shininess 60.0",
        "defend",
        "",
        "defmaterial green_matte",
        "    ambient 0.02 0.08 0.02",
        "    diffuse 0.15 0.55 0.15",
        "defend",
        "",
        "defmaterial blue_glass",
        "    ambient 0.01 0.02 0.08",
        "    diffuse 0.10 0.20 0.60",
        "    specular 0.80 0.80 0.90",
        "    shininess 100.0",
        "    alpha 0.5",
        "defend",
        "",
        "defmaterial gold",
        "    ambient 0.25 0.20 0.07",
        "    diffuse 0.75 0.61 0.23",
        "    specular 0.63 0.56 0.37",
        "    shininess 51.2",
        "defend",
        "",
        "defmaterial glow",
        "    emission 0.9 0.9 0.3",
        "    diffuse 0.0 0.0 0.0",
        "defend",
        "",
        "/* A texture image (SGI .rgb, 8 x 8 checkerboard) beside this file. */",
        "deftexture checker \"checker.rgb\"",
        "",
        "/* A lighting model: some scene ambient light, distance attenuation, one-sided. */",
        "deflmodel scene",
        "    ambient 0.2 0.2 0.2",
        "    local_viewer no",
        "    attenuation 1.0 0.05",
        "    attenuation2 0.01",
        "    two_side no",
        "defend",
        "",
        "/* Lights and the lighting model are switched on for everything that follows. */",
        "setlmodel scene",
        "setlight sun",
        "setlight lamp",
        "",
        "/* A cylinder standing on its base at x = -3: radius 0.5 m, 1 m tall, at most 32",
        "   polygons. */",
        "setmaterial red_plastic",
        "defcylinder can",
        "    radius 0.5",
        "    height 1.0",
        "    center -3.0 0.0 0.0",
        "    axis 0.0 1.0 0.0",
        "    quality 32",
        "defend",
        "",
        "/* A cone on its base at x = -1.5, apex 1.2 m up. */",
        "setmaterial green_matte",
        "defcone",
        "    radius 0.5",
        "    height 1.2",
        "    center -1.5 0.0 0.0",
        "    axis 0.0 1.0 0.0",
        "    quality 24",
        "defend",
        "",
        "/* A sphere resting on the ground at the origin. */",
        "setmaterial blue_glass",
        "defsphere ball",
        "    radius 0.5",
        "    center 0.0 0.5 0.0",
        "    quality 96",
        "defend",
        "",
        "/* Polygons from here on break under 2 MN/m^2 and bend under 0.5 MN/m^2. */",
        "setthreshold break 2000000.0 bend 500000.0",
        "",
        "/* A tetrahedron as an indexed mesh at x = 3..4; each face lists its size and its",
        "   vertex indices (from 0), counter-clockwise seen from outside. */",
        "setmaterial gold",
    ]
    nt = write_pmesh(L, t, "tetra")
    L += [
        "",
        "/* A polyline: the X axis under the row of shapes, and a mast over the tetrahedron. */",
        "setmaterial glow",
        "defline 2  -4.0 0.0 0.0  4.5 0.0 0.0",
        "defline 3  3.5 1.0 -0.1  3.5 1.5 -0.1  3.8 1.4 -0.1",
        "",
        "/* A box at x = 1.5 turned 30 degrees about Y, textured with the checkerboard.",
        "   (The texture applies to all that follows, so the box comes last.) */",
        "setmaterial red_plastic",
        "settexture checker",
        "defbox crate",
        "    size 1.0 0.6 0.8",
        "    center 1.5 0.3 0.0",
        "    orientation 0.0 30.0 0.0",
        "    quality 6",
        "defend",
    ]
    return write("primitives.off", L), nt


def checker_rgb():
    """An 8 x 8 RGB checkerboard in SGI image format (uncompressed, 1 byte per channel)."""
    xs = ys = 8
    hdr = struct.pack(">hBBHHHHii4s80si", 474, 0, 1, 3, xs, ys, 3, 0, 255, b"\0" * 4,
                      b"checker".ljust(80, b"\0"), 0)
    hdr = hdr.ljust(512, b"\0")
    planes = b""
    for ch in range(3):
        for y in range(ys):
            for x in range(xs):
                dark = (x // 2 + y // 2) % 2
                planes += bytes([(40, 40, 40)[ch] if dark else (230, 220, 200)[ch]])
    path = os.path.join(OUT, "checker.rgb")
    with open(path, "wb") as f:
        f.write(hdr + planes)
    return path


# --------------------------------------------------------------------------- car.off

def box_faces(m, lo, hi, tag):
    c = [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    for q in [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]:
        m.add([c[i] for i in q], tag)


def wheel_faces(m, cx, cz, r, w, tag):
    """An octagonal wheel about the Z axis through (cx, r', cz), its lowest side flat on y = 0."""
    a0 = math.pi / 8
    rc = r / math.cos(a0)          # the corner radius that puts the flat sides at r
    ring = [(cx + rc * math.cos(a0 + k * math.pi / 4 - math.pi / 2), r + rc * math.sin(a0 + k * math.pi / 4 - math.pi / 2))
            for k in range(8)]
    z0, z1 = cz - w / 2, cz + w / 2
    m.add([(x, y, z1) for x, y in ring], tag)
    m.add([(x, y, z0) for x, y in reversed(ring)], tag)
    for k in range(8):
        (xa, ya), (xb, yb) = ring[k], ring[(k + 1) % 8]
        m.add([(xa, ya, z0), (xb, yb, z0), (xb, yb, z1), (xa, ya, z1)], tag)


def car():
    """The car of the README's contact tour and of tests/unit/test_sim.c: a 1200 kg body on
    four wheels whose lowest sides touch y = 0 of its frame, driven by an engine force at
    axle height through a throttle."""
    m = Mesh()
    box_faces(m, (-2.0, 0.35, -0.8), (2.0, 1.35, 0.8), "body")
    for cx in (-1.3, 1.3):
        for cz in (-0.85, 0.85):
            wheel_faces(m, cx, cz, 0.35, 0.25, "wheels")
    m.flip_if_inside_out()
    L = [
        "/* car.off - a car on four wheels that drives on the ground and stops (issue 15).",
        " *",
        " * A 4 m x 1 m x 1.6 m body on four octagonal wheels (radius 0.35 m) whose lowest sides lie",
        " * on y = 0 of the object frame, so on a ground plane at 0 (offc sim --ground) the origin",
        " * stays at 0.  It collides as the convex hull of its vertices: the hull's bottom is the",
        " * rectangle of the four wheels' lowest sides, so the car stands on four contact patches and",
        " * an engine force at axle height pitches it onto them, not over.  The runtime has no wheel",
        " * joints: the wheels do not turn, and 'friction' stands for what slows a rolling car",
        " * (rolling resistance and brakes together, 0.1).  Full throttle, 4 kN, accelerates it at",
        " * 4000 / 1200 - 0.1 g = 2.352 m/s^2; off, friction stops it at 0.1 g = 0.981 m/s^2:",
        " *",
        " *   offc sim examples/car.off --ground --control throttle.trans=1,0,0 \\",
        " *       --control throttle.trans=0,0,0@4 --duration 16",
        " *",
        " * drives 4 s to 9.41 m/s and 18.8 m, then stops 45.1 m further on, at 63.9 m. */",
        "",
        "defunits",
        "    dimension meters",
        "    force newtons",
        "    mass kilograms",
        "    angle degrees",
        "    time seconds",
        "defend",
        "",
        "/* The mass is stated; its centre and inertia are computed from the geometry. */",
        "defphysics car",
        "    mass_amount 1200.0",
        "    elasticity 0.0",
        "    collision_shape hull",
        "    friction 0.1",
        "defend",
        "",
        "defglobalforce gravity",
        "    force_type gravity",
        "defend",
        "",
        "/* The engine pushes at the rear axle, at axle height; the throttle sets it. */",
        "defforce engine",
        "    force_origin -1.3 0.35 0.0",
        "    force_direction 1.0 0.0 0.0",
        "    force_magnitude 0.0",
        "    force_magnitude_constraints 0.0 4000.0",
        "defend",
        "",
        "/* The throttle pedal travels 0 (off) to 1 (full). */",
        "defcontrol throttle",
        "    translation 0.0 0.0 0.0",
        "    translation_lower 0.0 0.0 0.0",
        "    translation_upper 1.0 0.0 0.0",
        "defend",
        "",
        "/* Full throttle is 4 kN forward. */",
        "defmapping throttle_engine",
        "    object throttle",
        "    force engine",
        "    trans_to_force_vector 4000.0 0.0 0.0  0.0 0.0 0.0  0.0 0.0 0.0",
        "defend",
        "",
        "defmaterial car_paint",
        "    ambient 0.10 0.02 0.02",
        "    diffuse 0.70 0.10 0.10",
        "    specular 0.50 0.50 0.50",
        "    shininess 40.0",
        "    alpha 1.0",
        "defend",
        "",
        "defmaterial car_tyre",
        "    ambient 0.02 0.02 0.02",
        "    diffuse 0.10 0.10 0.10",
        "    specular 0.05 0.05 0.05",
        "    shininess 5.0",
        "    alpha 1.0",
        "defend",
        "",
    ]
    n = write_polys(L, m, ["body", "wheels"],
                    lambda t: "setmaterial car_paint" if t == "body" else "setmaterial car_tyre")
    return write("car.off", L), n


if __name__ == "__main__":
    print(su25())
    print(jet()[:2])
    print(cube())
    print(breakable_cube())
    print(auv())
    print(primitives())
    print(checker_rgb())
    print(car())
