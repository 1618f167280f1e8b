#!/usr/bin/env python3
"""Generate the glTF 2.0 scene fixtures: fixtures/scenes/ (valid scenes),
fixtures/scenes/bad/ (files the reader must refuse), fixtures/scenes/expected.json and
fixtures/scenes/README.md.

Python 3 standard library only; deterministic (the same bytes on every run and platform).
Run from anywhere:

    python3 scripts/make_gltf_fixtures.py

The files are original, synthetic data, dedicated to the public domain (CC0 1.0).
src/io/gltf.rs (test `fixtures_read_as_expected`) reads them and checks expected.json.
"""

import base64
import json
import os
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "fixtures", "scenes")
BAD = os.path.join(SCENES, "bad")

# Unit cube [0,1]^3, 12 triangles counter-clockwise seen from outside.
CUBE_V = [
    (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0),
    (0.0, 0.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 1.0), (0.0, 1.0, 1.0),
]
CUBE_F = [
    0, 3, 2, 0, 2, 1,  # bottom z=0
    4, 5, 6, 4, 6, 7,  # top z=1
    0, 1, 5, 0, 5, 4,  # front y=0
    2, 3, 7, 2, 7, 6,  # back y=1
    0, 4, 7, 0, 7, 3,  # left x=0
    1, 2, 6, 1, 6, 5,  # right x=1
]


class Doc:
    """A glTF document with one binary buffer, built view by view."""

    def __init__(self):
        self.bin = bytearray()
        self.views = []
        self.accessors = []

    def view(self, data):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.views.append({"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)})
        self.bin += data
        return len(self.views) - 1

    def accessor(self, acc):
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def positions(self, pts):
        data = b"".join(struct.pack("<3f", *p) for p in pts)
        bv = self.view(data)
        lo = [min(p[k] for p in pts) for k in range(3)]
        hi = [max(p[k] for p in pts) for k in range(3)]
        return self.accessor({"bufferView": bv, "componentType": 5126, "count": len(pts),
                              "type": "VEC3", "min": lo, "max": hi})

    def indices(self, idx):
        bv = self.view(struct.pack("<%dH" % len(idx), *idx))
        return self.accessor({"bufferView": bv, "componentType": 5123, "count": len(idx),
                              "type": "SCALAR"})

    def cube(self):
        return {"attributes": {"POSITION": self.positions(CUBE_V)},
                "indices": self.indices(CUBE_F)}

    def json(self, rest, uri=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        buf = {"byteLength": len(self.bin)}
        if uri is not None:
            buf["uri"] = uri
        doc = {"asset": {"version": "2.0", "generator": "meshfix make_gltf_fixtures.py"}}
        doc.update(rest)
        doc["buffers"] = [buf]
        doc["bufferViews"] = self.views
        doc["accessors"] = self.accessors
        return doc

    def data_uri(self):
        return "data:application/octet-stream;base64," + base64.b64encode(
            bytes(self.bin)).decode("ascii")


def dumps(doc):
    return (json.dumps(doc, indent=1) + "\n").encode("utf-8")


def glb(doc, bin_data):
    j = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    j += b" " * (-len(j) % 4)
    b = bytes(bin_data) + b"\0" * (-len(bin_data) % 4)
    total = 12 + 8 + len(j) + (8 + len(b) if b else 0)
    out = b"glTF" + struct.pack("<II", 2, total)
    out += struct.pack("<I", len(j)) + b"JSON" + j
    if b:
        out += struct.pack("<I", len(b)) + b"BIN\0" + b
    return out


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def cube_scene(name="Box"):
    d = Doc()
    prim = d.cube()
    return d, {"meshes": [{"name": name, "primitives": [prim]}], "nodes": [{"mesh": 0}],
               "scenes": [{"nodes": [0]}], "scene": 0}


def main():
    good = {}   # file -> description
    bad = {}    # file -> (kind, message_contains, description)

    # --- valid scenes --------------------------------------------------------------
    d = Doc()
    prim = d.cube()
    two = {"meshes": [{"name": "Box", "primitives": [prim]}],
           "nodes": [{"name": "Body", "mesh": 0},
                     {"name": "Lid", "mesh": 0, "translation": [0.0, 2.0, 0.0]}],
           "scenes": [{"nodes": [0, 1]}], "scene": 0}
    two_glb = glb(d.json(two), d.bin)
    write(os.path.join(SCENES, "two_boxes.glb"), two_glb)
    good["two_boxes.glb"] = ("two nodes 'Body' and 'Lid' instancing one unit-cube mesh; "
                             "Lid translated by (0, 2, 0): 2 objects, 12 faces and "
                             "volume 1 each")

    d, rest = cube_scene()
    write(os.path.join(SCENES, "box_external.bin"), bytes(d.bin))
    write(os.path.join(SCENES, "box_external.gltf"), dumps(d.json(rest, "box_external.bin")))
    good["box_external.gltf"] = ("unit cube whose buffer is the external file "
                                 "box_external.bin (read only beside the .gltf)")

    d = Doc()
    strip_p = d.positions([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)])
    fan_p = d.positions([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (-1, 1, 0)])
    rest = {"meshes": [{"name": "Strip", "primitives": [{"attributes": {"POSITION": strip_p},
                                                         "mode": 5}]},
                       {"name": "Fan", "primitives": [
                           {"attributes": {"POSITION": fan_p}, "mode": 6},
                           {"attributes": {"POSITION": fan_p}, "mode": 3}]}],
            "nodes": [{"mesh": 0}, {"mesh": 1}]}
    write(os.path.join(SCENES, "strip_fan.gltf"), dumps(d.json(rest, d.data_uri())))
    good["strip_fan.gltf"] = ("data-URI buffer, no scenes (every root node): a triangle "
                              "strip of 4 vertices (2 faces) and a fan of 5 (3 faces) "
                              "plus a line-strip primitive that is skipped")

    d = Doc()
    prim = d.cube()
    si = d.view(struct.pack("<H", 6))
    sv = d.view(struct.pack("<3f", 1.0, 1.0, 2.0))
    d.accessors[prim["attributes"]["POSITION"]]["sparse"] = {
        "count": 1, "indices": {"bufferView": si, "componentType": 5123},
        "values": {"bufferView": sv}}
    rest = {"meshes": [{"name": "Peak", "primitives": [prim]}], "nodes": [{"mesh": 0}]}
    write(os.path.join(SCENES, "sparse.gltf"), dumps(d.json(rest, d.data_uri())))
    good["sparse.gltf"] = ("unit cube whose vertex 6 is moved to (1, 1, 2) by a sparse "
                           "accessor substitution")

    # --- bad files ------------------------------------------------------------------
    write(os.path.join(BAD, "truncated.glb"), two_glb[:len(two_glb) - 100])
    bad["truncated.glb"] = ("parse", "truncated", "two_boxes.glb without its last 100 bytes")

    b = bytearray(two_glb)
    b[12:16] = struct.pack("<I", len(two_glb))
    write(os.path.join(BAD, "bad_chunk_length.glb"), bytes(b))
    bad["bad_chunk_length.glb"] = ("parse", "runs past the end",
                                   "JSON chunk length larger than the file")

    d, rest = cube_scene()
    d.accessors[0]["count"] = 9
    write(os.path.join(BAD, "accessor_overrun.gltf"), dumps(d.json(rest, d.data_uri())))
    bad["accessor_overrun.gltf"] = ("parse", "overrun",
                                    "POSITION count 9 in a buffer view of 8 vertices")

    d = Doc()
    p = d.positions(CUBE_V)
    i = d.indices(CUBE_F[:-1] + [8])
    rest = {"meshes": [{"name": "Body", "primitives": [{"attributes": {"POSITION": p},
                                                        "indices": i}]}],
            "nodes": [{"mesh": 0}]}
    write(os.path.join(BAD, "index_out_of_range.gltf"), dumps(d.json(rest, d.data_uri())))
    bad["index_out_of_range.gltf"] = ("invalid_mesh", "out of range",
                                      "index 8 with 8 positions (mesh 0 (Body) primitive 0)")

    d, rest = cube_scene()
    rest["nodes"] = [{"mesh": 0, "children": [1]}, {"children": [2]}, {"children": [0]}]
    rest["scenes"] = [{"nodes": [0]}]
    write(os.path.join(BAD, "node_cycle.gltf"), dumps(d.json(rest, d.data_uri())))
    bad["node_cycle.gltf"] = ("parse", "cycle", "nodes 0 -> 1 -> 2 -> 0")

    d, rest = cube_scene()
    rest["nodes"] = [{"children": [2]}, {"children": [2]}, {"mesh": 0}]
    rest["scenes"] = [{"nodes": [0, 1]}]
    write(os.path.join(BAD, "two_parents.gltf"), dumps(d.json(rest, d.data_uri())))
    bad["two_parents.gltf"] = ("parse", "two parents", "node 2 is a child of nodes 0 and 1")

    d, rest = cube_scene()
    write(os.path.join(BAD, "uri_escape.gltf"), dumps(d.json(rest, "../box_external.bin")))
    bad["uri_escape.gltf"] = ("parse", "'..'",
                              "buffer uri ../box_external.bin: the file exists, but outside "
                              "the folder")

    d, rest = cube_scene()
    write(os.path.join(BAD, "absolute_uri.gltf"), dumps(d.json(rest, "/etc/passwd")))
    bad["absolute_uri.gltf"] = ("parse", "absolute", "buffer uri /etc/passwd")

    d, rest = cube_scene()
    write(os.path.join(BAD, "short.bin"), bytes(d.bin[:64]))
    doc = d.json(rest, "short.bin")
    write(os.path.join(BAD, "bytelength_too_large.gltf"), dumps(doc))
    bad["bytelength_too_large.gltf"] = ("parse", "the file has only",
                                        "byteLength %d, short.bin has 64 bytes"
                                        % len(d.bin))

    d, rest = cube_scene()
    d.accessors[1]["count"] = 4_000_000_000
    write(os.path.join(BAD, "huge_count.glb"), glb(d.json(rest), d.bin))
    bad["huge_count.glb"] = ("parse", "overrun",
                             "index accessor count 4000000000 in a 72-byte buffer view")

    d, rest = cube_scene()
    rest["meshes"][0]["primitives"][0]["mode"] = 1
    write(os.path.join(BAD, "no_triangles.gltf"), dumps(d.json(rest, d.data_uri())))
    bad["no_triangles.gltf"] = ("invalid_mesh", "no triangles", "only a lines primitive")

    # --- expected.json and README ----------------------------------------------------
    expected = {"bad": {k: {"kind": v[0], "message_contains": v[1]}
                        for k, v in sorted(bad.items())}}
    write(os.path.join(SCENES, "expected.json"),
          (json.dumps(expected, indent=2, sort_keys=True) + "\n").encode("utf-8"))
    lines = [
        "# Scene fixtures (glTF, GLB, 3MF)",
        "",
        "The glTF and GLB files, `expected.json` and this README are generated by",
        "`scripts/make_gltf_fixtures.py`; the 3MF files and `README-3mf.md`, which lists",
        "them, by `scripts/make_3mf_fixtures.py` (Python 3 standard library only,",
        "deterministic). Original synthetic data, CC0 1.0. Regenerate from the repository",
        "root: `python3 scripts/make_gltf_fixtures.py && python3 scripts/make_3mf_fixtures.py`.",
        "",
        "`expected.json`: for each file in `bad/`, the error `kind` and a phrase the message",
        "contains. Read by the test `io::gltf::tests::fixtures_read_as_expected`.",
        "",
        "## Valid scenes",
        "",
    ]
    lines += ["- `%s`: %s" % (k, v) for k, v in good.items()]
    lines += ["", "## Refused (`bad/`)", ""]
    lines += ["- `bad/%s` (%s, \"%s\"): %s" % (k, v[0], v[1], v[2]) for k, v in bad.items()]
    lines += ["- `bad/short.bin`: the 64-byte buffer of `bytelength_too_large.gltf`", ""]
    write(os.path.join(SCENES, "README.md"), "\n".join(lines).encode("utf-8"))


if __name__ == "__main__":
    main()
