#!/usr/bin/env python3
"""Writes the 3MF fixtures under fixtures/scenes/ (good) and fixtures/scenes/bad/.

Python 3 standard library only, deterministic bytes: every zip entry has the same
fixed timestamp and attributes, entries are written in a fixed order. Run from the
repository root:

    python3 scripts/make_3mf_fixtures.py

The expected values (object names, face counts, transformed coordinates, error
kinds) are checked by the tests of src/io/threemf.rs; fixtures/scenes/README-3mf.md lists
them in words.
"""

import os
import zipfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "fixtures", "scenes")
BAD = os.path.join(ROOT, "bad")

CORE = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
PROD = "http://schemas.microsoft.com/3dmanufacturing/production/2015/06"
MODEL_REL = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"
STAMP = (1980, 1, 1, 0, 0, 0)

CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" '
    'ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    '<Default Extension="model" '
    'ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>'
    "</Types>\n"
)


def rels(target="/3D/3dmodel.model"):
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
        f'<Relationship Target="{target}" Id="rel0" Type="{MODEL_REL}"/>'
        "</Relationships>\n"
    )


def mesh(vertices, triangles):
    vs = "".join(f'<vertex x="{x}" y="{y}" z="{z}"/>' for x, y, z in vertices)
    ts = "".join(f'<triangle v1="{a}" v2="{b}" v3="{c}"/>' for a, b, c in triangles)
    return f"<mesh><vertices>{vs}</vertices><triangles>{ts}</triangles></mesh>"


def box(x, y, z):
    """The box [0,x]x[0,y]x[0,z]: 8 vertices, 12 outward (counter-clockwise) triangles."""
    v = [(0, 0, 0), (x, 0, 0), (x, y, 0), (0, y, 0), (0, 0, z), (x, 0, z), (x, y, z), (0, y, z)]
    t = [
        (0, 2, 1), (0, 3, 2),  # bottom (z = 0), facing -z
        (4, 5, 6), (4, 6, 7),  # top
        (0, 1, 5), (0, 5, 4),  # y = 0
        (1, 2, 6), (1, 6, 5),  # x = max
        (2, 3, 7), (2, 7, 6),  # y = max
        (3, 0, 4), (3, 4, 7),  # x = 0
    ]
    return mesh(v, t)


TETRA_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TETRA_T = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def model(resources, build, attrs=""):
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{CORE}"{attrs}>'
        f"<resources>{resources}</resources><build>{build}</build></model>\n"
    )


def write_zip(path, entries, method=zipfile.ZIP_DEFLATED):
    """`entries`: (name, str or bytes) in order, each deflated with fixed metadata."""
    with zipfile.ZipFile(path, "w") as z:
        for name, data in entries:
            info = zipfile.ZipInfo(name, date_time=STAMP)
            info.compress_type = method
            info.create_system = 0
            info.external_attr = 0
            if isinstance(data, str):
                data = data.encode("utf-8")
            z.writestr(info, data, compress_type=method, compresslevel=9)


def package(path, model_xml, extra=(), rels_xml=None):
    entries = [
        ("[Content_Types].xml", CONTENT_TYPES),
        ("_rels/.rels", rels_xml if rels_xml is not None else rels()),
    ]
    if model_xml is not None:
        entries.append(("3D/3dmodel.model", model_xml))
    entries.extend(extra)
    write_zip(path, entries)


def main():
    os.makedirs(BAD, exist_ok=True)
    readme = []

    def good(name, text, *args, **kw):
        package(os.path.join(ROOT, name), *args, **kw)
        readme.append(f"- `{name}`: {text}")

    def bad(name, text, *args, **kw):
        package(os.path.join(BAD, name), *args, **kw)
        readme.append(f"- `bad/{name}`: {text}")

    # Two build items: a mesh object and a components object (with transforms).
    good(
        "two_parts.3mf",
        "two build items. `Base`: object 1, the box [0,4]x[0,4]x[0,1] (8 vertices, 12 "
        "triangles). `Peg`: object 3, components holding object 2 (the unit cube, no name) "
        "with transform `1 0 0 0 1 0 0 0 2 1.5 1.5 0` (z scaled by 2, moved by (1.5,1.5,0)), "
        "its item moved by (0,0,1): the box [1.5,2.5]x[1.5,2.5]x[1,3], 12 triangles; "
        "vertex 0 at (1.5,1.5,1), vertex 6 at (2.5,2.5,3)",
        model(
            f'<object id="1" type="model" name="Base">{box(4, 4, 1)}</object>'
            f'<object id="2" type="model">{box(1, 1, 1)}</object>'
            '<object id="3" type="model" name="Peg"><components>'
            '<component objectid="2" transform="1 0 0 0 1 0 0 0 2 1.5 1.5 0"/>'
            "</components></object>",
            '<item objectid="1"/><item objectid="3" transform="1 0 0 0 1 0 0 0 1 0 0 1"/>',
        ),
    )
    # A non-symmetric box rotated by 90 degrees about z and translated.
    good(
        "rotated_box.3mf",
        "one item, named from its `partnumber` `Box-7`: the box [0,2]x[0,1]x[0,1] with the "
        "item transform `0 1 0 -1 0 0 0 0 1 10 20 30` (row vectors: (x,y,z) -> "
        "(10-y, 20+x, 30+z)); vertex 6 (2,1,1) lands at (9,22,31) (the transposed, "
        "column-vector reading would give (11,18,31)); unit inch, kept as given",
        model(
            f'<object id="5" type="model">{box(2, 1, 1)}</object>',
            '<item objectid="5" partnumber="Box-7" transform="0 1 0 -1 0 0 0 0 1 10 20 30"/>',
        ).replace('unit="millimeter"', 'unit="inch"'),
    )
    # Production extension: a build item in another model part of the package.
    good(
        "production_path.3mf",
        "production extension (`requiredextensions=\"p\"`): item 1 is object 1 of the root "
        "part (a tetrahedron `Tet`), item 2 is object 1 of `/3D/Objects/peg.model` "
        "(`p:path`, the unit cube `Peg`) moved by (5,0,0)",
        model(
            f'<object id="1" type="model" name="Tet">{mesh(TETRA_V, TETRA_T)}</object>',
            '<item objectid="1"/>'
            '<item objectid="1" p:path="/3D/Objects/peg.model" '
            'transform="1 0 0 0 1 0 0 0 1 5 0 0"/>',
            f' xmlns:p="{PROD}" requiredextensions="p"',
        ),
        extra=[
            (
                "3D/Objects/peg.model",
                model(f'<object id="1" type="model" name="Peg">{box(1, 1, 1)}</object>', ""),
            )
        ],
    )

    # Bad files.
    with open(os.path.join(BAD, "not_a_zip.3mf"), "wb") as f:
        f.write(b"solid not a zip\nthis is text, not a 3MF package\n")
    readme.append("- `bad/not_a_zip.3mf`: text, not a zip (parse)")
    with open(os.path.join(ROOT, "two_parts.3mf"), "rb") as f:
        whole = f.read()
    with open(os.path.join(BAD, "truncated.3mf"), "wb") as f:
        f.write(whole[: len(whole) // 2])
    readme.append("- `bad/truncated.3mf`: the first half of two_parts.3mf (parse)")
    bad(
        "missing_model.3mf",
        "the relationship names /3D/3dmodel.model, which the zip lacks (parse: 'missing')",
        None,
        extra=[("3D/other.model", model("", ""))],
    )
    bad(
        "index_out_of_range.3mf",
        "tetrahedron whose triangle 3 has v3=4 of 4 vertices (invalid_mesh: 'triangle 3')",
        model(
            f'<object id="1" type="model">{mesh(TETRA_V, TETRA_T[:3] + [(1, 2, 4)])}</object>',
            '<item objectid="1"/>',
        ),
    )
    bad(
        "component_cycle.3mf",
        "object 1 holds object 2, which holds object 1 (invalid_mesh: 'cycle')",
        model(
            '<object id="1" type="model"><components><component objectid="2"/></components>'
            '</object><object id="2" type="model"><components><component objectid="1"/>'
            "</components></object>",
            '<item objectid="1"/>',
        ),
    )
    bad(
        "unknown_objectid.3mf",
        "build item objectid 9 names no object (invalid_mesh: 'names no object')",
        model(
            f'<object id="1" type="model">{mesh(TETRA_V, TETRA_T)}</object>',
            '<item objectid="9"/>',
        ),
    )
    bad(
        "nan_coordinate.3mf",
        "a vertex with x=\"NaN\" (invalid_mesh: 'non-finite')",
        model(
            f'<object id="1" type="model">'
            f'{mesh([("NaN", 0, 0)] + TETRA_V[1:], TETRA_T)}</object>',
            '<item objectid="1"/>',
        ),
    )
    bad(
        "doctype_entities.3mf",
        "a model part with a DOCTYPE declaring nested entities (a 'billion laughs') used "
        "in a name (parse: 'DOCTYPE'; nothing is expanded)",
        '<?xml version="1.0"?>\n<!DOCTYPE model [<!ENTITY a "aaaaaaaaaa">'
        '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;">'
        '<!ENTITY ext SYSTEM "file:///etc/passwd">]>\n'
        + model(
            f'<object id="1" type="model" name="&c;&ext;">{mesh(TETRA_V, TETRA_T)}</object>',
            '<item objectid="1"/>',
        ).split("\n", 1)[1],
    )
    # 40 MiB of zeros deflate to about 40 kB (ratio ~1000:1): above the 32 MiB floor
    # and above 100 x the compressed size, so it fails under the real limits.
    bad(
        "zip_bomb.3mf",
        "the model part is 40 MiB of zeros deflated to ~40 kB (parse: 'expands to more "
        "than'); must fail before the XML is parsed",
        bytes(40 << 20),
    )

    with open(os.path.join(ROOT, "README-3mf.md"), "w", encoding="utf-8") as f:
        f.write(
            "# 3MF scene fixtures\n\n"
            "Generated by `scripts/make_3mf_fixtures.py` (Python 3 standard library, "
            "deterministic). Original synthetic data, dedicated to the public domain "
            "(CC0 1.0). Checked by the tests in `src/io/threemf.rs`.\n\n"
            + "\n".join(readme)
            + "\n"
        )


if __name__ == "__main__":
    main()
