"""The visual geometry of a URDF, for :func:`closedchain.view`: per link its ``<visual>``
elements (box, cylinder, sphere, or a mesh file: STL, OBJ, DAE), each with its origin in the
link frame and its colour.

Mesh files are looked for next to the URDF (``package://pkg/rest`` and relative names are tried
under the URDF's folder and its parents); one that is not found, or cannot be read, is left
out and named in :attr:`UrdfVisuals.notes`, which the page shows.
"""

from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

__all__ = ["Visual", "UrdfVisuals", "urdf_visuals", "read_mesh"]

#: Colour of a visual without a material (Foxglove's and RViz's default grey-ish).
DEFAULT_RGBA = (0.75, 0.75, 0.78, 1.0)


@dataclass
class Visual:
    """One ``<visual>``: ``kind`` is ``box`` (``size`` (3,)), ``cylinder`` (``size`` =
    (radius, length), along the z axis), ``sphere`` (``size`` = (radius,)) or ``mesh``
    (``mesh``: the triangles' vertices, (3T, 3) float32 in the mesh frame, scale applied).
    ``origin``: (4, 4), the visual frame in the link frame."""

    kind: str
    size: Tuple[float, ...]
    origin: np.ndarray
    rgba: Tuple[float, float, float, float]
    mesh: Optional[np.ndarray] = None
    mesh_name: str = ""


@dataclass
class UrdfVisuals:
    robot: str
    links: Dict[str, List[Visual]] = field(default_factory=dict)
    joints: List[str] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)


def _floats(text: Optional[str], n: int, what: str, default: Tuple[float, ...]) -> Tuple[float, ...]:
    if text is None:
        return default
    try:
        v = tuple(float(x) for x in text.split())
    except ValueError:
        raise ValueError(f"{what}: expected {n} numbers, got {text!r}") from None
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise ValueError(f"{what}: expected {n} finite numbers, got {text!r}")
    return v


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis X-Y-Z: Rz(yaw)·Ry(pitch)·Rx(roll)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(elem: Optional[ET.Element], what: str) -> np.ndarray:
    x = np.eye(4)
    if elem is None:
        return x
    x[:3, 3] = _floats(elem.get("xyz"), 3, f"{what} <origin xyz>", (0.0, 0.0, 0.0))
    x[:3, :3] = _rpy(*_floats(elem.get("rpy"), 3, f"{what} <origin rpy>", (0.0, 0.0, 0.0)))
    return x


def _color(material: Optional[ET.Element], named: Dict[str, Tuple[float, ...]], what: str) -> Tuple[float, ...]:
    if material is None:
        return DEFAULT_RGBA
    c = material.find("color")
    if c is not None and c.get("rgba") is not None:
        return _floats(c.get("rgba"), 4, f"{what} <material><color rgba>", DEFAULT_RGBA)
    return named.get(material.get("name", ""), DEFAULT_RGBA)


def _candidates(filename: str, urdf_dir: Optional[Path]) -> List[Path]:
    """Where a mesh ``filename`` may be: absolute and ``file://`` names as they are; relative
    and ``package://pkg/rest`` names under the URDF's folder and each of its parents (``rest``
    and ``pkg/rest`` both)."""
    if filename.startswith("file://"):
        return [Path(filename[len("file://") :])]
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        pkg, _, tail = rest.partition("/")
        rels = [Path(tail), Path(pkg) / tail]
    elif Path(filename).is_absolute():
        return [Path(filename)]
    else:
        rels = [Path(filename)]
    if urdf_dir is None:
        return []
    out = []
    for base in [urdf_dir, *urdf_dir.parents][:4]:
        out.extend(base / r for r in rels)
    return out


def _stl(data: bytes) -> np.ndarray:
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * n == len(data):
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=n, offset=84)
            return rec["v"].reshape(-1, 3).astype(np.float32)
    text = data.decode("ascii", errors="replace")
    verts = [tuple(float(x) for x in line.split()[1:4]) for line in text.splitlines() if line.strip().startswith("vertex")]
    if not verts or len(verts) % 3:
        raise ValueError("neither a binary STL nor an ASCII STL with whole triangles")
    return np.array(verts, dtype=np.float32)


def _obj(data: bytes) -> np.ndarray:
    vs: List[Tuple[float, float, float]] = []
    tris: List[Tuple[float, float, float]] = []
    for n, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            vs.append((float(parts[1]), float(parts[2]), float(parts[3])))
        elif parts[0] == "f":
            idx = []
            for p in parts[1:]:
                i = int(p.split("/")[0])
                idx.append(i - 1 if i > 0 else len(vs) + i)
            if any(not 0 <= i < len(vs) for i in idx):
                raise ValueError(f"line {n}: face refers to a vertex that is not defined")
            for a in range(1, len(idx) - 1):  # a fan: polygons become triangles
                tris.extend((vs[idx[0]], vs[idx[a]], vs[idx[a + 1]]))
    if not tris:
        raise ValueError("no faces")
    return np.array(tris, dtype=np.float32)


def _dae(data: bytes) -> np.ndarray:
    """COLLADA: the triangles of every ``<triangles>``, ``<polylist>`` and ``<polygons>``
    (positions only), placed by the ``<matrix>`` of the visual-scene nodes that instance them,
    scaled by ``<unit meter>``."""
    root = ET.fromstring(data)
    ns = root.tag[: root.tag.index("}") + 1] if root.tag.startswith("{") else ""
    q = lambda tag: ns + tag  # noqa: E731
    unit = root.find(f"{q('asset')}/{q('unit')}")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    sources: Dict[str, np.ndarray] = {}
    for s in root.iter(q("source")):
        fa = s.find(q("float_array"))
        if fa is not None and fa.text:
            sources[s.get("id", "")] = np.array(fa.text.split(), dtype=np.float64).reshape(-1, 3) if len(fa.text.split()) % 3 == 0 else np.zeros((0, 3))
    geometries: Dict[str, np.ndarray] = {}
    for g in root.iter(q("geometry")):
        mesh = g.find(q("mesh"))
        if mesh is None:
            continue
        vertices = {v.get("id", ""): v for v in mesh.iter(q("vertices"))}
        out = []
        for prim in [*mesh.iter(q("triangles")), *mesh.iter(q("polylist")), *mesh.iter(q("polygons"))]:
            inputs = prim.findall(q("input"))
            stride = 1 + max((int(i.get("offset", "0")) for i in inputs), default=0)
            vin = next((i for i in inputs if i.get("semantic") == "VERTEX"), None)
            if vin is None:
                continue
            vid = vin.get("source", "").lstrip("#")
            pos_in = vertices[vid].find(q("input")) if vid in vertices else None
            pos = sources.get(pos_in.get("source", "").lstrip("#"), None) if pos_in is not None else None
            if pos is None:
                continue
            off = int(vin.get("offset", "0"))
            ps = prim.findall(q("p"))
            vcount = prim.find(q("vcount"))
            counts = [int(c) for c in vcount.text.split()] if vcount is not None and vcount.text else None
            for p in ps:
                idx = np.array((p.text or "").split(), dtype=np.int64)[off::stride]
                polys = counts if counts is not None else ([3] * (len(idx) // 3) if prim.tag == q("triangles") else [len(idx)])
                at = 0
                for c in polys:
                    poly = idx[at : at + c]
                    at += c
                    for a in range(1, c - 1):
                        out.append(pos[[poly[0], poly[a], poly[a + 1]]])
        if out:
            geometries[g.get("id", "")] = np.concatenate(out)
    placed = []

    def walk(node: ET.Element, x: np.ndarray) -> None:
        m = node.find(q("matrix"))
        if m is not None and m.text:
            x = x @ np.array(m.text.split(), dtype=np.float64).reshape(4, 4)
        for inst in node.findall(q("instance_geometry")):
            g = geometries.get(inst.get("url", "").lstrip("#"))
            if g is not None:
                placed.append(g @ x[:3, :3].T + x[:3, 3])
        for child in node.findall(q("node")):
            walk(child, x)

    for scene in root.iter(q("visual_scene")):
        for node in scene.findall(q("node")):
            walk(node, np.eye(4))
    if not placed:  # no scene: the geometries as they are
        placed = list(geometries.values())
    if not placed:
        raise ValueError("no triangles")
    return (np.concatenate(placed) * scale).astype(np.float32)


def read_mesh(path: Path) -> np.ndarray:
    """The triangles of an STL, OBJ or DAE file as (3T, 3) float32 vertices.

    Raises:
        ValueError: another format, or a file that cannot be read as its format (the message
        names the file and the reason).
    """
    suffix = path.suffix.lower()
    readers = {".stl": _stl, ".obj": _obj, ".dae": _dae}
    if suffix not in readers:
        raise ValueError(f"{path}: mesh format {suffix or '(none)'} is not supported (STL, OBJ, DAE are)")
    try:
        return readers[suffix](path.read_bytes())
    except (ValueError, IndexError, KeyError, struct.error, ET.ParseError) as e:
        raise ValueError(f"{path}: cannot read the mesh: {e}") from None


def urdf_visuals(text: str, label: str, urdf_dir: Optional[Path]) -> UrdfVisuals:
    """The visuals of the URDF ``text`` (``label`` names it in messages); meshes are looked for
    under ``urdf_dir`` (None: nowhere, every mesh is noted as not found).

    Raises:
        ValueError: the XML is malformed or a number of an origin, size or colour is not one
        (naming the link and the attribute).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise ValueError(f"{label}: not valid XML: {e}") from None
    named: Dict[str, Tuple[float, ...]] = {}
    for m in root.findall("material"):
        c = m.find("color")
        if c is not None and m.get("name"):
            named[m.get("name", "")] = _floats(c.get("rgba"), 4, f"{label}: material '{m.get('name')}' <color rgba>", DEFAULT_RGBA)
    out = UrdfVisuals(robot=root.get("name", ""), joints=[j.get("name", "") for j in root.findall("joint")])
    cache: Dict[Path, np.ndarray] = {}
    for link in root.findall("link"):
        name = link.get("name", "")
        visuals: List[Visual] = []
        for n, v in enumerate(link.findall("visual")):
            what = f"{label}: link '{name}' <visual> {n + 1}"
            origin = _origin(v.find("origin"), what)
            rgba = _color(v.find("material"), named, what)
            g = v.find("geometry")
            shape = None if g is None else next(iter(g), None)
            if shape is None:
                out.notes.append(f"{what}: no geometry, not drawn")
                continue
            if shape.tag == "box":
                visuals.append(Visual("box", _floats(shape.get("size"), 3, f"{what} <box size>", (0.0,) * 3), origin, rgba))
            elif shape.tag == "cylinder":
                r = _floats(shape.get("radius"), 1, f"{what} <cylinder radius>", (0.0,))
                h = _floats(shape.get("length"), 1, f"{what} <cylinder length>", (0.0,))
                visuals.append(Visual("cylinder", r + h, origin, rgba))
            elif shape.tag == "sphere":
                visuals.append(Visual("sphere", _floats(shape.get("radius"), 1, f"{what} <sphere radius>", (0.0,)), origin, rgba))
            elif shape.tag == "mesh":
                filename = shape.get("filename", "")
                scale = _floats(shape.get("scale"), 3, f"{what} <mesh scale>", (1.0, 1.0, 1.0))
                found = next((p for p in _candidates(filename, urdf_dir) if p.is_file()), None)
                if found is None:
                    where = f"next to {urdf_dir}" if urdf_dir is not None else "(the URDF's folder is not known: pass mesh_dir=)"
                    out.notes.append(f"link '{name}': mesh '{filename}' not found {where}; not drawn")
                    continue
                try:
                    tris = cache.get(found)
                    if tris is None:
                        tris = cache[found] = read_mesh(found)
                except ValueError as e:
                    out.notes.append(f"link '{name}': {e}; not drawn")
                    continue
                visuals.append(Visual("mesh", scale, origin, rgba, mesh=tris * np.asarray(scale, dtype=np.float32), mesh_name=filename))
            else:
                out.notes.append(f"{what}: geometry <{shape.tag}> is not supported, not drawn")
        out.links[name] = visuals
    return out
