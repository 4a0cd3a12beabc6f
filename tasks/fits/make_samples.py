#!/usr/bin/env python3
"""Writes the sample inputs of `touchfit fit` (docs/estimate.md): synthetic contact data from
known poses with 20 um noise, seeded, standard library only. Run from this directory:
    python3 make_samples.py
The "truth" field of each file records what generated it; the fit ignores it."""
import json, math, random

def rz(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]

def rx(a):
    c, s = math.cos(a), math.sin(a)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]

def mm(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

def mv(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]

def add(a, b): return [x + y for x, y in zip(a, b)]
def sub(a, b): return [x - y for x, y in zip(a, b)]
def scale(a, s): return [x * s for x in a]
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def norm(a): return math.sqrt(dot(a, a))
def unit(a): return scale(a, 1.0 / norm(a))
def cross(a, b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]

def pose16(r, t):
    return [round(v, 12) for v in
            [r[0][0], r[0][1], r[0][2], t[0], r[1][0], r[1][1], r[1][2], t[1],
             r[2][0], r[2][1], r[2][2], t[2], 0.0, 0.0, 0.0, 1.0]]

def rnd(v): return [round(x, 9) for x in v]

def noise(rng, s): return [rng.gauss(0, s) for _ in range(3)]

def write(name, data):
    with open(name, "w") as f:
        json.dump(data, f, indent=None, separators=(",", ":"))
        f.write("\n")

rng = random.Random(2014)

# 1. The slide of Sec. 4.5 / Eq. 66 -> 67: vertex of A along B's face, table normal known.
#    Poses x_we (tool pointing down), grasp x_ea, the contact vertex in A's frame.
theta = math.atan2(-0.0863, 0.9963)
x66_r = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
x66_t = [0.4084, 0.0, -0.01]
r_true = mm(rz(theta), x66_r)
n_true, along = [r_true[i][0] for i in range(3)], [r_true[i][2] for i in range(3)]
p_last = [0.50884, 0.11667, 0.02]
r_we = rx(math.pi)
t_ea, p_a = [0.0, 0.0, 0.15], [0.03, 0.0, 0.05]
a_in_e = add(t_ea, p_a)  # x_ea has identity rotation
poses = []
for i in range(500):
    s = i / 499
    p = add(p_last, scale(along, 0.08 * (1 - s)))
    t = sub(p, mv(r_we, a_in_e))
    poses.append(pose16(r_we, add(t, noise(rng, 20e-6))))
write("plane_table.json", {
    "kind": "plane",
    "comment": "Sec. 4.5: vertex of A slid 8 cm along B's face; Eq. 64 with the table normal; x_wb from Eq. 66 updated towards Eq. 67",
    "poses": poses, "x_ea": pose16([[1, 0, 0], [0, 1, 0], [0, 0, 1]], t_ea), "contact_point_a": p_a,
    "constraint_normals": [[0, 0, 1]],
    "x_wb": pose16(x66_r, x66_t), "face_b": {"normal": [1, 0, 0], "point": [0.1004, 0, 0]},
    "truth": {"angle_about_z": theta, "x_wb": [0.9963, 0.0, -0.0863, 0.3987, -0.0863, 0.0, -0.9963, 0.0091, 0.0, 1.0, 0.0, -0.01, 0, 0, 0, 1]},
})

# 2. Unconstrained plane: a zigzag slide (8 cm x 3 cm) on a tilted face.
n = unit([0.3, 0.1, 0.95]); d = 0.3
t1 = unit(cross(n, [1, 0, 0])); t2 = cross(n, t1)
pts = []
for i in range(2000):
    s = i / 1999
    p = add(add(scale(n, d), scale(t1, 0.08 * s - 0.04)), scale(t2, 0.015 * math.sin(20 * s)))
    pts.append(rnd(add(p, noise(rng, 20e-6))))
write("plane_zigzag.json", {"kind": "plane", "comment": "point-to-plane, Eqs. 35-37",
                            "points": pts, "truth": {"plane": scale(n, -1 / d)}})

# 3. Degenerate: the same face, a straight slide, no constraint.
pts = [rnd(add(scale(n, d), scale(t1, 0.08 * i / 199 - 0.04))) for i in range(200)]
write("plane_collinear.json", {"kind": "plane", "comment": "collinear points: must fail", "points": pts})

# 4. Line-to-plane: a straight edge of A along world z on a vertical face, straight slide.
n = unit([math.cos(0.2), math.sin(0.2), 0]); d = 0.4
t1 = cross(n, [0, 0, 1])
pts = [rnd(add(add(scale(n, d), scale(t1, 0.08 * i / 1799 - 0.04)), noise(rng, 20e-6))) for i in range(1800)]
write("line_plane.json", {"kind": "line-plane", "comment": "Eq. 42", "points": pts, "line": [0, 0, 1],
                          "truth": {"plane": scale(n, -1 / d)}})

# 5. Plane-to-plane: A's bottom face (z_a = 0, normal -z_a) flat on a table z = -0.1 + tilt.
tab = unit([0.02, -0.01, 1.0]); d = -0.1
# Rotation taking z to tab.
ax = cross([0, 0, 1], tab); ang = math.asin(norm(ax)); ax = unit(ax)
def rot(axis, a):
    x, y, z = axis; c, s = math.cos(a), math.sin(a); C = 1 - c
    return [[c + x*x*C, x*y*C - z*s, x*z*C + y*s], [y*x*C + z*s, c + y*y*C, y*z*C - x*s], [z*x*C - y*s, z*y*C + x*s, c + z*z*C]]
r_tab = rot(ax, ang)
t_ea2 = [0.0, 0.0, 0.1]
poses = []
for i in range(400):
    s = i / 399
    r_wa = mm(r_tab, mm(rot(unit([rng.gauss(0, 1), rng.gauss(0, 1), 0]), abs(rng.gauss(0, 1e-5))), rz(0.3 * s)))
    t_wa = add(add(scale(tab, d), mv(r_tab, [0.4 + 0.08 * s, 0.1, 0.0])), scale(tab, rng.gauss(0, 20e-6)))
    # x_we = x_wa * x_ea^-1 (x_ea pure translation t_ea2): R_we = R_wa, t_we = t_wa - R_wa t_ea2.
    poses.append(pose16(r_wa, sub(t_wa, mv(r_wa, t_ea2))))
write("plane_plane.json", {"kind": "plane-plane", "comment": "Sec. 4.2.3: averaging over poses",
                           "poses": poses, "x_ea": pose16([[1, 0, 0], [0, 1, 0], [0, 0, 1]], t_ea2),
                           "face_a": {"normal": [0, 0, -1], "point": [0, 0, 0]},
                           "truth": {"plane": scale(tab, -1 / d)}})

# 6. Surface: a vertex on B's ellipsoid (semi-axes 0.1, 0.15, 0.2), B turned 0.3 rad about z.
radii = [0.1, 0.15, 0.2]
rb = rz(0.3); tb = [0.5, 0.1, 0.05]
pts = []
for i in range(2000):
    s = i / 1999
    lon = 0.6 + 0.55 * s; lat = 0.3 + 0.1 * math.sin(9 * s)
    pb = [radii[0] * math.cos(lat) * math.cos(lon), radii[1] * math.cos(lat) * math.sin(lon), radii[2] * math.sin(lat)]
    pts.append(rnd(add(add(mv(rb, pb), tb), noise(rng, 20e-6))))
write("surface.json", {"kind": "surface", "comment": "Eqs. 43-52, rotation about B's z",
                       "points": pts, "surface": {"type": "ellipsoid", "radii": radii}, "axis_b": [0, 0, 1],
                       "x_wb": pose16(rz(0.26), [0.504, 0.097, 0.052]),
                       "truth": {"x_wb": pose16(rb, tb)}})

# 7. Circle edge on a plane: the rim (radius 3 cm) of a cylinder tilted 15 deg, turning
#    while the contact moves 8 cm with a sideways wave. A's frame: rim centre at the origin,
#    normal z_a; x_ea = translation 0.12 along z_e.
m = unit([0.03, -0.02, 1.0]); d = -0.2; R = 0.03
t1 = unit(cross(m, [1, 0, 0])); t2 = cross(m, t1)
poses = []
for i in range(500):
    s = i / 499
    spin = 1.2 * s; tilt = 0.26
    nrm = add(scale(m, math.cos(tilt)), scale(add(scale(t1, math.cos(spin)), scale(t2, math.sin(spin))), math.sin(tilt)))
    contact = add(add(scale(m, d), scale(t1, 0.08 * s - 0.04)), scale(t2, 0.015 * math.sin(8 * s)))
    u = unit(scale(sub(m, scale(nrm, dot(nrm, m))), -1))
    q = add(sub(contact, scale(u, R)), noise(rng, 20e-6))
    # R_wa: any rotation with z axis = nrm.
    xa = unit(cross([0, 1, 0], nrm)); ya = cross(nrm, xa)
    r_wa = [[xa[0], ya[0], nrm[0]], [xa[1], ya[1], nrm[1]], [xa[2], ya[2], nrm[2]]]
    poses.append(pose16(r_wa, sub(q, mv(r_wa, [0, 0, 0.12]))))
write("circle_plane.json", {"kind": "circle-plane", "comment": "Eqs. 58-63 (signed distance)",
                            "poses": poses, "x_ea": pose16([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0.12]),
                            "circle": {"centre": [0, 0, 0], "normal": [0, 0, 1], "radius": R},
                            "cost": "signed-distance", "initial_plane": scale(unit([0.04, 0.0, 1.0]), 1 / 0.205),
                            "truth": {"plane": scale(m, -1 / d)}})
