#!/usr/bin/env python3
"""Generate meshfix's test fixtures: fixtures/meshes/, fixtures/bad/, fixtures/expected.json
and fixtures/README.md.

Python 3 standard library only; deterministic (the same bytes on every run and platform).
Run from the repository root:

    python3 scripts/make_fixtures.py           # (re)write every fixture
    python3 scripts/make_fixtures.py --check   # also re-read the written files with a small
                                               # independent reader and compare the
                                               # topology/area/volume it computes with the
                                               # hand-derived values in expected.json

The expected values below are derived by hand from the construction (see the comment next
to each mesh); `--check` is only a cross-check of those hand values, not their source.
Coordinates are small integers, halves and quarters, so areas and volumes are exact in
binary floating point wherever the geometry allows it (not: the octahedron's area 4*sqrt(3)
and volume 4/3, the open box's signed volume 2/3).

fixtures/predicates/ belongs to someone else and is never touched.
"""

import json
import math
import os
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIX = os.path.join(ROOT, "fixtures")
MESHES = os.path.join(FIX, "meshes")
BAD = os.path.join(FIX, "bad")

# ----------------------------------------------------------------------------------------
# Geometry building blocks
# ----------------------------------------------------------------------------------------

# Unit cube [0,1]^3. Vertex i: 0 (0,0,0) 1 (1,0,0) 2 (1,1,0) 3 (0,1,0)
#                              4 (0,0,1) 5 (1,0,1) 6 (1,1,1) 7 (0,1,1)
CUBE_V = [
    (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 1.0), (0.0, 1.0, 1.0),
]
# Quads, counter-clockwise seen from outside (right-hand normal points out).
CUBE_Q = [
    (0, 3, 2, 1),  # bottom z=0, normal -z
    (4, 5, 6, 7),  # top    z=1, normal +z
    (0, 1, 5, 4),  # front  y=0, normal -y
    (2, 3, 7, 6),  # back   y=1, normal +y
    (0, 4, 7, 3),  # left   x=0, normal -x
    (1, 2, 6, 5),  # right  x=1, normal +x
]


def fan(poly):
    """Fan triangulation (a,b,c,d,...) -> (a,b,c),(a,c,d),... as the readers do it."""
    return [(poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1)]


def fan_all(polys):
    out = []
    for p in polys:
        out.extend(fan(p))
    return out


CUBE_T = fan_all(CUBE_Q)  # 12 triangles; CUBE_T[0] = (0,3,2) and CUBE_T[1] = (0,2,1) lie on z=0


def scaled_cube(size, offset):
    ox, oy, oz = offset
    return [(x * size + ox, y * size + oy, z * size + oz) for (x, y, z) in CUBE_V]


# Tetrahedron O=(0,0,0) X=(2,0,0) Y=(0,3,0) Z=(0,0,1): volume 2*3*1/6 = 1. Face areas
# 3 (z=0), 1 (y=0), 1.5 (x=0) and 3.5 for XYZ, whose normal (Y-X)x(Z-X) = (3,2,6) has
# length 7: total area 9, exactly.
TET_V = [(0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (0.0, 3.0, 0.0), (0.0, 0.0, 1.0)]
TET_T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]  # outward

# Octahedron: vertices at +-1 on the axes, one face per octant, outward.
OCTA_V = [(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
          (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)]
OCTA_T = [(0, 2, 4), (1, 4, 2), (0, 4, 3), (1, 3, 4),
          (0, 5, 2), (1, 2, 5), (0, 3, 5), (1, 5, 3)]


def square_torus():
    """A genus-1 'picture frame': [-3,3]^2 x [-1,1] minus [-1,1]^2 x [-1,1].

    An 8 x 4 grid: 8 stations around the square centre line (corners and edge midpoints
    of the square of half-side 2), 4 corners of the square cross-section at each. Every
    face lies in an axis-aligned plane, so the area (2*32 top/bottom + 24*2 outer + 8*2
    inner = 128) and volume (32*2 = 64) are exact. 32 vertices, 32 quads = 64 triangles.
    """
    stations = [  # (centre point on the square of half-side 2, outward offset direction)
        ((2, 2), (1, 1)), ((0, 2), (0, 1)), ((-2, 2), (-1, 1)), ((-2, 0), (-1, 0)),
        ((-2, -2), (-1, -1)), ((0, -2), (0, -1)), ((2, -2), (1, -1)), ((2, 0), (1, 0)),
    ]
    section = [(1, -1), (1, 1), (-1, 1), (-1, -1)]  # (outward offset a, z)
    verts = []
    normals = []
    for (px, py), (dx, dy) in stations:
        for a, z in section:
            verts.append((float(px + a * dx), float(py + a * dy), float(z)))
            n = (a * dx, a * dy, z)
            ln = math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
            normals.append((n[0] / ln, n[1] / ln, n[2] / ln))
    quads = []
    nu, nv = len(stations), len(section)
    for u in range(nu):
        for v in range(nv):
            a = u * nv + v
            b = ((u + 1) % nu) * nv + v
            c = ((u + 1) % nu) * nv + (v + 1) % nv
            d = u * nv + (v + 1) % nv
            # Stations run counter-clockwise seen from +z, the section runs outer-bottom ->
            # outer-top -> inner-top -> inner-bottom; (a, b, c, d) is then outward: on the
            # outer wall y=3, (3,3,-1) -> (0,3,-1) -> (0,3,1) has normal (0,6,0).
            quads.append((a, b, c, d))
    return verts, normals, quads


TORUS_V, TORUS_N, TORUS_Q = square_torus()
TORUS_T = fan_all(TORUS_Q)


def fmt(x):
    """Shortest round-trip text of a float: 0.0, 1.0, 0.5, -0.0, nan, inf."""
    return repr(float(x))


def vline(p):
    return " ".join(fmt(c) for c in p)


def tri_normal(a, b, c):
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    ln = math.sqrt(sum(x * x for x in n))
    return tuple(x / ln for x in n) if ln > 0 else (0.0, 0.0, 0.0)


# ----------------------------------------------------------------------------------------
# Writers
# ----------------------------------------------------------------------------------------

def obj_text(verts, faces, header=()):
    lines = ["# %s" % h if not h.startswith(("mtllib", "usemtl", "o ", "g ")) else h
             for h in header]
    lines += ["v " + vline(p) for p in verts]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return ("\n".join(lines) + "\n").encode("ascii")


def off_text(verts, faces, comment=None):
    lines = []
    if comment:
        lines.append("# " + comment)
    lines.append("OFF")
    lines.append("%d %d 0" % (len(verts), len(faces)))
    lines += [vline(p) for p in verts]
    lines += ["%d " % len(f) + " ".join(str(i) for i in f) for f in faces]
    return ("\n".join(lines) + "\n").encode("ascii")


def stl_ascii(name, verts, tris):
    out = ["solid " + name]
    for t in tris:
        a, b, c = (verts[i] for i in t)
        out.append("  facet normal " + vline(tri_normal(a, b, c)))
        out.append("    outer loop")
        for p in (a, b, c):
            out.append("      vertex " + vline(p))
        out.append("    endloop")
        out.append("  endfacet")
    out.append("endsolid " + name)
    return ("\n".join(out) + "\n").encode("ascii")


def stl_header(text):
    h = text.encode("ascii")
    assert len(h) <= 80
    return h + b" " * (80 - len(h))


def stl_facet(verts, t):
    a, b, c = (verts[i] for i in t)
    return struct.pack("<12fH", *tri_normal(a, b, c), *a, *b, *c, 0)


def stl_binary(header, verts, tris, attributes=None):
    body = b"".join(stl_facet(verts, t) for t in tris)
    if attributes:  # {facet: uint16} written into the "attribute byte count" (colours)
        body = bytearray(body)
        for k, a in attributes.items():
            struct.pack_into("<H", body, 50 * k + 48, a)
        body = bytes(body)
    return stl_header(header) + struct.pack("<I", len(tris)) + body


def ply_header(fmt_name, elements, comments=()):
    """elements: [(name, count, [property lines without the 'property ' prefix])]."""
    lines = ["ply", "format %s 1.0" % fmt_name]
    lines += ["comment " + c for c in comments]
    for name, count, props in elements:
        lines.append("element %s %d" % (name, count))
        lines += ["property " + p for p in props]
    lines.append("end_header")
    return ("\n".join(lines) + "\n").encode("ascii")


def lcg_bytes(n, seed):
    """Deterministic pseudo-random bytes (Numerical Recipes LCG, top byte of each state)."""
    x = seed & 0xFFFFFFFF
    out = bytearray()
    for _ in range(n):
        x = (1664525 * x + 1013904223) & 0xFFFFFFFF
        out.append(x >> 24)
    return bytes(out)


# ----------------------------------------------------------------------------------------
# Valid meshes with hand-derived expectations
# ----------------------------------------------------------------------------------------

MESH_FILES = {}  # name -> bytes
EXPECTED_MESHES = {}  # name -> dict
DESCRIPTIONS = {}  # path relative to fixtures/ -> one line


def stats(desc, *, file_vertices, vertices, faces, edges, components, area, signed_volume,
          bbox, duplicate_vertices=0, unreferenced_vertices=0, degenerate_faces=0,
          duplicate_faces=0, boundary_edges=0, boundary_loops=0, non_manifold_edges=0,
          non_manifold_vertices=0, inconsistent_edges=0, genus="auto", closed=None,
          manifold=None, oriented=None, self_intersecting=False, solid_volume="omit"):
    """Assemble one expected MeshStats record. Derived values (closed, manifold, oriented,
    euler, genus) follow from the hand counts by DESIGN.md's definitions, and the
    explicit arguments, where given, must agree with them."""
    euler = vertices - edges + faces
    d_closed = boundary_edges == 0
    d_manifold = non_manifold_edges == 0 and non_manifold_vertices == 0
    d_oriented = inconsistent_edges == 0
    for given, derived in ((closed, d_closed), (manifold, d_manifold), (oriented, d_oriented)):
        assert given is None or given == derived, desc
    if d_closed and d_manifold:
        # Closed manifold components: chi_c = 2 - 2 g_c, so sum g_c = (2 C - chi) / 2.
        assert (2 * components - euler) % 2 == 0, desc
        d_genus = (2 * components - euler) // 2
    else:
        d_genus = None
    if genus != "auto":
        assert genus == d_genus, desc
    rec = {
        "description": desc,
        "file_vertices": file_vertices,
        "vertices": vertices,
        "faces": faces,
        "duplicate_vertices": duplicate_vertices,
        "unreferenced_vertices": unreferenced_vertices,
        "degenerate_faces": degenerate_faces,
        "duplicate_faces": duplicate_faces,
        "edges": edges,
        "boundary_edges": boundary_edges,
        "boundary_loops": boundary_loops,
        "non_manifold_edges": non_manifold_edges,
        "non_manifold_vertices": non_manifold_vertices,
        "inconsistent_edges": inconsistent_edges,
        "components": components,
        "euler_characteristic": euler,
        "genus": d_genus,
        "closed": d_closed,
        "manifold": d_manifold,
        "oriented": d_oriented,
        "area": float(area),
        "signed_volume": float(signed_volume),
        "bbox": {"min": [float(c) for c in bbox[0]], "max": [float(c) for c in bbox[1]]},
    }
    if solid_volume != "omit":
        rec["solid_volume"] = None if solid_volume is None else float(solid_volume)
    if self_intersecting is not None:
        rec["self_intersecting"] = self_intersecting
    return rec


def add_mesh(name, data, rec):
    assert name not in MESH_FILES
    MESH_FILES[name] = data
    EXPECTED_MESHES[name] = rec
    DESCRIPTIONS["meshes/" + name] = rec["description"]


UNIT_BBOX = ((0, 0, 0), (1, 1, 1))

# The closed unit cube, as every format writes it: V 8, E 12 cube edges + 6 diagonals = 18,
# F 12, chi 2, genus 0, area 6, volume 1.
def cube_stats(desc, file_vertices=8, duplicate_vertices=0):
    return stats(desc, file_vertices=file_vertices, duplicate_vertices=duplicate_vertices,
                 vertices=8, faces=12, edges=18, components=1, area=6, signed_volume=1,
                 bbox=UNIT_BBOX, genus=0, closed=True, manifold=True, oriented=True,
                 solid_volume=1)


def build_meshes():
    # cube.obj ---------------------------------------------------------------------------
    add_mesh("cube.obj",
             obj_text(CUBE_V, CUBE_T, ["unit cube [0,1]^3, 12 outward triangles"]),
             cube_stats("unit cube, 8 vertices, 12 outward triangles (the baseline)"))

    # cube_quads.obj: quads, v/vt/vn, v//vn, v/vt, v forms, negative indices, mtllib ------
    vts = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    vns = [(0, 0, -1), (0, 0, 1), (0, -1, 0), (0, 1, 0), (-1, 0, 0), (1, 0, 0)]
    L = ["# unit cube as 6 quads with texture coordinates and normals",
         "# faces use the v/vt/vn, v//vn, v/vt and v forms, some with negative indices",
         "mtllib materials.mtl"]
    L += ["v " + vline(p) for p in CUBE_V]
    L += ["vt " + " ".join(fmt(c) for c in t) for t in vts]
    L += ["vn " + " ".join(fmt(c) for c in n) for n in vns]
    L.append("usemtl red")
    nv, nvt, nvn = len(CUBE_V), len(vts), len(vns)
    q = CUBE_Q
    # bottom, top: v/vt/vn with positive indices
    for fi in (0, 1):
        L.append("f " + " ".join("%d/%d/%d" % (v + 1, k + 1, fi + 1) for k, v in enumerate(q[fi])))
    # front: v/vt/vn, all three negative (relative to the elements defined so far)
    L.append("f " + " ".join("%d/%d/%d" % (v - nv, k - nvt, 2 - nvn) for k, v in enumerate(q[2])))
    # back: v//vn
    L.append("f " + " ".join("%d//%d" % (v + 1, 4) for v in q[3]))
    # left: v/vt
    L.append("f " + " ".join("%d/%d" % (v + 1, k + 1) for k, v in enumerate(q[4])))
    # right: v only, negative
    L.append("f " + " ".join("%d" % (v - nv) for v in q[5]))
    add_mesh("cube_quads.obj", ("\n".join(L) + "\n").encode("ascii"),
             cube_stats("cube as 6 quads: f v/vt/vn, v//vn, v/vt, v forms; negative indices; "
                        "mtllib naming a missing materials.mtl (must not be opened)"))

    # octahedron.off: comments, blank lines, per-face colours ------------------------------
    L = ["# regular octahedron, vertices at +-1 on the axes",
         "OFF",
         "# counts: vertices faces edges",
         "",
         "6 8 12",
         "",
         "# vertices"]
    for i, p in enumerate(OCTA_V):
        L.append(vline(p) + ("   # +x" if i == 0 else ""))
    L += ["", "# faces, some with a colour after the indices"]
    colours = {0: " 255 0 0", 1: " 0.0 1.0 0.0 0.75", 4: " 0 0 255 255", 7: " 0.5 0.5 0.5"}
    for i, f in enumerate(OCTA_T):
        L.append("3 " + " ".join(str(v) for v in f) + colours.get(i, ""))
    L.append("")
    # Each face is equilateral with side sqrt(2): area sqrt(3)/2, total 4*sqrt(3).
    # Volume: two square pyramids of base 2 (diagonal-2 square) and height 1: 2 * 2/3 = 4/3.
    add_mesh("octahedron.off", ("\n".join(L) + "\n").encode("ascii"),
             stats("octahedron: # comments (also after a vertex), blank lines, RGB/RGBA "
                   "colours after some faces' indices",
                   file_vertices=6, vertices=6, faces=8, edges=12, components=1,
                   area=4 * math.sqrt(3), signed_volume=4 / 3,
                   bbox=((-1, -1, -1), (1, 1, 1)), genus=0, solid_volume=4 / 3))

    # torus.ply (binary little-endian, float) and torus_ascii.ply -----------------------
    # V 32, E: each quad adds 1 diagonal; grid edges 2*32 = 64, diagonals 32: 96. F 64.
    # chi = 32 - 96 + 64 = 0 -> genus 1.
    torus_kw = dict(file_vertices=32, vertices=32, faces=64, edges=96, components=1,
                    area=128, signed_volume=64, bbox=((-3, -3, -1), (3, 3, 1)), genus=1,
                    solid_volume=64)
    hdr = ply_header("binary_little_endian",
                     [("vertex", len(TORUS_V), ["float x", "float y", "float z"]),
                      ("face", len(TORUS_T), ["list uchar int vertex_indices"])],
                     ["genus-1 square-section torus: [-3,3]^2x[-1,1] minus [-1,1]^2x[-1,1]"])
    body = b"".join(struct.pack("<3f", *p) for p in TORUS_V)
    body += b"".join(struct.pack("<B3i", 3, *t) for t in TORUS_T)
    add_mesh("torus.ply", hdr + body,
             stats("genus-1 square-section torus, 8x4 grid, 64 triangles; binary "
                   "little-endian PLY, float32 coordinates", **torus_kw))

    hdr = ply_header("ascii",
                     [("vertex", len(TORUS_V),
                       ["float confidence", "float x", "float y", "float z",
                        "float nx", "float ny", "float nz"]),
                      ("face", len(TORUS_Q), ["list uchar int vertex_indices", "int flags"])],
                     ["same torus as torus.ply, as 32 quads (fan-split like torus.ply)",
                      "an extra property (confidence) comes BEFORE x y z",
                      "faces carry an extra int property after the index list"])
    L = []
    for i, (p, n) in enumerate(zip(TORUS_V, TORUS_N)):
        L.append(" ".join([fmt((i % 4) / 4)] + [fmt(c) for c in p] + ["%.6f" % c for c in n]))
    L += ["4 " + " ".join(str(v) for v in q) + " %d" % (k % 3) for k, q in enumerate(TORUS_Q)]
    add_mesh("torus_ascii.ply", hdr + ("\n".join(L) + "\n").encode("ascii"),
             stats("the same torus as ASCII PLY with quads, extra vertex properties "
                   "(confidence before x, nx ny nz after), list uchar int vertex_indices, "
                   "an extra face property after the list",
                   **torus_kw))

    # cube_be_double.ply ---------------------------------------------------------------
    hdr = ply_header("binary_big_endian",
                     [("vertex", 8, ["double x", "double y", "double z"]),
                      ("marker", 2, ["uchar id", "float weight", "list uchar int refs"]),
                      ("face", 12, ["list uint8 uint32 vertex_index"]),
                      ("edge", 3, ["int vertex1", "int vertex2"])],
                     ["unit cube; the marker and edge elements must be skipped"])
    body = b"".join(struct.pack(">3d", *p) for p in CUBE_V)
    body += struct.pack(">BfB2i", 1, 0.5, 2, 0, 6) + struct.pack(">BfB", 2, 0.25, 0)
    body += b"".join(struct.pack(">B3I", 3, *t) for t in CUBE_T)
    body += b"".join(struct.pack(">2i", a, b) for a, b in ((0, 1), (1, 2), (2, 3)))
    add_mesh("cube_be_double.ply", hdr + body,
             cube_stats("cube as binary big-endian PLY, double coordinates, face list "
                        "'uint8 uint32 vertex_index', extra 'marker' element (with a list) "
                        "between vertex and face and an 'edge' element after: both ignored"))

    # two_cubes.off ----------------------------------------------------------------------
    # Two disjoint closed cubes: V 16, E 36, F 24, chi 4, 2 components, genus 0 + 0.
    v2 = CUBE_V + scaled_cube(1, (2, 0, 0))
    polys = [list(t) for t in CUBE_T] + [[i + 8 for i in qd] for qd in CUBE_Q]
    L = ["# two disjoint unit cubes: [0,1]^3 as triangles and [2,3]x[0,1]x[0,1] as quads",
         "OFF", "%d %d 0" % (len(v2), len(polys))]
    L += [vline(p) for p in v2]
    L += ["%d " % len(p) + " ".join(str(i) for i in p) for p in polys]
    add_mesh("two_cubes.off", ("\n".join(L) + "\n").encode("ascii"),
             stats("two disjoint cubes (one triangulated, one as quads): 2 components",
                   file_vertices=16, vertices=16, faces=24, edges=36, components=2,
                   area=12, signed_volume=2, bbox=((0, 0, 0), (3, 1, 1)), genus=0,
                   solid_volume=2))

    # open_box.stl: the cube without its top -----------------------------------------------
    # 10 triangles, 30 file vertices -> 8 welded (22 duplicates). Edges 18 - 1 (the top's
    # diagonal) = 17, 4 of them (the top rim) boundary, in one loop. chi = 8 - 17 + 10 = 1
    # (a disk). Area 5. Signed volume about the origin: the faces on x=0, y=0, z=0
    # contribute 0, x=1 and y=1 contribute 1/3 each (the missing top would add 1/3): 2/3.
    tris = [t for t in CUBE_T if not all(CUBE_V[i][2] == 1.0 for i in t)]
    assert len(tris) == 10
    add_mesh("open_box.stl", stl_ascii("open_box", CUBE_V, tris),
             stats("ASCII STL cube without its top: open, 4 boundary edges in 1 loop",
                   file_vertices=30, duplicate_vertices=22, vertices=8, faces=10, edges=17,
                   components=1, boundary_edges=4, boundary_loops=1, area=5,
                   signed_volume=2 / 3, bbox=UNIT_BBOX, closed=False, manifold=True,
                   solid_volume=None))

    # box_ascii.stl / box_binary.stl --------------------------------------------------------
    add_mesh("box_ascii.stl", stl_ascii("box", CUBE_V, CUBE_T),
             cube_stats("closed cube as ASCII STL (twin of box_binary.stl): 36 -> 8 "
                        "vertices after welding", file_vertices=36, duplicate_vertices=28))
    add_mesh("box_binary.stl",
             stl_binary("solid box_binary: a BINARY STL whose header starts with 'solid'",
                        CUBE_V, CUBE_T, {0: 0x7C00, 5: 0x801F, 11: 0xFFFF}),
             cube_stats("the same cube as binary STL; the 80-byte header starts with "
                        "'solid', so binary must be detected by the file size; 3 facets "
                        "carry non-zero attribute (colour) bytes, to be ignored",
                        file_vertices=36, duplicate_vertices=28))

    # nonmanifold_fin.obj ------------------------------------------------------------------
    # Fin (0,0,0) (1,0,0) (0.5,-0.75,-1) hangs off cube edge 0-1 (the x axis). Its plane
    # contains the origin, so it adds 0 to the signed volume; its normal (0,1,-0.75) has
    # length 1.25 -> area 0.625. Edge 0-1 has 3 faces (non-manifold), its endpoints are
    # non-manifold vertices; the fin's other two edges are boundary. V 9, E 20, F 13,
    # chi 2. The fin lies in y<0, z<0 apart from its edge on the x axis: no intersection.
    # boundary_loops is left null: the two boundary edges form a path whose ends are on
    # the non-manifold edge, not a closed loop, and "loops" of such a path is a convention.
    fin_v = CUBE_V + [(0.5, -0.75, -1.0)]
    fin_t = CUBE_T + [(1, 0, 8)]
    add_mesh("nonmanifold_fin.obj",
             obj_text(fin_v, fin_t, ["unit cube plus a fin triangle on edge (0,0,0)-(1,0,0)"]),
             stats("cube plus a fin triangle on one edge: 1 non-manifold edge (3 faces), "
                   "2 non-manifold vertices, 2 boundary edges",
                   file_vertices=9, vertices=9, faces=13, edges=20, components=1,
                   boundary_edges=2, boundary_loops=None, non_manifold_edges=1,
                   non_manifold_vertices=2, area=6.625, signed_volume=1,
                   bbox=((0, -0.75, -1), (1, 1, 1)), closed=False, manifold=False,
                   solid_volume=None))

    # bowtie.obj: two tetrahedra sharing only the origin --------------------------------
    # Tet A = TET (positive octant), tet B = its point reflection (negative octant) with
    # every face reversed so it stays outward. V 7, E 12, F 8, chi 3. Components through
    # shared EDGES: 2. The origin's faces form two fans: 1 non-manifold vertex, no
    # non-manifold edge. Closed (no boundary), so boundary loops 0. Area 9 + 9, volume 2.
    bv = TET_V + [(-x + 0.0, -y + 0.0, -z + 0.0) for (x, y, z) in TET_V[1:]]
    remap = [0, 4, 5, 6]
    bt = TET_T + [(remap[c], remap[b], remap[a]) for (a, b, c) in TET_T]
    add_mesh("bowtie.obj",
             obj_text(bv, bt, ["two tetrahedra sharing only the vertex at the origin"]),
             stats("two tetrahedra sharing one vertex: a non-manifold vertex (two fans), "
                   "no non-manifold edge; 2 edge-connected components",
                   file_vertices=7, vertices=7, faces=8, edges=12, components=2,
                   non_manifold_vertices=1, area=18, signed_volume=2,
                   bbox=((-2, -3, -1), (2, 3, 1)), closed=True, manifold=False,
                   solid_volume=2))

    # flipped_face.obj ---------------------------------------------------------------------
    # CUBE_T[1] = (0,2,1) on z=0 reversed: each of its 3 edges is now traversed in the same
    # direction by both of its faces -> 3 inconsistent edges. It lies in z=0, so it adds 0
    # to the signed volume either way: still 1. Still closed and manifold: genus 0.
    # solid_volume omitted: the winding number of an inconsistently oriented surface is
    # not an integer field, and what the tool reports there is a convention.
    ft = list(CUBE_T)
    a, b, c = ft[1]
    ft[1] = (c, b, a)
    add_mesh("flipped_face.obj",
             obj_text(CUBE_V, ft, ["unit cube with one triangle's winding reversed"]),
             stats("cube with one triangle reversed: 3 inconsistent edges, not oriented",
                   file_vertices=8, vertices=8, faces=12, edges=18, components=1,
                   inconsistent_edges=3, area=6, signed_volume=1, bbox=UNIT_BBOX,
                   genus=0, closed=True, manifold=True, oriented=False))

    # degenerate.off -----------------------------------------------------------------------
    # Cube + a zero-area triangle on three new collinear points (2,0,0) (3,0,0) (4,0,0) +
    # a copy of bottom triangle CUBE_T[0], rotated (same vertex set, same winding) + an
    # unreferenced vertex (9,9,9) (outside, so it would show in a bbox that kept it).
    # File V 12, welded V 11 referenced, 1 unreferenced. F 12 + 1 + 1 = 14. E 18 + 3 = 21.
    # The copy puts 3 faces on each of its 3 edges: 3 non-manifold edges, 3 non-manifold
    # vertices (not "inconsistent": that needs exactly 2 faces). The zero-area triangle is
    # its own component with 3 boundary edges in 1 loop. chi = 11 - 21 + 14 = 4.
    # Area 6 + 0.5 (the copy) + 0; signed volume 1 (both extras have det 0).
    # Self-intersecting: duplicate faces count (DESIGN.md).
    dv = CUBE_V + [(2.0, 0.0, 0.0), (3.0, 0.0, 0.0), (4.0, 0.0, 0.0), (9.0, 9.0, 9.0)]
    a, b, c = CUBE_T[0]
    dt = CUBE_T + [(8, 9, 10), (b, c, a)]
    add_mesh("degenerate.off",
             off_text(dv, dt, "unit cube + zero-area face + duplicate face + unused vertex"),
             stats("cube + a zero-area (collinear) face + a duplicate face (rotated) + an "
                   "unreferenced vertex outside the bbox",
                   file_vertices=12, vertices=11, unreferenced_vertices=1, faces=14,
                   degenerate_faces=1, duplicate_faces=1, edges=21, components=2,
                   boundary_edges=3, boundary_loops=1, non_manifold_edges=3,
                   non_manifold_vertices=3, area=6.5, signed_volume=1,
                   bbox=((0, 0, 0), (4, 1, 1)), closed=False, manifold=False,
                   self_intersecting=True, solid_volume=None))

    # cube_groups.obj: o/g/s lines; the groups share vertices ------------------------------
    # The file stores each vertex once, so duplicate_vertices is 0 even though an OBJ
    # library may hand the groups over as separate models with their own vertex copies.
    L = ["# unit cube in three groups that share vertices", "o cube"]
    L += ["v " + vline(p) for p in CUBE_V]
    for gname, quads in (("bottom_top", CUBE_Q[0:2]), ("front_back", CUBE_Q[2:4]),
                         ("left_right", CUBE_Q[4:6])):
        L += ["g " + gname, "s 1" if gname != "left_right" else "s off"]
        L += ["f " + " ".join(str(i + 1) for i in t) for t in fan_all(quads)]
    add_mesh("cube_groups.obj", ("\n".join(L) + "\n").encode("ascii"),
             cube_stats("cube in one 'o' with three 'g' groups (and 's' lines) that share "
                        "vertices: still 8 file vertices, 0 duplicates"))

    # cube_crlf_tabs.off: CRLF line endings, tabs, no final newline ----------------------
    L = ["OFF", "8\t6\t12"] + ["\t".join(fmt(c) for c in p) for p in CUBE_V]
    L += ["4\t" + "\t".join(str(i) for i in qd) for qd in CUBE_Q]
    add_mesh("cube_crlf_tabs.off", "\r\n".join(L).encode("ascii"),
             cube_stats("cube as OFF quads with CRLF line endings, tab separators and no "
                        "newline at the end of the file"))

    # cube_upper_ext.OBJ: the extension is matched case-insensitively ---------------------
    add_mesh("cube_upper_ext.OBJ",
             obj_text(CUBE_V, CUBE_T, ["unit cube; upper-case extension .OBJ"]),
             cube_stats("the unit cube with an upper-case extension (.OBJ): picked up and "
                        "read as OBJ (extensions are case-insensitive)"))

    # interpenetrating_cubes.obj ---------------------------------------------------------
    # A = [0,2]^3, B = A + (1, 0.5, 0.25) = [1,3]x[0.5,2.5]x[0.25,2.25]; no face of one is
    # coplanar with a face of the other. Overlap [1,2]x[0.5,2]x[0.25,2] = 1*1.5*1.75 =
    # 2.625; union 16 - 2.625 = 13.375. Signed volume 8 + 8 = 16, area 24 + 24 = 48.
    iv = scaled_cube(2, (0, 0, 0)) + scaled_cube(2, (1, 0.5, 0.25))
    it = CUBE_T + [tuple(i + 8 for i in t) for t in CUBE_T]
    add_mesh("interpenetrating_cubes.obj",
             obj_text(iv, it, ["cubes [0,2]^3 and [0,2]^3 + (1, 0.5, 0.25), overlapping"]),
             stats("two overlapping cubes, no coplanar faces: self-intersecting; signed "
                   "volume 16, solid (union) volume 13.375",
                   file_vertices=16, vertices=16, faces=24, edges=36, components=2,
                   area=48, signed_volume=16, bbox=((0, 0, 0), (3, 2.5, 2.25)), genus=0,
                   self_intersecting=True, solid_volume=13.375))

    # Solid volumes of closed meshes (issue #9): union, nesting, cavity, touching. -------
    def box_off(boxes, comment):
        """OFF text of axis-aligned boxes (size, offset, inverted), 12 triangles each."""
        verts, tris = [], []
        for size, offset, inverted in boxes:
            base = len(verts)
            verts += scaled_cube(size, offset)
            for t in CUBE_T:
                t = tuple(i + base for i in t)
                tris.append((t[0], t[2], t[1]) if inverted else t)
        L = ["OFF", "# " + comment, "%d %d 0" % (len(verts), len(tris))]
        L += [vline(p) for p in verts]
        L += ["3 " + " ".join(str(i) for i in t) for t in tris]
        return ("\n".join(L) + "\n").encode("ascii"), len(verts), len(tris)

    def two_boxes(name, boxes, comment, desc, *, area, signed, solid, bbox, intersecting):
        data, nv, nt = box_off(boxes, comment)
        add_mesh(name, data,
                 stats(desc, file_vertices=nv, vertices=nv, faces=nt, edges=36,
                       components=2, area=area, signed_volume=signed, bbox=bbox, genus=0,
                       self_intersecting=intersecting, solid_volume=solid))

    # [0,2]^3 and [1,3]^3: the overlap [1,2]^3 has volume 1, the union 15. The second
    # box's edges cross the first one's faces exactly on their diagonals (touching
    # contacts the solid volume must decide consistently).
    two_boxes("overlapping_boxes.off", [(2, (0, 0, 0), False), (2, (1, 1, 1), False)],
              "cubes [0,2]^3 and [1,3]^3, overlapping in [1,2]^3",
              "two overlapping cubes whose edges meet the other's face diagonals: signed "
              "volume 16, solid (union) 15",
              area=48, signed=16, solid=15, bbox=((0, 0, 0), (3, 3, 3)), intersecting=True)
    # [0,3]^3 with [1,2]^3 inside, both outward: the winding number is 2 inside the
    # inner box, so the signed volume counts it twice (28); the solid volume is 27.
    two_boxes("nested_boxes.off", [(3, (0, 0, 0), False), (1, (1, 1, 1), False)],
              "cube [1,2]^3 inside cube [0,3]^3, both outward",
              "a cube nested in a same-orientation cube: signed volume 28, solid 27",
              area=60, signed=28, solid=27, bbox=((0, 0, 0), (3, 3, 3)), intersecting=False)
    # [0,3]^3 with an inverted [1,2]^3 inside: a cavity, solid = signed = 26.
    two_boxes("cavity_box.off", [(3, (0, 0, 0), False), (1, (1, 1, 1), True)],
              "cube [0,3]^3 with an inward-facing cube [1,2]^3 inside: a cavity",
              "a cube with an inverted cube inside it (a cavity): signed and solid 26",
              area=60, signed=26, solid=26, bbox=((0, 0, 0), (3, 3, 3)), intersecting=False)
    # [0,2]^3 and [1,3]x[0,2]x[0,2]: faces on y = 0, y = 2, z = 0, z = 2 overlap
    # coplanar (no shared vertex); the union is 12.
    two_boxes("coplanar_boxes.off", [(2, (0, 0, 0), False), (2, (1, 0, 0), False)],
              "cubes [0,2]^3 and [1,3]x[0,2]x[0,2]: four pairs of coplanar faces overlap",
              "two cubes overlapping with coplanar faces: signed 16, solid (union) 12",
              area=48, signed=16, solid=12, bbox=((0, 0, 0), (3, 2, 2)), intersecting=True)
    # [0,2]^3 and [0,1]^2 x [0,3]: three coplanar contacts that share the corner vertex
    # (0,0,0) after welding (the vertex the perturbation moves first), and edges of one
    # lying in the other's face planes. The union is 9.
    data, nv, nt = box_off([(2, (0, 0, 0), False), (1, (0, 0, 0), False)],
                           "cubes [0,2]^3 and [0,1]^2 x [0,3] (stretched below), sharing a corner")
    # The second cube is the unit cube stretched to height 3: rewrite its top z.
    text = data.decode("ascii").splitlines()
    for i in range(3 + 12, 3 + 16):
        x, y, z = text[i].split()
        text[i] = " ".join([x, y, fmt(3.0) if float(z) == 1.0 else z])
    data = ("\n".join(text) + "\n").encode("ascii")
    add_mesh("shared_corner_boxes.off", data,
             stats("two cubes overlapping with coplanar faces that share a corner vertex: "
                   "signed 11, solid (union) 9",
                   file_vertices=16, duplicate_vertices=1, vertices=15, faces=24, edges=36,
                   components=2, non_manifold_vertices=1, area=24 + 14, signed_volume=11,
                   bbox=((0, 0, 0), (2, 2, 3)), self_intersecting=True, solid_volume=9))

    # dented_box.off / dented_box_dirty.obj: what `flow --until-embedded` repairs -------
    # The box [0,2]^3 with its top face fanned around a centre vertex, and that vertex
    # pushed down through the bottom to (1,1,-1): every top fan face pierces the bottom
    # face (its edge from the centre crosses z=0 at a third of the way, inside the
    # square). One closed component: V 4 bottom + 8 top ring + 1 centre = 13, F 2 bottom
    # + 8 fan + 4 pentagon sides x 3 = 22, E = 3F/2 = 33, chi 2, genus 0. Area and
    # volume follow from the coordinates (computed below; --check recomputes them).
    dv = [(0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (2.0, 2.0, 0.0), (0.0, 2.0, 0.0),
          (0.0, 0.0, 2.0), (1.0, 0.0, 2.0), (2.0, 0.0, 2.0), (2.0, 1.0, 2.0),
          (2.0, 2.0, 2.0), (1.0, 2.0, 2.0), (0.0, 2.0, 2.0), (0.0, 1.0, 2.0),
          (1.0, 1.0, -1.0)]
    dt = [(0, 3, 2), (0, 2, 1)]
    dt += [(12, 4 + k, 4 + (k + 1) % 8) for k in range(8)]
    dt += fan_all([(0, 1, 6, 5, 4), (1, 2, 8, 7, 6), (2, 3, 10, 9, 8), (3, 0, 4, 11, 10)])
    assert len(dt) == 22

    def area_volume(V, F):
        area = vol = 0.0
        for a, b, c in F:
            A, B, C = V[a], V[b], V[c]
            u = [B[k] - A[k] for k in range(3)]
            w = [C[k] - A[k] for k in range(3)]
            n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                 u[0] * w[1] - u[1] * w[0])
            area += 0.5 * math.sqrt(sum(x * x for x in n))
            vol += (A[0] * (B[1] * C[2] - B[2] * C[1]) - A[1] * (B[0] * C[2] - B[2] * C[0])
                    + A[2] * (B[0] * C[1] - B[1] * C[0])) / 6.0
        return area, vol

    da, dvol = area_volume(dv, dt)
    add_mesh("dented_box.off",
             off_text(dv, dt, "box [0,2]^3, top fanned around (1,1,2) pushed to (1,1,-1)"),
             stats("closed box whose top-centre vertex is pushed through the bottom: one "
                   "self-intersecting component, which cMCF embeds inside out (stop reason `inverted`)",
                   file_vertices=13, vertices=13, faces=22, edges=33, components=1,
                   area=da, signed_volume=dvol, bbox=((0, 0, -1), (2, 2, 2)), genus=0,
                   self_intersecting=True))
    # The same, dirty as real scans are: one side triangle (3, 11, 10) missing (open:
    # boundary 3-11-10), a copy of the fan face (12, 4, 5) wound the other way (a
    # duplicate: its 3 edges get a third side), and a zero-area face (0, 13, 1) on the
    # bottom edge through its midpoint 13 = (1, 0, 0) (edge 0-1 gets a third side; 0-13
    # and 13-1 are boundary). V 14, F 22 - 1 + 2 = 23, E 33 + 2 = 35, chi 2; boundary
    # edges 5 in 2 loops; non-manifold edges 12-4, 4-5, 5-12, 0-1 and their 5 vertices.
    xv = dv + [(1.0, 0.0, 0.0)]
    xt = [t for t in dt if t != (3, 11, 10)] + [(5, 4, 12), (0, 13, 1)]
    assert len(xt) == 23
    xa, xvol = area_volume(xv, xt)
    add_mesh("dented_box_dirty.obj",
             obj_text(xv, xt, ["dented box, open, with a duplicate and a zero-area face"]),
             stats("the dented box made dirty: open (one side triangle missing), a duplicate "
                   "face, a zero-area face on a bottom edge; non-manifold",
                   file_vertices=14, vertices=14, faces=23, edges=35, components=1,
                   degenerate_faces=1, duplicate_faces=1, boundary_edges=5,
                   boundary_loops=2, non_manifold_edges=4, non_manifold_vertices=5,
                   area=xa, signed_volume=xvol, bbox=((0, 0, -1), (2, 2, 2)),
                   self_intersecting=True, solid_volume=None))

    # dented_box_stray.obj: the dirty dented box and, far from it, a stray face whose three
    # corners lie on the x axis (10,0,0), (12,0,0), (11,0,0): exactly zero area, a component
    # of its own (no mass: the flow holds it where it is and flows the box). V 14 + 3 = 17,
    # F 23 + 1 = 24, E 35 + 3 = 38 (the stray's edges are boundary edges, one more loop),
    # chi 3; area and volume unchanged (the stray adds exactly 0 to both).
    sv = xv + [(10.0, 0.0, 0.0), (12.0, 0.0, 0.0), (11.0, 0.0, 0.0)]
    st = xt + [(14, 15, 16)]
    sa, svol = area_volume(sv, st)
    assert (sa, svol) == (xa, xvol)
    add_mesh("dented_box_stray.obj",
             obj_text(sv, st, ["the dirty dented box and a stray zero-area face far from it"]),
             stats("the dirty dented box and, far from it, a stray zero-area face (collinear "
                   "corners, a component of its own): the flow holds the stray where it is "
                   "and embeds the box",
                   file_vertices=17, vertices=17, faces=24, edges=38, components=2,
                   degenerate_faces=2, duplicate_faces=1, boundary_edges=8,
                   boundary_loops=3, non_manifold_edges=4, non_manifold_vertices=5,
                   area=xa, signed_volume=xvol, bbox=((0, 0, -1), (12, 2, 2)),
                   self_intersecting=True, solid_volume=None))

    # Assemblies (issue #28): closed parts that meet only each other, none intersecting
    # itself; `flow --until-embedded` stops `between_components` without a step. --------
    build_assemblies(dv, dt, area_volume)

    # inverted_tet.off ---------------------------------------------------------------------
    # Consistently inward: oriented (no inconsistent edges) but signed volume -1. Its
    # winding number is -1 inside, so the positive-winding region is empty: solid 0.
    add_mesh("inverted_tet.off",
             off_text(TET_V, [(a, c, b) for (a, b, c) in TET_T],
                      "tetrahedron with every face wound inward"),
             stats("tetrahedron with all faces inward: oriented, signed volume -1",
                   file_vertices=4, vertices=4, faces=4, edges=6, components=1, area=9,
                   signed_volume=-1, bbox=((0, 0, 0), (2, 3, 1)), genus=0,
                   solid_volume=0))

    # mtllib_outside.obj ---------------------------------------------------------------
    add_mesh("mtllib_outside.obj",
             obj_text(TET_V, TET_T, ["tetrahedron whose mtllib lines name files outside "
                                     "the tree: they must never be opened",
                                     "mtllib ../../../../etc/passwd", "mtllib /dev/zero",
                                     "usemtl root"]),
             stats("valid tetrahedron whose mtllib lines name ../../../../etc/passwd and "
                   "/dev/zero: geometry loads, neither path is opened",
                   file_vertices=4, vertices=4, faces=4, edges=6, components=1, area=9,
                   signed_volume=1, bbox=((0, 0, 0), (2, 3, 1)), genus=0, solid_volume=1))

    # signed_zero_weld.obj ---------------------------------------------------------------
    # The unit square in z=0 as two triangles written with 6 vertices; the second
    # triangle's copies of (0,0,0) and (1,1,0) are written with -0.0. Welding (-0.0 ==
    # 0.0) gives V 4 (2 duplicates), E 5, F 2, chi 1, one component, 4 boundary edges in
    # one loop. Without the -0.0 rule it would fall apart into 2 components.
    zv = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0),
          (-0.0, -0.0, 0.0), (1.0, 1.0, -0.0), (0.0, 1.0, 0.0)]
    add_mesh("signed_zero_weld.obj",
             obj_text(zv, [(0, 1, 2), (3, 4, 5)],
                      ["unit square as two triangles; shared corners re-written with -0.0"]),
             stats("two triangles whose shared corners are written once with 0.0 and once "
                   "with -0.0: they must weld (-0.0 == 0.0)",
                   file_vertices=6, duplicate_vertices=2, vertices=4, faces=2, edges=5,
                   components=1, boundary_edges=4, boundary_loops=1, area=1,
                   signed_volume=0, bbox=((0, 0, 0), (1, 1, 0)), closed=False,
                   manifold=True, solid_volume=None))


def box_mesh(lo, hi):
    """The closed box [lo, hi] (outward, 8 vertices, 12 triangles, as CUBE_T)."""
    V = [tuple(lo[k] + c[k] * (hi[k] - lo[k]) for k in range(3)) for c in CUBE_V]
    return V, list(CUBE_T)


def joined(*parts):
    """The parts (V, F) as one vertex and face list."""
    V, F = [], []
    for pv, pf in parts:
        F += [tuple(i + len(V) for i in t) for t in pf]
        V += pv
    return V, F


# The bolt's circle: 16 points, in each quadrant the rational points
# ((1 - t^2) / (1 + t^2), 2t / (1 + t^2)) for t = 0, 1/4, 1/2, 3/4 (IEEE division is
# correctly rounded: the same bytes everywhere, which cos and sin do not promise),
# turned by exact quarter turns.
def bolt_circle():
    q = [((1 - t * t) / (1 + t * t), 2 * t / (1 + t * t)) for t in (0.0, 0.25, 0.5, 0.75)]
    pts = []
    for turn in range(4):
        for x, y in q:
            for _ in range(turn):
                x, y = -y, x
            pts.append((x, y))
    return pts


def polygon_area(pts):
    return 0.5 * sum(pts[i][0] * pts[(i + 1) % len(pts)][1]
                     - pts[(i + 1) % len(pts)][0] * pts[i][1] for i in range(len(pts)))


def bolt_mesh(centre, profile):
    """A closed solid of revolution about the vertical axis through `centre` (x, y):
    `profile` is (radius, z) from the bottom pole to the top pole (radius 0 at both
    ends), each inner point a ring of the 16 circle points; outward triangles."""
    circle = bolt_circle()
    n = len(circle)
    V, rings = [], []
    for r, z in profile:
        if r == 0:
            rings.append(len(V))
            V.append((centre[0], centre[1], z))
        else:
            rings.append(len(V))
            V += [(centre[0] + r * x, centre[1] + r * y, z) for x, y in circle]
    F = []
    last = len(profile) - 1
    for i in range(last):
        a, b = rings[i], rings[i + 1]
        for j in range(n):
            k = (j + 1) % n
            if i == 0:                    # bottom pole fan, normal down
                F.append((a, b + k, b + j))
            elif i + 1 == last:           # top pole fan, normal up
                F.append((a + j, a + k, b))
            else:                         # a band between two rings
                F.append((a + j, a + k, b + k))
                F.append((a + j, b + k, b + j))
    return V, F


def rotated(V, q):
    """V turned by the unit quaternion of the integer quaternion q = (w, x, y, z): its
    matrix has the entries integer / |q|^2, rational and correctly rounded."""
    w, x, y, z = q
    n = float(w * w + x * x + y * y + z * z)
    R = [[(w * w + x * x - y * y - z * z) / n, 2 * (x * y - w * z) / n, 2 * (x * z + w * y) / n],
         [2 * (x * y + w * z) / n, (w * w - x * x + y * y - z * z) / n, 2 * (y * z - w * x) / n],
         [2 * (x * z - w * y) / n, 2 * (y * z + w * x) / n, (w * w - x * x - y * y + z * z) / n]]
    return [tuple(R[i][0] * p[0] + R[i][1] * p[1] + R[i][2] * p[2] for i in range(3))
            for p in V]


def bbox_of(V):
    return (tuple(min(p[k] for p in V) for k in range(3)),
            tuple(max(p[k] for p in V) for k in range(3)))


def build_assemblies(dv, dt, area_volume):
    def add(name, V, F, comment, desc, *, components, edges, solid, intersecting=True):
        area, vol = area_volume(V, F)
        data = (obj_text(V, F, [comment]) if name.endswith(".obj")
                else off_text(V, F, comment))
        add_mesh(name, data,
                 stats(desc, file_vertices=len(V), vertices=len(V), faces=len(F),
                       edges=edges, components=components, area=area,
                       signed_volume=vol, bbox=bbox_of(V), genus=0,
                       self_intersecting=intersecting, solid_volume=solid))

    # A bolt through a plate: the plate [0,4]^2 x [0,1]; the bolt a shank of radius 0.4
    # from z = -0.5 up through the plate and a head of radius 0.8 from z = 1 (resting
    # on the plate's top face: a coplanar contact) to 1.5. Bolt: 4 rings of 16 and 2
    # poles, V 66, F 16 * 8 = 128, E 192; plate V 8, F 12, E 18. The union is the plate
    # and the bolt's parts outside it: 16 + 0.5 A(0.4) + 0.5 A(0.8), A(r) the area of
    # the 16-gon of radius r.
    profile = [(0, -0.5), (0.4, -0.5), (0.4, 1.0), (0.8, 1.0), (0.8, 1.5), (0, 1.5)]
    plate = box_mesh((0.0, 0.0, 0.0), (4.0, 4.0, 1.0))
    bolt = bolt_mesh((2.0, 2.0), profile)
    area16 = lambda r: polygon_area([(r * x, r * y) for x, y in bolt_circle()])
    bolt_solid = 16 + 0.5 * area16(0.4) + 0.5 * area16(0.8)
    bv, bf = joined(plate, bolt)
    assert area_volume(bolt[0], bolt[1])[1] > 0
    add("bolt_plate.obj", bv, bf,
        "plate [0,4]^2 x [0,1]; a 16-sided bolt through it, its head on the top face",
        "an assembly: a bolt (shank through a plate, head resting on its top face: a "
        "coplanar contact) and the plate, two closed parts; every pair between them",
        components=2, edges=18 + 192, solid=bolt_solid)
    # The same turned about the axis (1, 2, 3) by about 74 degrees (the quaternion
    # (5, 1, 2, 3)): the rounded coordinates make the coplanar contact near-coplanar.
    # Its solid volume is left out: the winding number cannot be certified there (every
    # ray meets a face within rounding of the near-coplanar contact), so meshfix
    # reports none, and `--assemblies union` keeps the parts with a note.
    rv = rotated(bv, (5, 1, 2, 3))
    add("bolt_plate_rotated.obj", rv, bf,
        "bolt_plate.obj turned by the quaternion (5, 1, 2, 3) / sqrt(39)",
        "bolt_plate.obj turned off-axis (quaternion (5, 1, 2, 3)): the head's contact "
        "with the plate is near-coplanar after rounding (no certified solid volume)",
        components=2, edges=18 + 192, solid="omit")
    # Two boxes touching face to face: [0,2]^3 and [2,3] x [0.5,1.5]^2, the small one's
    # x = 2 face inside the large one's. Union 8 + 1 = 9.
    tv, tf = joined(box_mesh((0.0, 0.0, 0.0), (2.0, 2.0, 2.0)),
                    box_mesh((2.0, 0.5, 0.5), (3.0, 1.5, 1.5)))
    add("touching_boxes.off", tv, tf,
        "boxes [0,2]^3 and [2,3] x [0.5,1.5]^2, touching face to face at x = 2",
        "an assembly: two boxes touching face to face (a coplanar contact, no overlap "
        "of volume): signed and solid 9",
        components=2, edges=36, solid=9)
    # A mixed assembly: the dented box (intersecting itself) with a bar
    # [-1,3] x [0.75,1.25] x [0.25,0.75] through it. The dented box flows; the bar,
    # which meets only the box, is held where it is.
    mv, mf = joined((dv, dt), box_mesh((-1.0, 0.75, 0.25), (3.0, 1.25, 0.75)))
    add("dented_box_bar.off", mv, mf,
        "dented_box.off with the bar [-1,3] x [0.75,1.25] x [0.25,0.75] through it",
        "a mixed assembly: the dented box (intersecting itself) and a bar through it: "
        "the box flows, the bar is held",
        components=2, edges=33 + 18, solid="omit")


# ----------------------------------------------------------------------------------------
# Bad files: each must make the reader fail
# ----------------------------------------------------------------------------------------

BAD_FILES = {}
EXPECTED_BAD = {}


def add_bad(name, data, kind, word, desc):
    assert name not in BAD_FILES
    assert kind in ("parse", "invalid_mesh")
    BAD_FILES[name] = data
    EXPECTED_BAD[name] = {"description": desc, "kind": kind, "message_contains": word}
    DESCRIPTIONS["bad/" + name] = desc


def build_bad():
    for ext in ("obj", "off", "ply", "stl"):
        add_bad("empty." + ext, b"", "parse", "empty", "a zero-byte ." + ext + " file")

    # STL ----------------------------------------------------------------------------------
    full = stl_binary("binary STL cut short", CUBE_V, CUBE_T)
    data = full[:84 + 3 * 50 + 20]
    assert (len(data) - 84) % 50 != 0
    add_bad("truncated_binary.stl", data, "parse", "claims 12 triangles",
            "binary STL whose header claims 12 triangles; the file stops inside the 4th")
    data = (stl_header("binary STL claiming 4000000000 triangles") + struct.pack("<I", 4000000000)
            + stl_facet(CUBE_V, CUBE_T[0]))
    assert len(data) == 134
    add_bad("huge_count_binary.stl", data, "parse", None,
            "binary STL claiming 4 000 000 000 triangles in 134 bytes (must not allocate)")
    t = stl_ascii("cut", CUBE_V, CUBE_T[:2]).decode("ascii")
    cut = t.index("vertex", t.index("facet normal", t.index("endfacet")))
    data = t[:t.index("\n", cut) + 1].encode("ascii")
    assert (len(data) - 84) % 50 != 0
    add_bad("ascii_stl_truncated.stl", data, "parse", None,
            "ASCII STL that ends in the middle of its second facet (no endsolid)")
    data = bytearray(stl_binary("binary STL with a NaN coordinate", CUBE_V, CUBE_T[:2]))
    struct.pack_into("<f", data, 84 + 50 + 12 + 4, float("nan"))  # facet 2, vertex 1, y
    add_bad("nan_coordinate_binary.stl", bytes(data), "invalid_mesh", "nan",
            "binary STL with a NaN vertex coordinate")

    # PLY ----------------------------------------------------------------------------------
    hdr = ply_header("binary_little_endian",
                     [("vertex", 8, ["float x", "float y", "float z"]),
                      ("face", 12, ["list uchar int vertex_indices"])])
    body = b"".join(struct.pack("<3f", *p) for p in CUBE_V)
    body += b"".join(struct.pack("<B3i", 3, *t) for t in CUBE_T)
    add_bad("truncated_binary.ply", hdr + body[:8 * 12 + 5 * 13 + 6], "parse", "truncated",
            "binary PLY (8 vertices, 12 faces) that stops inside the 6th face")
    data = ply_header("ascii", [("vertex", 10 ** 12, ["float x", "float y", "float z"]),
                                ("face", 1, ["list uchar int vertex_indices"])])
    data += b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    add_bad("huge_count.ply", data, "parse", None,
            "ASCII PLY header claiming 10^12 vertices, followed by 3 (must not allocate)")
    data = ply_header("binary_little_endian",
                      [("vertex", 10 ** 12, ["float x", "float y", "float z"]),
                       ("face", 1, ["list uchar int vertex_indices"])])
    data += struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    add_bad("huge_count_binary.ply", data, "parse", None,
            "binary PLY header claiming 10^12 vertices, followed by 36 bytes")
    data = ply_header("binary_middle_endian", [("vertex", 3, ["float x", "float y", "float z"]),
                                               ("face", 1, ["list uchar int vertex_indices"])])
    data += b"\0" * 40
    add_bad("bad_header.ply", data, "parse", None,
            "PLY header with an unknown format (binary_middle_endian)")
    data = b"plx\n" + ply_header("ascii", [("vertex", 3, ["float x", "float y", "float z"]),
                                            ("face", 1, ["list uchar int vertex_indices"])])[4:]
    data += b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    add_bad("bad_magic.ply", data, "parse", None, "first line is 'plx', not 'ply'")
    data = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    data += b"property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    data += b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    add_bad("no_end_header.ply", data, "parse", None, "PLY header without end_header")

    def ascii_ply(verts, faces):
        h = ply_header("ascii", [("vertex", len(verts), ["float x", "float y", "float z"]),
                                 ("face", len(faces), ["list uchar int vertex_indices"])])
        body = [vline(p) for p in verts] + ["%d " % len(f) + " ".join(str(i) for i in f)
                                            for f in faces]
        return h + ("\n".join(body) + "\n").encode("ascii")

    nan_tet = list(TET_V)
    nan_tet[2] = (0.0, float("nan"), 0.0)
    add_bad("nan_coordinate.ply", ascii_ply(nan_tet, TET_T), "invalid_mesh", "nan",
            "ASCII PLY tetrahedron with a 'nan' coordinate")
    add_bad("index_out_of_range.ply", ascii_ply(TET_V, TET_T[:3] + [(1, 2, 4)]),
            "invalid_mesh", "refers to vertex", "ASCII PLY tetrahedron with face index 4 of 4 vertices")
    data = ply_header("ascii", [("vertex", 4, ["float x", "float y", "float z"])])
    data += ("\n".join(vline(p) for p in TET_V) + "\n").encode("ascii")
    add_bad("no_faces.ply", data, "invalid_mesh", "face",
            "PLY point cloud: a vertex element and no face element")

    # OBJ ----------------------------------------------------------------------------------
    nan_obj = obj_text(TET_V, TET_T).replace(b"v 0.0 3.0 0.0", b"v 0.0 nan 0.0")
    assert b"nan" in nan_obj
    add_bad("nan_coordinate.obj", nan_obj, "invalid_mesh", "nan",
            "OBJ tetrahedron with a 'nan' coordinate")
    add_bad("index_out_of_range.obj", obj_text(TET_V, TET_T[:3] + [(1, 2, 4)]),
            "invalid_mesh", "refers to vertex", "OBJ tetrahedron with face index 5 of 4 vertices (1-based)")
    data = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"
    add_bad("negative_index_too_far.obj", data, "invalid_mesh", "refers to vertex",
            "OBJ face with relative index -4 when only 3 vertices precede it")
    data = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"
    add_bad("zero_index.obj", data, "invalid_mesh", "refers to vertex",
            "OBJ face with index 0 (OBJ indices are 1-based; 0 is never valid)")
    data = b"# vertices only\n" + b"".join(b"v " + vline(p).encode() + b"\n" for p in TET_V)
    add_bad("no_faces.obj", data, "invalid_mesh", "face",
            "OBJ with 4 vertices and no faces: nothing to repair")

    # OFF ----------------------------------------------------------------------------------
    inf_off = off_text(TET_V, TET_T).replace(b"\n2.0 0.0 0.0\n", b"\ninf 0.0 0.0\n")
    assert b"inf" in inf_off
    add_bad("inf_coordinate.off", inf_off, "invalid_mesh", None,
            "OFF tetrahedron with an 'inf' coordinate")
    add_bad("index_out_of_range.off", off_text(TET_V, TET_T[:3] + [(1, 2, 7)]),
            "invalid_mesh", "refers to vertex", "OFF tetrahedron with face index 7 of 4 vertices")
    data = b"OFF\n4 10 0\n" + b"".join(vline(p).encode() + b"\n" for p in TET_V)
    data += b"3 0 2 1\n3 0 1 3\n"
    add_bad("off_bad_counts.off", data, "parse", None,
            "OFF header says 10 faces, the file has 2")
    data = b"OFF\n4 4 0\n" + b"".join(vline(p).encode() + b"\n" for p in TET_V)
    data += b"3 0 2 1\n3 0 1 3\n2 0 3\n3 1 2 3\n"
    add_bad("off_face_too_few.off", data, "invalid_mesh", "face",
            "OFF face line with only 2 vertices")
    data = b"OFF\n1000000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    add_bad("huge_count.off", data, "parse", None,
            "OFF header claiming 10^12 vertices, followed by 3 (must not allocate)")

    # Garbage: deterministic pseudo-random bytes; 2000 bytes is never 84 + 50 n.
    # The seeds are fixed; each file is checked to be no valid file by accident: not UTF-8
    # (so not a text mesh), no 'solid'/'ply'/'OFF' start, no OBJ 'v'/'f' line start.
    for k, ext in enumerate(("obj", "off", "ply", "stl"), start=1):
        seed = (0x9E3779B9 * k) & 0xFFFFFFFF
        g = lcg_bytes(2000, seed)
        assert not g[:5].lower().startswith((b"solid", b"ply", b"off"))
        assert not any(g.startswith(p) or (b"\n" + p) in g for p in (b"v ", b"f ", b"v\t"))
        try:
            g.decode("utf-8")
            raise AssertionError("garbage is valid UTF-8")
        except UnicodeDecodeError:
            pass
        add_bad("garbage." + ext, g, "parse", None,
                "2000 pseudo-random bytes (fixed LCG seed %#x) named ." % seed + ext)


# ----------------------------------------------------------------------------------------
# Independent re-reader and statistics (for --check)
# ----------------------------------------------------------------------------------------

def read_obj(data):
    V, F = [], []
    for line in data.decode("ascii").splitlines():
        tok = line.split("#")[0].split()
        if not tok:
            continue
        if tok[0] == "v":
            V.append(tuple(float(x) for x in tok[1:4]))
        elif tok[0] == "f":
            idx = []
            for t in tok[1:]:
                i = int(t.split("/")[0])
                idx.append(i - 1 if i > 0 else len(V) + i)
            F.extend(fan(idx))
    return V, F


def read_off(data):
    toks = []
    for line in data.decode("ascii").splitlines():
        toks.append(line.split("#")[0].split())
    toks = [t for t in toks if t]
    assert toks[0] == ["OFF"]
    nv, nf = int(toks[1][0]), int(toks[1][1])
    V = [tuple(float(x) for x in t[:3]) for t in toks[2:2 + nv]]
    F = []
    for t in toks[2 + nv:2 + nv + nf]:
        n = int(t[0])
        F.extend(fan([int(x) for x in t[1:1 + n]]))
    return V, F


PLY_TYPES = {"char": "b", "int8": "b", "uchar": "B", "uint8": "B", "short": "h",
             "int16": "h", "ushort": "H", "uint16": "H", "int": "i", "int32": "i",
             "uint": "I", "uint32": "I", "float": "f", "float32": "f", "double": "d",
             "float64": "d"}


def read_ply(data):
    end = data.index(b"end_header\n") + len(b"end_header\n")
    lines = data[:end].decode("ascii").splitlines()
    assert lines[0] == "ply"
    form = lines[1].split()[1]
    elements = []
    for ln in lines[2:]:
        t = ln.split()
        if t[0] == "element":
            elements.append((t[1], int(t[2]), []))
        elif t[0] == "property":
            elements[-1][2].append(t[1:])
    rows = {}
    if form == "ascii":
        toks = data[end:].decode("ascii").split()
        pos = 0
        for name, count, props in elements:
            out = []
            for _ in range(count):
                row = {}
                for p in props:
                    if p[0] == "list":
                        n = int(toks[pos]); pos += 1
                        row[p[3]] = [int(x) for x in toks[pos:pos + n]]; pos += n
                    else:
                        row[p[1]] = float(toks[pos]); pos += 1
                out.append(row)
            rows[name] = out
    else:
        bo = "<" if form == "binary_little_endian" else ">"
        pos = end
        for name, count, props in elements:
            out = []
            for _ in range(count):
                row = {}
                for p in props:
                    if p[0] == "list":
                        (n,) = struct.unpack_from(bo + PLY_TYPES[p[1]], data, pos)
                        pos += struct.calcsize(PLY_TYPES[p[1]])
                        f = bo + "%d" % n + PLY_TYPES[p[2]]
                        row[p[3]] = list(struct.unpack_from(f, data, pos))
                        pos += struct.calcsize(f)
                    else:
                        f = bo + PLY_TYPES[p[0]]
                        (row[p[1]],) = struct.unpack_from(f, data, pos)
                        pos += struct.calcsize(f)
                out.append(row)
            rows[name] = out
        assert pos == len(data), "trailing bytes"
    V = [(r["x"], r["y"], r["z"]) for r in rows["vertex"]]
    F = []
    for r in rows["face"]:
        F.extend(fan(r.get("vertex_indices", r.get("vertex_index"))))
    return V, F


def read_stl(data):
    if len(data) >= 84 and 84 + 50 * struct.unpack_from("<I", data, 80)[0] == len(data):
        n = struct.unpack_from("<I", data, 80)[0]
        V = []
        for k in range(n):
            f = struct.unpack_from("<12f", data, 84 + 50 * k)
            V += [f[3:6], f[6:9], f[9:12]]
    else:
        V = [tuple(float(x) for x in ln.split()[1:4])
             for ln in data.decode("ascii").splitlines() if ln.split()[:1] == ["vertex"]]
    return V, [(3 * k, 3 * k + 1, 3 * k + 2) for k in range(len(V) // 3)]


def compute_stats(V, F):
    key = lambda p: tuple(c + 0.0 for c in p)  # -0.0 + 0.0 == +0.0
    welded = {}
    wmap = [welded.setdefault(key(p), len(welded)) for p in V]
    faces = [tuple(wmap[i] for i in f) for f in F]
    used = sorted({i for f in faces for i in f})
    pos = {w: p for p, w in welded.items()}
    edges = {}
    for fi, (a, b, c) in enumerate(faces):
        for u, v in ((a, b), (b, c), (c, a)):
            edges.setdefault((min(u, v), max(u, v)), []).append((fi, u < v))
    bnd = [e for e, l in edges.items() if len(l) == 1]
    nme = [e for e, l in edges.items() if len(l) > 2]
    inc = [e for e, l in edges.items() if len(l) == 2 and l[0][1] == l[1][1]]
    parent = list(range(len(faces)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for l in edges.values():
        for fi, _ in l[1:]:
            parent[find(fi)] = find(l[0][0])
    comps = len({find(i) for i in range(len(faces))})
    # boundary loops: connected components of the boundary-edge graph
    bp = {}

    def bfind(x):
        while bp.setdefault(x, x) != x:
            x = bp[x]
        return x

    for u, v in bnd:
        bp[bfind(u)] = bfind(v)
    loops = len({bfind(u) for e in bnd for u in e})
    # non-manifold vertices
    nmv = {u for e in nme for u in e}
    for v in used:
        vf = [fi for fi, f in enumerate(faces) if v in f]
        fp = {fi: fi for fi in vf}

        def ff(x):
            while fp[x] != x:
                x = fp[x]
            return x

        for e, l in edges.items():
            if v in e:
                for fi, _ in l[1:]:
                    fp[ff(fi)] = ff(l[0][0])
        if len({ff(fi) for fi in vf}) > 1:
            nmv.add(v)
    area = 0.0
    vol = 0.0
    degen = 0
    for a, b, c in faces:
        A, B, C = pos[a], pos[b], pos[c]
        u = [B[i] - A[i] for i in range(3)]
        w = [C[i] - A[i] for i in range(3)]
        n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        ln = math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
        area += 0.5 * ln
        degen += ln == 0.0
        vol += (A[0] * (B[1] * C[2] - B[2] * C[1]) - A[1] * (B[0] * C[2] - B[2] * C[0])
                + A[2] * (B[0] * C[1] - B[1] * C[0])) / 6.0
    seen = set()
    dup = 0
    for f in faces:
        s = tuple(sorted(f))
        dup += s in seen
        seen.add(s)
    euler = len(used) - len(edges) + len(faces)
    closed = not bnd
    manifold = not nme and not nmv
    return {
        "file_vertices": len(V), "vertices": len(used), "faces": len(faces),
        "duplicate_vertices": len(V) - len(welded),
        "unreferenced_vertices": len(welded) - len(used), "degenerate_faces": degen,
        "duplicate_faces": dup, "edges": len(edges), "boundary_edges": len(bnd),
        "boundary_loops": loops, "non_manifold_edges": len(nme),
        "non_manifold_vertices": len(nmv), "inconsistent_edges": len(inc),
        "components": comps, "euler_characteristic": euler,
        "genus": (2 * comps - euler) // 2 if closed and manifold else None,
        "closed": closed, "manifold": manifold, "oriented": not inc, "area": area,
        "signed_volume": vol,
        "bbox": {"min": [min(pos[v][i] for v in used) for i in range(3)],
                 "max": [max(pos[v][i] for v in used) for i in range(3)]},
    }


READERS = {"obj": read_obj, "off": read_off, "ply": read_ply, "stl": read_stl}


def check():
    bad = 0
    for name, data in MESH_FILES.items():
        got = compute_stats(*READERS[name.rsplit(".", 1)[1].lower()](data))
        exp = EXPECTED_MESHES[name]
        for k, g in got.items():
            e = exp[k]
            if e is None and k == "boundary_loops":
                continue  # left open on purpose (see the mesh's comment)
            if isinstance(e, float):
                ok = abs(g - e) <= 1e-12 * max(1.0, abs(e))
            elif isinstance(e, dict):
                ok = all(abs(a - b) <= 1e-12 for s in ("min", "max")
                         for a, b in zip(e[s], g[s]))
            else:
                ok = g == e
            if not ok:
                bad += 1
                print("MISMATCH %s %s: expected %r, recomputed %r" % (name, k, e, g))
    print("check: %d meshes, %d mismatches" % (len(MESH_FILES), bad))
    return bad == 0


# ----------------------------------------------------------------------------------------
# Output
# ----------------------------------------------------------------------------------------

README_HEAD = """\
# meshfix test fixtures

Everything in `meshes/`, `bad/`, `expected.json` and this README is generated by
`scripts/make_fixtures.py` (Python 3 standard library only, deterministic: the same bytes
on every run). The generated files are committed. They are original, synthetic data and are
dedicated to the public domain (CC0 1.0). `predicates/` is maintained separately;
`scenes/` (glTF, GLB and 3MF scenes) is generated by `scripts/make_gltf_fixtures.py`
and `scripts/make_3mf_fixtures.py` and described in `scenes/README.md`.

Regenerate (from the repository root):

    python3 scripts/make_fixtures.py            # rewrites meshes/, bad/, expected.json, README.md
    python3 scripts/make_fixtures.py --check    # also cross-checks expected.json (see below)

## expected.json

- `meshes.<file>`: hand-derived `MeshStats` of every valid mesh (DESIGN.md definitions):
  `file_vertices` (as stored in the file; STL: 3 per facet), `vertices` (welded, referenced),
  `faces` (after fan triangulation, degenerate and duplicate faces included), the counts,
  `euler_characteristic`, `genus`, `closed`, `manifold`, `oriented`, `area`,
  `signed_volume` (divergence sum about the origin), `bbox` (of the referenced vertices),
  `self_intersecting`, and `solid_volume` where it is certain (`null` = not defined: an
  open mesh). A key left out, or `boundary_loops: null`, means "not pinned down here".
- Coordinates are small integers, halves and quarters: areas and volumes are exact in
  binary floating point except the octahedron's area (4*sqrt(3)) and volume (4/3) and the
  open box's signed volume (2/3). Compare floats with a relative tolerance of about 1e-12
  anyway (summation order).
- `bad.<file>`: `kind` (`parse` | `invalid_mesh`) and `message_contains`, a lowercase
  word or phrase the error message should contain after its leading `<path>: `
  (compare case-insensitively), or `null` where only the failure itself is pinned down.
- `--check` re-reads the written files with a small independent reader in the script and
  recomputes the topology, area and volume; it is a cross-check of the hand values, not
  their source (self-intersection and solid volume are not recomputed).

## Files

"""


def write_all():
    os.makedirs(MESHES, exist_ok=True)
    os.makedirs(BAD, exist_ok=True)
    for d, files in ((MESHES, MESH_FILES), (BAD, BAD_FILES)):
        for old in sorted(os.listdir(d)):
            if old not in files and os.path.isfile(os.path.join(d, old)):
                os.remove(os.path.join(d, old))
        for name in sorted(files):
            with open(os.path.join(d, name), "wb") as f:
                f.write(files[name])
    expected = {
        "schema": 1,
        "generator": "scripts/make_fixtures.py",
        "conventions": [
            "meshes: hand-derived MeshStats per DESIGN.md; faces counted after fan "
            "triangulation, degenerate and duplicate faces included; bbox of referenced "
            "vertices; signed_volume about the origin",
            "a key left out (solid_volume, self_intersecting) or boundary_loops null: not "
            "pinned down by this fixture; solid_volume null: undefined (open mesh)",
            "floats: compare with relative tolerance ~1e-12",
            "bad: kind is parse|invalid_mesh; message_contains is a word or phrase matched "
            "case-insensitively in the message after its leading '<path>: ', "
            "null = only the failure and its kind are pinned down",
        ],
        "meshes": {k: EXPECTED_MESHES[k] for k in sorted(EXPECTED_MESHES)},
        "bad": {k: EXPECTED_BAD[k] for k in sorted(EXPECTED_BAD)},
    }
    with open(os.path.join(FIX, "expected.json"), "w", newline="\n") as f:
        f.write(json.dumps(expected, indent=2) + "\n")
    lines = [README_HEAD]
    for sect, title in (("meshes/", "Valid meshes (`meshes/`)"),
                        ("bad/", "Files every reader must reject (`bad/`)")):
        lines.append("### %s\n\n" % title)
        for k in sorted(p for p in DESCRIPTIONS if p.startswith(sect)):
            lines.append("- `%s`: %s\n" % (k, DESCRIPTIONS[k]))
        lines.append("\n")
    with open(os.path.join(FIX, "README.md"), "w", newline="\n") as f:
        f.write("".join(lines).rstrip("\n") + "\n")


def main():
    build_meshes()
    build_bad()
    write_all()
    total = sum(len(b) for b in MESH_FILES.values()) + sum(len(b) for b in BAD_FILES.values())
    print("wrote %d meshes, %d bad files, %d bytes" % (len(MESH_FILES), len(BAD_FILES), total))
    if "--check" in sys.argv[1:]:
        if not check():
            sys.exit(1)


if __name__ == "__main__":
    main()
