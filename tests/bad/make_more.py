#!/usr/bin/env python3
"""Writes the generated part of the bad-input corpus (tests/bad/gen/ and MANIFEST.gen).

Each case is one malformed input, made from a good file of the repository with one thing
wrong: meshes (OBJ, binary and ASCII STL), fit and path JSON, arm models (TOML and URDF),
plant profiles, task files (structure, beyond the numbers and lists that
crates/touchfit-cli/tests/bad_inputs.rs varies itself) and command-line arguments.
Rerun after changing it: python3 tests/bad/make_more.py (from the repository root).
"""
import json
import os
import re
import shutil
import struct

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
GEN = os.path.join(ROOT, "tests", "bad", "gen")
cases = []  # (name, word, args)
shutil.rmtree(GEN, ignore_errors=True)
os.makedirs(GEN)


def write(name, content):
    path = os.path.join(GEN, name)
    mode = "wb" if isinstance(content, bytes) else "w"
    with open(path, mode) as f:
        f.write(content)
    return "{bad}/gen/" + name


def case(name, word, args):
    assert all(c[0] != name for c in cases), name
    cases.append((name, word, args))


# ---------------------------------------------------------------- OBJ (a cube, one thing wrong)
CUBE_V = [(x, y, z) for z in (-0.05, 0.05) for y in (-0.05, 0.05) for x in (-0.05, 0.05)]
CUBE_F = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]


def obj(vs=CUBE_V, fs=CUBE_F, extra=""):
    t = "".join(f"v {x} {y} {z}\n" for x, y, z in vs)
    t += "".join("f " + " ".join(str(i) for i in f) + "\n" for f in fs)
    return t + extra


def cube_tri():
    out = []
    for f in CUBE_F:
        out.append((f[0], f[1], f[2]))
        out.append((f[0], f[2], f[3]))
    return out


def mtd_obj(name, word, text, second=False):
    p = write(name + ".obj", text)
    good = "{tasks}/meshes/cube.obj"
    case("obj_" + name, word, f"mtd {good} {p}" if second else f"mtd {p} {good}")


lines = obj().splitlines()
mtd_obj("vertex_two_coords", "v", "\n".join(["v 0.05 0.05"] + lines[1:]) + "\n")
mtd_obj("vertex_text", "v", "\n".join(["v a b c"] + lines[1:]) + "\n")
mtd_obj("vertex_inf", "not finite", "\n".join(["v inf 0 0"] + lines[1:]) + "\n")
mtd_obj("vertex_neg_inf", "not finite", "\n".join(["v -inf 0 0"] + lines[1:]) + "\n")
mtd_obj("vertex_exponent_overflow", "not finite", "\n".join(["v 1e400 0 0"] + lines[1:]) + "\n")
mtd_obj("vertex_1e300", "representable", "\n".join(["v 1e300 0 0"] + lines[1:]) + "\n")
mtd_obj("vertex_comma_decimal", "v", "\n".join(["v -0,05 -0,05 -0,05"] + lines[1:]) + "\n")
mtd_obj("face_two_indices", "f", obj(fs=CUBE_F[:5] + [(2, 4)]))
mtd_obj("face_index_zero", "vertex", obj(fs=[(0, 3, 4, 2)] + CUBE_F[1:]))
mtd_obj("face_index_negative_out_of_range", "vertex", obj(fs=[(-100, 3, 4, 2)] + CUBE_F[1:]))
mtd_obj("face_index_past_end", "vertex", obj(fs=[(1, 3, 4, 9)] + CUBE_F[1:]))
mtd_obj("face_repeated_index", "f", obj(fs=[(1, 3, 3, 2)] + CUBE_F[1:]))
mtd_obj("face_text_index", "f", obj(fs=[("a", "b", "c")] + CUBE_F[1:]))
mtd_obj("face_slash_garbage", "f", obj(fs=[("1/x", 3, 4, 2)] + CUBE_F[1:]))
mtd_obj("duplicate_face", "closed surface", obj(fs=CUBE_F + [CUBE_F[0]]))
mtd_obj("face_missing_two", "closed surface", obj(fs=CUBE_F[:4]))
mtd_obj("one_face", "coplanar", obj(fs=CUBE_F[:1], vs=CUBE_V[:4]))
mtd_obj("two_cubes", "not convex", obj(vs=CUBE_V + [(x + 1, y, z) for x, y, z in CUBE_V],
                                   fs=CUBE_F + [tuple(i + 8 for i in f) for f in CUBE_F]))
mtd_obj("only_comments", "no vertices", "# nothing\n# at all\n")
mtd_obj("whitespace_only", "no vertices", "   \n\t\n\n")
mtd_obj("vertices_no_faces_many", "no faces",
        "".join(f"v {i * 1e-4} {(i * 7 % 13) * 1e-3} {(i * 3 % 11) * 1e-3}\n" for i in range(5000)))
mtd_obj("tetra_open", "closed surface",
        obj(vs=[(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)], fs=[(1, 3, 2), (1, 2, 4), (1, 4, 3)]))
mtd_obj("degenerate_face", "", obj(vs=[(0, 0, 0), (0.1, 0, 0), (0.2, 0, 0), (0, 0, 0.1)],
                                   fs=[(1, 3, 2), (1, 2, 4), (2, 3, 4), (1, 4, 3)]))
mtd_obj("concave_l", "not convex", obj(
    vs=[(0, 0, 0), (2, 0, 0), (2, 1, 0), (1, 1, 0), (1, 2, 0), (0, 2, 0),
        (0, 0, 1), (2, 0, 1), (2, 1, 1), (1, 1, 1), (1, 2, 1), (0, 2, 1)],
    fs=[(6, 5, 4, 3, 2, 1), (7, 8, 9, 10, 11, 12), (1, 2, 8, 7), (2, 3, 9, 8), (3, 4, 10, 9),
        (4, 5, 11, 10), (5, 6, 12, 11), (6, 1, 7, 12)]))
mtd_obj("tiny", "collinear", obj(vs=[(x * 1e-300, y * 1e-300, z * 1e-300) for x, y, z in CUBE_V]))
mtd_obj("face_nine_hundred_index", "vertex", obj(fs=[(1, 3, 4, 900)] + CUBE_F[1:]))
mtd_obj("vertex_nan_second", "not finite", obj(), second=False) if False else None
mtd_obj("open_second", "closed surface", obj(fs=CUBE_F[:5]), second=True)
mtd_obj("nan_second", "not finite", "\n".join(lines[:3] + ["v nan 0.05 -0.05"] + lines[4:]) + "\n", second=True)
mtd_obj("no_faces_second", "no faces", "\n".join(lines[:8]) + "\n", second=True)
mtd_obj("binary_garbage", "UTF-8", None or "") if False else None
write("obj_binary_garbage.obj", bytes(range(128, 256)) * 8)
case("obj_binary_garbage", "UTF-8", "mtd {bad}/gen/obj_binary_garbage.obj {tasks}/meshes/cube.obj")
write("obj_nul_bytes.obj", b"v 0 0 0\x00\x00\x00\n" * 4)
case("obj_nul_bytes", "v", "mtd {bad}/gen/obj_nul_bytes.obj {tasks}/meshes/cube.obj")

# ------------------------------------------------------------ binary STL (the cube, one thing wrong)
def tri_vertices():
    return [(CUBE_V[a - 1], CUBE_V[b - 1], CUBE_V[c - 1]) for a, b, c in cube_tri()]


def stl_bin(tris, count=None, header=b"touchfit bad-input corpus", tail=b""):
    h = header.ljust(80, b" ")[:80]
    body = b"".join(struct.pack("<12fH", 0, 0, 0, *a, *b, *c, 0) for a, b, c in tris)
    return h + struct.pack("<I", len(tris) if count is None else count) + body + tail


def mtd_stl(name, word, data, second=False):
    p = write(name + ".stl", data)
    good = "{tasks}/meshes/cube.obj"
    case("stl_" + name, word, f"mtd {good} {p}" if second else f"mtd {p} {good}")


T = tri_vertices()
nan = float("nan")
mtd_stl("bin_nan_vertex", "not finite", stl_bin([((nan, 0, 0), T[0][1], T[0][2])] + T[1:]))
mtd_stl("bin_inf_vertex", "not finite", stl_bin([((float("inf"), 0, 0), T[0][1], T[0][2])] + T[1:]))
mtd_stl("bin_count_zero_with_data", "announces 0", stl_bin(T, count=0))
mtd_stl("bin_count_zero_no_data", "no faces", stl_bin([], count=0))
mtd_stl("bin_83_bytes", "header", stl_bin(T)[:83])
mtd_stl("bin_80_bytes", "header", stl_bin(T)[:80])
mtd_stl("bin_cut_mid_triangle", "announces 12", stl_bin(T)[:84 + 50 * 11 + 25])
mtd_stl("bin_count_max", "announces 4294967295", stl_bin(T, count=0xFFFFFFFF))
mtd_stl("bin_count_13", "announces 13", stl_bin(T, count=13))
mtd_stl("bin_open", "closed surface", stl_bin(T[:11]))
mtd_stl("bin_open_ten", "closed surface", stl_bin(T[:10]))
mtd_stl("bin_duplicate_triangle", "closed surface", stl_bin(T + [T[0]]))
mtd_stl("bin_one_triangle", "at least 4 points", stl_bin(T[:1]))
mtd_stl("bin_two_cubes", "not convex", stl_bin(T + [tuple((x + 1, y, z) for x, y, z in t) for t in T]))
mtd_stl("bin_trailing_one_byte", "announces 12", stl_bin(T, tail=b"\x00"))
mtd_stl("bin_nan_second", "not finite", stl_bin([((nan, 0, 0), T[0][1], T[0][2])] + T[1:]), second=True)
mtd_stl("bin_open_second", "closed surface", stl_bin(T[:11]), second=True)


def stl_ascii(tris, name="cube"):
    t = f"solid {name}\n"
    for a, b, c in tris:
        t += "  facet normal 0 0 0\n    outer loop\n"
        for v in (a, b, c):
            t += f"      vertex {v[0]} {v[1]} {v[2]}\n"
        t += "    endloop\n  endfacet\n"
    return t + f"endsolid {name}\n"


A = stl_ascii(T)
mtd_stl("ascii_no_endloop", "endloop", A.replace("    endloop\n", "", 1))
mtd_stl("ascii_no_endfacet", "endfacet", A.replace("  endfacet\n", "", 1))
mtd_stl("ascii_no_outer_loop", "unexpected `vertex`", A.replace("    outer loop\n", "", 1))
mtd_stl("ascii_two_vertices", "3 vertices", re.sub(r"      vertex [^\n]*\n", "", A, count=1))
mtd_stl("ascii_vertex_two_numbers", "vertex", A.replace("vertex -0.05 -0.05 -0.05", "vertex -0.05 -0.05", 1))
mtd_stl("ascii_vertex_four_numbers", "vertex", A.replace("vertex -0.05 -0.05 -0.05", "vertex -0.05 -0.05 -0.05 1", 1))
mtd_stl("ascii_vertex_nan", "not finite", A.replace("vertex -0.05 -0.05 -0.05", "vertex nan -0.05 -0.05", 1))
mtd_stl("ascii_vertex_inf", "not finite", A.replace("vertex -0.05 -0.05 -0.05", "vertex inf -0.05 -0.05", 1))
mtd_stl("ascii_empty_solid", "no faces", "solid empty\nendsolid empty\n")
mtd_stl("ascii_text_after_endsolid", "endsolid", A + "facet normal 0 0 1\n")
mtd_stl("ascii_vertex_misspelt", "vertex", A.replace("      vertex", "      vertx", 1))
mtd_stl("ascii_facet_misspelt", "facet", A.replace("  facet normal", "  facett normal", 1))
mtd_stl("ascii_open", "closed surface", stl_ascii(T[:11]))
mtd_stl("ascii_cut_after_solid", "truncated", "solid cube\n")
mtd_stl("ascii_cut_mid_vertex", "3 coordinates", A[: A.index("vertex 0.05") + 10])
mtd_stl("ascii_normal_text", "number", A.replace("facet normal 0 0 0", "facet normal a b c", 1))
mtd_stl("ascii_open_second", "closed surface", stl_ascii(T[:11]), second=True)

# --------------------------------------------------------------------------- fit JSON
def fit(name, word, doc):
    p = write("fit_" + name + ".json", doc if isinstance(doc, str) else json.dumps(doc))
    case("fit_" + name, word, f"fit {p}")


I4 = [1, 0, 0, 0.5, 0, 1, 0, 0.1, 0, 0, 1, 0.05, 0, 0, 0, 1]
PTS = [[0.6, 0.1, 0.05], [0.61, 0.1, 0.05], [0.6, 0.11, 0.05], [0.6, 0.1, 0.06], [0.62, 0.12, 0.05],
       [0.63, 0.1, 0.07]]
sphere = {"kind": "surface", "points": PTS, "surface": {"type": "sphere", "radius": 0.1},
          "axis_b": [0, 0, 1], "x_wb": I4}
fit("kind_missing", "kind", {k: v for k, v in sphere.items() if k != "kind"})
fit("kind_unknown", "unknown kind", {**sphere, "kind": "torus"})
fit("kind_number", "kind", {**sphere, "kind": 3})
fit("sphere_radius_negative", "radius", {**sphere, "surface": {"type": "sphere", "radius": -0.1}})
fit("sphere_radius_zero", "radius", {**sphere, "surface": {"type": "sphere", "radius": 0.0}})
fit("cylinder_radius_huge", "radius", {**sphere, "surface": {"type": "cylinder", "radius": 1e308}})
fit("surface_type_unknown", "cone", {**sphere, "surface": {"type": "cone", "radius": 0.1}})
fit("surface_unknown_key", "radiuss", {**sphere, "surface": {"type": "sphere", "radiuss": 0.1}})
fit("ellipsoid_two_radii", "radii", {**sphere, "surface": {"type": "ellipsoid", "radii": [0.1, 0.2]}})
fit("surface_missing", "surface", {k: v for k, v in sphere.items() if k != "surface"})
fit("axis_missing", "axis_b", {k: v for k, v in sphere.items() if k != "axis_b"})
fit("axis_zero", "axis", {**sphere, "axis_b": [0, 0, 0]})
fit("x_wb_15", "x_wb", {**sphere, "x_wb": I4[:15]})
fit("x_wb_17", "x_wb", {**sphere, "x_wb": I4 + [0]})
fit("x_wb_scaled", "x_wb", {**sphere, "x_wb": [2 * v if i in (0, 5, 10) else v for i, v in enumerate(I4)]})
fit("x_wb_string", "x_wb", {**sphere, "x_wb": ["1"] + I4[1:]})
fit("x_wb_huge", "x_wb", {**sphere, "x_wb": I4[:3] + [1e308] + I4[4:]})
fit("points_empty", "points", {**sphere, "points": []})
fit("points_two_coords", "points", {**sphere, "points": [[0.6, 0.1]] + PTS[1:]})
fit("point_huge", "point", {**sphere, "points": [[1e308, 0.1, 0.05]] + PTS[1:]})
fit("point_string", "expected f64", {**sphere, "points": [["a", 0.1, 0.05]] + PTS[1:]})
fit("points_not_a_list", "points", {**sphere, "points": 5})
fit("top_level_array", "JSON", json.dumps([sphere]))
fit("trailing_garbage", "trailing", json.dumps(sphere) + " x")
fit("truncated", "EOF", json.dumps(sphere)[:-20])
fit("empty", "EOF", "")
fit("nan_literal", "JSON", json.dumps(sphere).replace("0.61", "NaN"))
fit("number_overflow", "number", json.dumps(sphere).replace("0.61", "1e400"))
fit("duplicate_key", "duplicate", '{"kind":"surface","kind":"surface"}')
fit("comment_number", "comment", {**sphere, "comment": 5})
fit("plane_no_points", "points", {"kind": "plane", "x_ea": I4})
fit("plane_poses_no_x_ea", "x_ea", {"kind": "plane", "poses": [I4, I4, I4, I4], "contact_point_a": [0, 0, 0]})
fit("plane_pose_15", "pose", {"kind": "plane", "poses": [I4[:15]] * 4, "x_ea": I4, "contact_point_a": [0, 0, 0]})
fit("plane_pose_not_rigid", "pose", {"kind": "plane", "poses": [[2] + I4[1:]] * 4, "x_ea": I4, "contact_point_a": [0, 0, 0]})
fit("line_plane_no_line", "line", {"kind": "line-plane", "points": PTS})
fit("line_plane_line_zero", "line", {"kind": "line-plane", "points": PTS, "line": [0, 0, 0]})
fit("plane_plane_no_face", "face_a", {"kind": "plane-plane", "poses": [I4] * 4, "x_ea": I4})
fit("plane_plane_face_normal_zero", "normal", {"kind": "plane-plane", "poses": [I4] * 4, "x_ea": I4,
                                              "face_a": {"normal": [0, 0, 0], "point": [0, 0, 0]}})
fit("plane_plane_face_unknown_key", "pont", {"kind": "plane-plane", "poses": [I4] * 4, "x_ea": I4,
                                             "face_a": {"normal": [0, 0, 1], "pont": [0, 0, 0]}})
fit("circle_no_circle", "circle", {"kind": "circle-plane", "poses": [I4] * 4, "x_ea": I4,
                                   "initial_plane": [0, 0, 1]})
fit("circle_radius_negative", "radius", {"kind": "circle-plane", "poses": [I4] * 4, "x_ea": I4,
                                         "circle": {"centre": [0, 0, 0], "normal": [0, 0, 1], "radius": -0.03},
                                         "initial_plane": [0, 0, 1]})
fit("circle_normal_zero", "normal", {"kind": "circle-plane", "poses": [I4] * 4, "x_ea": I4,
                                     "circle": {"centre": [0, 0, 0], "normal": [0, 0, 0], "radius": 0.03},
                                     "initial_plane": [0, 0, 1]})
fit("circle_cost_unknown", "cost", {"kind": "circle-plane", "poses": [I4] * 4, "x_ea": I4,
                                    "circle": {"centre": [0, 0, 0], "normal": [0, 0, 1], "radius": 0.03},
                                    "initial_plane": [0, 0, 1], "cost": "euclidean"})
fit("circle_no_initial", "initial_plane", {"kind": "circle-plane", "poses": [I4] * 4, "x_ea": I4,
                                           "circle": {"centre": [0, 0, 0], "normal": [0, 0, 1], "radius": 0.03}})
mesh_base = {"kind": "mesh", "mesh_a": "../../../tasks/fits/a.obj", "mesh_b": "../../../tasks/fits/b.obj",
             "poses": [I4] * 3, "x_ea": I4, "x_wb": I4, "free": ["b.tx"], "method": "nelder-mead",
             "mtd": "fast"}
fit("mesh_file_missing", "nonexistent.obj", {**mesh_base, "mesh_a": "nonexistent.obj"})
fit("mesh_free_unknown", "b.tw", {**mesh_base, "free": ["b.tw"]})
fit("mesh_method_unknown", "method", {**mesh_base, "method": "gradient"})
fit("mesh_mtd_unknown", "mtd", {**mesh_base, "mtd": "slow"})
fit("mesh_bounds_short", "bounds", {**mesh_base, "bounds": {"lower": [], "upper": [0.1]}})
fit("mesh_free_empty", "free", {**mesh_base, "free": []})
fit("mesh_is_obj_open", "closed surface", {**mesh_base, "mesh_a": "open_second.obj"})

# --------------------------------------------------------------------- path JSON (convert)
def conv(name, word, doc):
    p = write("path_" + name + ".json", doc if isinstance(doc, str) else json.dumps(doc))
    case("path_" + name, word, f"convert {p}")


with open(os.path.join(ROOT, "tasks", "paths", "slide_8cm.json")) as f:
    path = json.load(f)
K = path["knots"]
conv("knots_empty", "knots", {**path, "knots": []})
conv("knots_missing", "knots", {k: v for k, v in path.items() if k != "knots"})
conv("knot_17", "16", {**path, "knots": [K[0] + [0]] + K[1:]})
conv("knot_string", "not a number", {**path, "knots": [["x"] + K[0][1:]] + K[1:]})
conv("knot_not_rigid", "knot", {**path, "knots": [[2 * K[0][0]] + K[0][1:]] + K[1:]})
conv("knot_nan_big", "knot", {**path, "knots": [K[0][:3] + [1e308] + K[0][4:]] + K[1:]})
conv("knot_last_row", "knot", {**path, "knots": [K[0][:12] + [0, 0, 1, 1]] + K[1:]})
conv("speed_zero", "max_linear_speed", {**path, "max_linear_speed": 0})
conv("speed_negative", "max_linear_speed", {**path, "max_linear_speed": -0.02})
conv("speed_huge", "max_linear_speed", {**path, "max_linear_speed": 1e308})
conv("speed_tiny", "max_linear_speed", {**path, "max_linear_speed": 1e-300})
conv("speed_string", "max_linear_speed", {**path, "max_linear_speed": "fast"})
conv("angular_speed_missing", "max_angular_speed", {k: v for k, v in path.items() if k != "max_angular_speed"})
conv("joint_speed_negative", "max_joint_speed", {**path, "max_joint_speed": -1})
conv("angular_speed_zero", "max_angular_speed", {**path, "max_angular_speed": 0})
conv("not_json", "JSON", "knots: []\n")
conv("truncated", "EOF", json.dumps(path)[:500])
conv("top_level_list", "JSON", json.dumps([path]))
conv("knots_not_list", "knots", {**path, "knots": {"a": 1}})
conv("unknown_key_nested", "speed", {**path, "speed": {"max": 1}})
conv("knots_far_apart", "knot", {**path, "knots": [K[0], K[0][:3] + [100.0] + K[0][4:]]})

# ----------------------------------------------------------------------- arm models (TOML)
with open(os.path.join(ROOT, "crates", "touchfit", "data", "wam7.toml")) if os.path.exists(
        os.path.join(ROOT, "crates", "touchfit", "data", "wam7.toml")) else open(
        os.path.join(ROOT, "tests", "bad", "model_unknown_key.toml")) as f:
    MODEL = f.read()
if "kpp_typo" in MODEL:
    pass


def model(name, word, text):
    p = write("model_" + name + ".toml", text)
    case("model_" + name, word, f"model check {p}")


def sub(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


model("dh_six_rows", "dh", sub(MODEL, "  [ 0.0,     0.0,                 0.06 ],\n", ""))
model("dh_row_two", "dh", sub(MODEL, "[ 0.0,     0.0,                 0.06 ]", "[ 0.0, 0.06 ]"))
model("dh_nan", "dh", sub(MODEL, "0.55 ]", "nan ]"))
model("dh_huge", "dh", sub(MODEL, "0.55 ]", "1e308 ]"))
model("joint_max_below_min", "joint", sub(MODEL, "joint_max = [ 2.6,", "joint_max = [ -2.7,"))
model("joint_min_nan", "joint_min", sub(MODEL, "joint_min = [-2.6,", "joint_min = [nan,"))
model("home_six", "home", sub(MODEL, "home = [0.0, -1.9, 0.0, 3.14, 0.0, 0.0, 0.0]", "home = [0.0, -1.9, 0.0, 3.14, 0.0, 0.0]"))
model("torque_limit_negative", "torque_limits", sub(MODEL, "torque_limits = [10.0,", "torque_limits = [-10.0,"))
model("torque_limits_six", "torque_limits", sub(MODEL, "torque_limits = [10.0, 15.0, 5.0, 5.0, 1.0, 2.0, 1.0]", "torque_limits = [10.0, 15.0, 5.0, 5.0, 1.0, 2.0]"))
model("control_rate_zero", "control_rate_hz", sub(MODEL, "control_rate_hz = 500.0", "control_rate_hz = 0.0"))
model("control_rate_huge", "control_rate_hz", sub(MODEL, "control_rate_hz = 500.0", "control_rate_hz = 1e308"))
model("control_rate_string", "control_rate_hz", sub(MODEL, "control_rate_hz = 500.0", 'control_rate_hz = "fast"'))
model("kp_negative", "kp", re.sub(r"^kp = \[", "kp = [-", MODEL, count=1, flags=re.M))
model("kd_eight", "kd", sub(MODEL, "kd = [10.0,", "kd = [10.0, 1.0,"))
model("ki_inf", "ki", sub(MODEL, "ki = [2.5,", "ki = [inf,"))
model("kinematics_missing", "kinematics", re.sub(r"\[kinematics\].*?(?=\n\[)", "", MODEL, flags=re.S))
model("name_number", "name", sub(MODEL, 'name = "Barrett WAM 7-DOF (wam7w)"', "name = 7"))
model("not_toml", "TOML", "this is = = not toml\n")
model("empty", "missing", "")
model("unknown_section", "bogus", MODEL + "\n[bogus]\nx = 1\n")
for m in re.finditer(r"^mass = ", MODEL, flags=re.M):
    break
if re.search(r"^mass = \d", MODEL, flags=re.M):
    model("mass_negative", "mass", re.sub(r"^mass = ", "mass = -", MODEL, count=1, flags=re.M))
    model("mass_nan", "mass", re.sub(r"^mass = [^\n#]*", "mass = nan", MODEL, count=1, flags=re.M))
    model("mass_huge", "mass", re.sub(r"^mass = [^\n#]*", "mass = 1e308", MODEL, count=1, flags=re.M))

# ------------------------------------------------------------------------- URDF models
URDF_PATH = os.path.join(GEN, "..", "wam7.urdf.base")
if os.path.exists(URDF_PATH):
    with open(URDF_PATH) as f:
        URDF = f.read()

    def urdf(name, word, text):
        p = write("urdf_" + name + ".urdf", text)
        case("urdf_" + name, word, f"model check {p}")

    urdf("not_xml", "XML", "<robot name='x'><link name='a'></robot>")
    urdf("empty", "", "")
    urdf("no_robot", "robot", "<?xml version='1.0'?>\n<notarobot/>\n")
    urdf("no_joints", "joint", re.sub(r"<joint .*?</joint>", "", URDF, flags=re.S))
    urdf("one_joint_missing", "joint", re.sub(r"<joint .*?</joint>", "", URDF, count=1, flags=re.S))
    urdf("origin_nan", "origin", sub(URDF, 'xyz="', 'xyz="nan '))
    urdf("origin_two_numbers", "element count", re.sub(r'xyz="([^ "]+) ([^ "]+) ([^ "]+)"', r'xyz="\1 \2"', URDF, count=1))
    urdf("axis_zero", "axis", re.sub(r'<axis xyz="[^"]*"', '<axis xyz="0 0 0"', URDF, count=1))
    urdf("limit_reversed", "limit", re.sub(r'lower="([^"]*)" upper="([^"]*)"', r'lower="\2" upper="\1"', URDF, count=1))
    urdf("limit_nan", "limit", re.sub(r'lower="[^"]*"', 'lower="nan"', URDF, count=1))
    urdf("joint_type_unknown", "type", re.sub(r'type="revolute"', 'type="helical"', URDF, count=1))
    urdf("mass_negative", "mass", re.sub(r'<mass value="', '<mass value="-', URDF, count=1))
    urdf("parent_unknown", "link", re.sub(r'<parent link="[^"]*"', '<parent link="nowhere"', URDF, count=1))
    urdf("truncated", "", URDF[: len(URDF) // 2])
    urdf("not_utf8", "UTF-8", URDF.encode("utf-8")[:200] + b"\xff\xfe")
    urdf("origin_huge", "origin", re.sub(r'xyz="[^ "]+', 'xyz="1e308', URDF, count=1))
    urdf("mass_huge", "kg", re.sub(r'<mass value="[^"]*"', '<mass value="1e308"', URDF, count=1))
    urdf("inertia_huge", "inertia", re.sub(r'ixx="[^"]*"', 'ixx="1e300"', URDF, count=1))
    urdf("limit_huge", "limit", re.sub(r'lower="[^"]*"', 'lower="-1e300"', URDF, count=1))
    urdf("effort_huge", "effort", re.sub(r'effort="[^"]*"', 'effort="1e308"', URDF, count=1))

# -------------------------------------------------------------------------- plant profiles
with open(os.path.join(ROOT, "crates", "touchfit-sim", "data", "realistic.toml")) as f:
    PLANT = f.read()


def plant(name, word, text):
    p = write("plant_" + name + ".toml", text)
    case("plant_" + name, word, f"run --plant {p} --out {{out}}")


nums = [m for m in re.finditer(r"^(\w+) = \[([^\]]*)\]", PLANT, flags=re.M)]
for m in nums[:12]:
    key = m.group(1)
    inner = m.group(2)
    first = inner.split(",")[0]
    plant(f"{key}_nan", key, PLANT[: m.start(2)] + "nan," + ",".join(inner.split(",")[1:]) + PLANT[m.end(2):])
    plant(f"{key}_reversed", key, PLANT[: m.start(2)] + ",".join(reversed(inner.split(","))) + PLANT[m.end(2):]
          if inner.split(",")[0].strip() != inner.split(",")[-1].strip() else PLANT[: m.start(2)] + "1e308, -1e308" + PLANT[m.end(2):])
plant("unknown_key", "bogus_key", PLANT + "\nbogus_key = 1\n")
plant("empty", "missing", "")
plant("not_toml", "TOML", "[[[\n")
plant("missing_file", "nonexistent_plant.toml", "")
cases[-1] = ("plant_missing_file", "nonexistent_plant.toml", "run --plant {bad}/gen/nonexistent_plant.toml --out {out}")
os.remove(os.path.join(GEN, "plant_missing_file.toml"))

# -------------------------------------------------------------- task files: structure
with open(os.path.join(ROOT, "tasks", "cradle.toml")) as f:
    TASK = f.read()


def task(name, word, text, cmd="run"):
    p = write("task_" + name + ".toml", text)
    case(f"task_{name}" + ("" if cmd == "run" else f"_{cmd}"), word, (f"demo --task {p} --out {{out}}" if cmd == "demo" else f"{cmd} {p} --out {{out}}") if cmd != "sweep" else f"sweep {p} --trials 1 --out {{out}}")


task("empty", "missing", "")
task("not_toml", "TOML", "name = \n")
task("name_missing", "name", re.sub(r'^name = "cradle"\n', "", TASK, flags=re.M))
task("arm_missing", "arm", re.sub(r"\[arm\].*?(?=\n\[)", "", TASK, flags=re.S))
task("model_unknown", "wam9", sub(TASK, 'model = "wam7"', 'model = "wam9"'))
task("model_file_missing", "no_such_model.toml", sub(TASK, 'model = "wam7"', 'model = "no_such_model.toml"'))
task("model_file_directory", "regular file", sub(TASK, 'model = "wam7"', 'model = "."'))
task("start_joints_outside_limits", "start_joints", sub(TASK, "start_joints = [1.978,", "start_joints = [9.978,"))
task("start_joints_string", "start_joints", sub(TASK, "start_joints = [1.978,", 'start_joints = ["1.978",'))
task("torque_limit_zero", "torque_limits", sub(TASK, "torque_limits = [10.0,", "torque_limits = [0.0,"))
task("torque_limit_negative", "torque_limits", sub(TASK, "torque_limits = [10.0,", "torque_limits = [-10.0,"))
task("motion_missing", "motion", re.sub(r"\[motion\].*?(?=\n\[)", "", TASK, flags=re.S))
task("table_missing", "table", re.sub(r"\[table\].*?(?=\n\[)", "", TASK, flags=re.S))
task("held_shape_unknown_kind", "kind", sub(TASK, 'shape = { kind = "cylinder"', 'shape = { kind = "cone"'))
task("held_radius_zero", "radius", sub(TASK, 'radius = 0.041275, length', 'radius = 0.0, length'))
task("held_length_negative", "length", sub(TASK, 'length = 0.30 }', 'length = -0.30 }'))
task("held_mass_zero", "held.mass", sub(TASK, "mass = 0.4", "mass = 0.0"))
task("held_mass_negative", "held.mass", sub(TASK, "mass = 0.4", "mass = -0.4"))
task("held_mass_string", "mass", sub(TASK, "mass = 0.4", 'mass = "0.4"'))
task("x_ea_both_forms", "x_ea", sub(TASK, "x_ea = { translation", "x_ea = { matrix = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0], translation"))
task("x_ea_missing", "x_ea", re.sub(r"^x_ea = .*\n", "", TASK, flags=re.M))
task("matrix_not_rigid", "x_wb_nominal", sub(TASK, "x_wb_nominal = { matrix = [1.0,", "x_wb_nominal = { matrix = [2.0,"))
task("matrix_bottom_row", "x_wb_nominal", sub(TASK, "0.0, 1.0, 0.0, -0.01,  0.0, 0.0, 0.0, 1.0] }\n\n[static.features]", "0.0, 1.0, 0.0, -0.01,  0.0, 0.0, 1.0, 1.0] }\n\n[static.features]"))
task("feature_kind_unknown", "kind", sub(TASK, 'side_face = { kind = "plane"', 'side_face = { kind = "torus"'))
task("circle_normal_zero", "normal", sub(TASK, 'normal = [0.0, 0.0, -1.0], radius = 0.041275 }', 'normal = [0.0, 0.0, 0.0], radius = 0.041275 }'))
task("cradle_slot_wider_than_block", "slot_radius", sub(TASK, "slot_radius = 0.042275", "slot_radius = 0.2"))
task("cradle_width_zero", "width", sub(TASK, "width = 0.13", "width = 0.0"))
task("cradle_slabs_huge", "slabs", sub(TASK, "slabs = 18", "slabs = 100000000"))
task("cradle_slabs_negative", "slabs", sub(TASK, "slabs = 18", "slabs = -18"))
task("cradle_slabs_float", "slabs", sub(TASK, "slabs = 18", "slabs = 18.5"))
task("friction_string", "friction", sub(TASK, "friction = 0.3", 'friction = "0.3"'))
task("friction_huge", "friction", sub(TASK, "friction = 0.3", "friction = 1e308"))
task("encoder_noise_negative", "encoder_noise_rad", sub(TASK, "encoder_noise_rad = 1e-5", "encoder_noise_rad = -1e-5"))
task("seed_negative", "seed", sub(TASK, "seed = 1\n", "seed = -1\n"))
task("table_clearance_negative", "arm.table_clearance", sub(TASK, "[arm]\n", "[arm]\ntable_clearance = -0.03\n"))
task("table_clearance_huge", "arm.table_clearance", sub(TASK, "[arm]\n", "[arm]\ntable_clearance = 3.0\n"))
task("link_radii_six", "link_radii", sub(TASK, "[arm]\n", "[arm]\nlink_radii = [0.0, 0.0, 0.05, 0.05, 0.045, 0.04]\n"))
task("link_radius_negative", "arm.link_radii[2]", sub(TASK, "[arm]\n", "[arm]\nlink_radii = [0.0, 0.0, -0.05, 0.05, 0.045, 0.04, 0.045]\n"))
task("plant_unknown", "truth.plant", sub(TASK, 'plant = "realistic"', 'plant = "realstic"'))
task("allow_arm_contact_string", "allow_arm_contact", sub(TASK, "[goal]\n", '[goal]\nallow_arm_contact = "yes"\n'))
task("seed_float", "seed", sub(TASK, "seed = 1\n", "seed = 1.5\n"))
def fault(name, word, body):
    task("fault_" + name, word, sub(TASK, "\n[goal]\n", "\n[[truth.faults]]\n" + body + "\n\n[goal]\n"))


fault("joint_zero", "truth.faults[0].joint", 'kind = "encoder-jump"\ntime = 1.0\njoint = 0\noffset_rad = 0.1')
fault("joint_eight", "truth.faults[0].joint", 'kind = "encoder-jump"\ntime = 1.0\njoint = 8\noffset_rad = 0.1')
fault("offset_zero", "truth.faults[0].offset_rad", 'kind = "encoder-jump"\ntime = 1.0\njoint = 2\noffset_rad = 0.0')
fault("offset_huge", "truth.faults[0].offset_rad", 'kind = "encoder-jump"\ntime = 1.0\njoint = 2\noffset_rad = 1e308')
fault("time_negative", "truth.faults[0].time", 'kind = "b-moves"\ntime = -1.0\ndisplacement = [0.01, 0.0, 0.0]')
fault("time_nan", "truth.faults[0].time", 'kind = "b-moves"\ntime = nan\ndisplacement = [0.01, 0.0, 0.0]')
fault("displacement_zero", "truth.faults[0].displacement", 'kind = "b-moves"\ntime = 1.0\ndisplacement = [0.0, 0.0, 0.0]')
fault("displacement_two", "displacement", 'kind = "b-moves"\ntime = 1.0\ndisplacement = [0.01, 0.0]')
fault("half_extent_zero", "truth.faults[0].half_extents", 'kind = "obstacle"\ncentre = [0.0, 0.1, 0.0]\nhalf_extents = [0.01, 0.0, 0.01]')
fault("centre_huge", "truth.faults[0].centre", 'kind = "obstacle"\ncentre = [1e308, 0.1, 0.0]\nhalf_extents = [0.01, 0.01, 0.01]')
fault("kind_unknown", "kind", 'kind = "earthquake"\ntime = 1.0')
fault("unknown_key", "mass", 'kind = "obstacle"\ncentre = [0.0, 0.1, 0.0]\nhalf_extents = [0.01, 0.01, 0.01]\nmass = 2.0')
task("monitor_speed_zero", "monitor.max_joint_speed", sub(TASK, "[monitor]\n", "[monitor]\nmax_joint_speed = 0.0\n"))
task("monitor_fraction_above_one", "monitor.contact_drop_fraction", sub(TASK, "[monitor]\n", "[monitor]\ncontact_drop_fraction = 2.0\n"))
task("monitor_jam_nan", "monitor.jam_m", sub(TASK, "jam_m = 0.02", "jam_m = nan"))
task("monitor_unknown_key", "jam_mm", sub(TASK, "jam_m = 0.02", "jam_mm = 20"))
task("truth_x_wb_missing", "x_wb", re.sub(r"(\[truth\]\n)x_wb = .*\n", r"\1", TASK))
step_start = TASK.index("[[steps]]")
task("steps_missing", "steps", TASK[:step_start])
STEPS = TASK[step_start:]
task("step_kind_unknown", "kind", TASK[:step_start] + re.sub(r'kind = "\w+"', 'kind = "teleport"', STEPS, count=1))
task("step_feature_unknown", "feature", TASK[:step_start] + re.sub(r'feature_b = "\w+"', 'feature_b = "no_such_face"', STEPS, count=1))
task("step_feature_a_unknown", "feature", TASK[:step_start] + re.sub(r'feature_a = "\w+"', 'feature_a = "no_such_edge"', STEPS, count=1))
task("step_name_duplicate", "name", TASK[:step_start] + STEPS + "\n" + STEPS[: STEPS.index("[[steps]]", 5)])
task("step_estimator_unknown", "estimator", TASK[:step_start] + re.sub(r'estimator = "[\w-]+"', 'estimator = "magic"', STEPS, count=1))
task("step_speed_scale_above_one", "speed_scale", TASK[:step_start] + re.sub(r"^name = (\"\w+\")", r"name = \1\nspeed_scale = 2.0", STEPS, count=1, flags=re.M))
task("step_name_empty", "name", TASK[:step_start] + re.sub(r'^name = "\w+"', 'name = ""', STEPS, count=1, flags=re.M))
task("goal_position_tolerance_zero", "position_tolerance", sub(TASK, "position_tolerance = 0.004", "position_tolerance = 0.0"))
task("scenario_duplicate", "scenario", TASK + TASK[TASK.index("[[truth.scenarios]]"): TASK.index("[[truth.scenarios]]", TASK.index("[[truth.scenarios]]") + 5)] if TASK.count("[[truth.scenarios]]") > 1 else TASK)
task("no_goal_demo", "[goal]", re.sub(r"\n\[goal\].*?(?=\n\[)", "\n", TASK, flags=re.S), cmd="demo")
task("no_goal_sweep", "[goal]", re.sub(r"\n\[goal\].*?(?=\n\[)", "\n", TASK, flags=re.S), cmd="sweep")
task("no_truth_run", "[truth]", re.sub(r"\n\[truth\].*?(?=\n\[\[steps|\n\[goal)", "\n", TASK, flags=re.S))

# The peg board (issue 17): the mesh estimator's DOFs and the fixture mount.
with open(os.path.join(ROOT, "tasks", "peg_board.toml")) as f:
    PEG = f.read()
MESH_TZ = 'estimate = { estimator = "mesh", dofs = ["b.tz"] }'
task("mesh_dofs_missing", "estimate.dofs", sub(PEG, MESH_TZ, 'estimate = { estimator = "mesh" }'))
task("mesh_dofs_empty", "empty", sub(PEG, MESH_TZ, 'estimate = { estimator = "mesh", dofs = [] }'))
task("mesh_dof_unknown", "b.tw", sub(PEG, MESH_TZ, 'estimate = { estimator = "mesh", dofs = ["b.tw"] }'))
task("mesh_dof_of_a", "a.tz", sub(PEG, MESH_TZ, 'estimate = { estimator = "mesh", dofs = ["a.tz"] }'))
task("mesh_dof_twice", "twice", sub(PEG, MESH_TZ, 'estimate = { estimator = "mesh", dofs = ["b.tz", "b.tz"] }'))
task("mesh_dofs_number", "dofs", sub(PEG, MESH_TZ, 'estimate = { estimator = "mesh", dofs = [3] }'))
task("dofs_not_mesh", "only the mesh estimator", sub(TASK, 'estimate = { estimator = "contact-translation" }', 'estimate = { estimator = "contact-translation", dofs = ["b.tx"] }'))
task("mesh_on_free_move", "touches B", sub(PEG, 'length = 0.025\n', 'length = 0.025\n' + MESH_TZ + '\n'))
task("mount_on_held", "held.mount", sub(PEG, 'name = "peg"\n', 'name = "peg"\nmount = "fixture"\n'))
task("mount_unknown", "shelf", sub(PEG, 'mount = "fixture"', 'mount = "shelf"'))
task("board_floats_on_table_mount", "floats above", sub(PEG, 'mount = "fixture"\n', ''))
task("fixture_sinks_into_table", "sinks into", sub(PEG, "height = -0.22", "height = -0.14"))

# --------------------------------------------------------------------- command-line arguments
cli = [
    ("fk_joints_six", "expected 7", "fk --joints 0,0,0,1,0,0"),
    ("fk_joints_text", "joints", "fk --joints a,b,c,d,e,f,g"),
    ("fk_joints_inf", "not finite", "fk --joints 0.5,inf,0,1,0,0,0"),
    ("fk_joints_spaces_only", "empty", "fk --joints ,,,,,,"),
    ("fk_model_missing", "no_such_model.toml", "fk --joints 0,0,0,1,0,0,0 --model {bad}/gen/no_such_model.toml"),
    ("fk_model_directory", "regular file", "fk --joints 0,0,0,1,0,0,0 --model {bad}/gen"),
    ("ik_pose_15", "pose", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0"),
    ("ik_pose_17", "pose", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1,0"),
    ("ik_pose_scaled", "pose", "ik --pose 2,0,0,0.5,0,2,0,0,0,0,2,0.3,0,0,0,1"),
    ("ik_pose_nan", "pose", "ik --pose nan,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1"),
    ("ik_pose_bottom_row", "pose", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,1,0,0,1"),
    ("ik_pose_empty_field", "empty", "ik --pose 1,,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1"),
    ("ik_step_negative", "--step", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1 --step=-0.01"),
    ("ik_step_zero", "--step", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1 --step 0"),
    ("ik_step_inf", "--step", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1 --step inf"),
    ("ik_step_huge", "--step", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1 --step 1e308"),
    ("ik_theta3_nan", "theta3", "ik --pose 1,0,0,0.5,0,1,0,0,0,0,1,0.3,0,0,0,1 --theta3 nan"),
    ("mtd_pose_five", "pose-b", "mtd {tasks}/meshes/cube.obj {tasks}/meshes/octahedron.stl --pose-b 0,0,0,0,0"),
    ("mtd_pose_nan", "pose-b", "mtd {tasks}/meshes/cube.obj {tasks}/meshes/octahedron.stl --pose-b nan,0,0,0,0,0"),
    ("mtd_pose_a_inf", "pose-a", "mtd {tasks}/meshes/cube.obj {tasks}/meshes/octahedron.stl --pose-a inf,0,0,0,0,0"),
    ("mtd_method_unknown", "method", "mtd {tasks}/meshes/cube.obj {tasks}/meshes/octahedron.stl --method slow"),
    ("mtd_mesh_missing", "no_such_mesh.obj", "mtd {bad}/gen/no_such_mesh.obj {tasks}/meshes/cube.obj"),
    ("sweep_offset_negative", "--max-offset-m", "sweep {tasks}/cradle.toml --trials 1 --max-offset-m=-0.1 --out {out}"),
    ("sweep_offset_nan", "--max-offset-m", "sweep {tasks}/cradle.toml --trials 1 --max-offset-m nan --out {out}"),
    ("sweep_angle_over_180", "--max-angle-deg", "sweep {tasks}/cradle.toml --trials 1 --max-angle-deg 200 --out {out}"),
    ("sweep_angle_zero", "--max-angle-deg", "sweep {tasks}/cradle.toml --trials 1 --max-angle-deg 0 --out {out}"),
    ("sweep_trials_negative", "--trials", "sweep {tasks}/cradle.toml --trials -1 --out {out}"),
    ("sweep_trials_text", "--trials", "sweep {tasks}/cradle.toml --trials many --out {out}"),
    ("sweep_trials_missing", "--trials", "sweep {tasks}/cradle.toml --out {out}"),
    ("sweep_seed_negative", "--seed", "sweep {tasks}/cradle.toml --trials 1 --seed=-1 --out {out}"),
    ("sweep_bins_zero", "--bins", "sweep {tasks}/cradle.toml --trials 1 --bins 0 --out {out}"),
    ("sweep_jobs_zero", "--jobs", "sweep {tasks}/cradle.toml --trials 1 --jobs 0 --out {out}"),
    ("sweep_shard_past_count", "--shard", "sweep {tasks}/cradle.toml --trials 4 --shard 3/2 --out {out}"),
    ("sweep_shard_zero_parts", "--shard", "sweep {tasks}/cradle.toml --trials 4 --shard 0/0 --out {out}"),
    ("sweep_shard_text", "--shard", "sweep {tasks}/cradle.toml --trials 4 --shard a/b --out {out}"),
    ("sweep_shard_more_than_trials", "--shard", "sweep {tasks}/cradle.toml --trials 2 --shard 2/3 --out {out}"),
    ("sweep_plant_unknown", "--plant", "sweep {tasks}/cradle.toml --trials 1 --plant wobbly --out {out}"),
    ("sweep_merge_missing", "no_such_shard", "sweep-merge {out} {bad}/gen/no_such_shard"),
    ("sweep_merge_not_a_sweep", "sweep", "sweep-merge {out} {bad}/gen"),
    ("run_scenario_unknown", "scenario", "run {tasks}/cradle.toml --scenario nowhere --out {out}"),
    ("run_seed_text", "--seed", "run {tasks}/cradle.toml --seed x --out {out}"),
    ("run_plant_unknown", "--plant", "run {tasks}/cradle.toml --plant wobbly --out {out}"),
    ("run_task_missing", "no_such_task.toml", "run {bad}/gen/no_such_task.toml --out {out}"),
    ("run_out_is_file", "exists", "run {tasks}/cradle.toml --out {tasks}/cradle.toml"),
    ("demo_seed_negative", "--seed", "demo --seed=-3 --out {out}"),
    ("demo_jobs_huge", "--jobs", "demo --jobs 100000 --out {out}"),
    ("demo_task_missing", "no_such_task.toml", "demo {bad}/gen/no_such_task.toml --out {out}"),
    ("kinematics_demo_reps_text", "--reps", "kinematics-demo --reps lots"),
    ("kinematics_demo_reps_negative", "--reps", "kinematics-demo --reps=-1"),
    ("convert_missing", "no_such_path.json", "convert {bad}/gen/no_such_path.json"),
    ("convert_directory", "regular file", "convert {bad}/gen"),
    ("fit_missing", "no_such_fit.json", "fit {bad}/gen/no_such_fit.json"),
    ("fit_directory", "regular file", "fit {bad}/gen"),
    ("model_check_missing", "no_such_model.urdf", "model check {bad}/gen/no_such_model.urdf"),
    ("model_check_dev_zero", "regular file", "model check /dev/zero"),
    ("export_urdf_velocity_six", "velocity", "model export-urdf --velocity-limit 1,1,1,1,1,1"),
    ("export_urdf_velocity_negative", "velocity", "model export-urdf --velocity-limit=-1"),
    ("export_urdf_velocity_nan", "velocity", "model export-urdf --velocity-limit nan"),
    ("unknown_subcommand", "frobnicate", "frobnicate"),
    ("unknown_flag", "--frobnicate", "run --frobnicate"),
    ("bench_unknown_flag", "--bogus", "bench --bogus"),
    ("completions_unknown_shell", "tcsh", "completions tcsh"),
]
for name, word, args in cli:
    case("cli_" + name, word, args)


cases = [c for c in cases if c is not None]
with open(os.path.join(ROOT, "tests", "bad", "MANIFEST.gen"), "w") as f:
    f.write("# Written by tests/bad/make_more.py (do not edit by hand): `case | word | arguments`,\n")
    f.write("# as in MANIFEST; the files are in tests/bad/gen/.\n")
    for name, word, args in cases:
        f.write(f"{name} | {word} | {args}\n")
print(len(cases), "cases")
