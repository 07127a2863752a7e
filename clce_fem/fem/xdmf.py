"""``fields.xdmf`` as VTK's XDMF reader (``pyvista.read``), meshio and ParaView all read it.

dolfinx's ``XDMFFile`` writes one temporal collection per field, whose steps refer to the mesh
through ``xi:include``; VTK's XDMF reader cannot follow that, and crashes (VTK 9.7). So a run's
field writer lets dolfinx write ``fields-dolfinx.xdmf`` (its data in ``fields-dolfinx.h5``) and
:func:`flatten` rewrites it after every step as ``fields.xdmf``: **one** temporal collection
whose every step is one grid carrying the mesh (its ``Topology`` and ``Geometry``) and all of
that step's fields, referring to the same HDF5 datasets (nothing is copied). ``pyvista.read``
then gives one mesh with every array; meshio's ``TimeSeriesReader`` reads every field of every
step. Folders written before keep their dolfinx ``fields.xdmf`` (with ``fields.h5``);
:func:`flatten` reads both layouts.

Examples
--------
>>> from pathlib import Path
>>> from clce_fem.fem.xdmf import dolfinx_name
>>> dolfinx_name(Path("runs/twisted/fields.xdmf")).name
'fields-dolfinx.xdmf'
"""

from __future__ import annotations

import copy
import os
import xml.etree.ElementTree as ET
from pathlib import Path

#: The suffix of the stem of the file dolfinx writes (and of its ``.h5``).
DOLFINX_SUFFIX = "-dolfinx"


def dolfinx_name(path: str | os.PathLike) -> Path:
    """The dolfinx XDMF file behind the flat ``path``.

    Examples
    --------
    >>> from clce_fem.fem.xdmf import dolfinx_name
    >>> str(dolfinx_name("run/fields-resumed1.xdmf"))
    'run/fields-resumed1-dolfinx.xdmf'
    """
    path = Path(path)
    return path.with_name(f"{path.stem}{DOLFINX_SUFFIX}{path.suffix}")


def flatten(src: str | os.PathLike, dest: str | os.PathLike, absolute: bool = False) -> Path:
    """Write ``src`` (a dolfinx XDMF file, or one already flat) as one temporal collection.

    Parameters
    ----------
    src : path
        The XDMF file that dolfinx wrote.
    dest : path
        The flat file (written atomically: a reader never sees half of it).
    absolute : bool, default False
        Refer to the HDF5 files by absolute paths (for a copy in another folder); else as in
        ``src`` (relative to its folder, which must then be ``dest``'s).

    Returns
    -------
    Path
        ``dest``.

    Raises
    ------
    ValueError
        If ``src`` has no ``Domain``, no mesh or no time steps.

    Examples
    --------
    >>> from clce_fem.fem.xdmf import flatten
    >>> flatten("run/fields-dolfinx.xdmf", "run/fields.xdmf")          # doctest: +SKIP
    PosixPath('run/fields.xdmf')
    """
    src, dest = Path(src), Path(dest)
    domain = ET.parse(src).getroot().find("Domain")
    if domain is None:
        raise ValueError(f"{src}: no <Domain> (not an XDMF file?)")
    grids = domain.findall("Grid")
    mesh = next((g for g in grids if g.get("GridType", "Uniform") == "Uniform"), None)
    steps: dict[float, list[ET.Element]] = {}
    for coll in (g for g in grids if g.get("GridType") == "Collection"):
        for g in coll.findall("Grid"):
            t = float(g.find("Time").get("Value"))
            steps.setdefault(t, [])
            for tag in ("Topology", "Geometry"):  # a mesh written with the step (a flat file)
                if g.find(tag) is not None and all(e.tag != tag for e in steps[t]):
                    steps[t].append(g.find(tag))
            steps[t] += g.findall("Attribute")
    if not steps or (mesh is None and not all(
            {"Topology", "Geometry"} <= {e.tag for e in s} for s in steps.values())):
        raise ValueError(f"{src}: no mesh or no time steps")
    out = ET.Element("Xdmf", Version="3.0")
    coll = ET.SubElement(ET.SubElement(out, "Domain"), "Grid", Name="fibre",
                         GridType="Collection", CollectionType="Temporal")
    for t in sorted(steps):
        g = ET.SubElement(coll, "Grid", Name="fibre", GridType="Uniform")
        ET.SubElement(g, "Time", Value=f"{t:g}")
        own = {e.tag for e in steps[t]}
        for e in [mesh.find(k) for k in ("Topology", "Geometry") if k not in own]:
            g.append(copy.deepcopy(e))
        for e in steps[t]:
            g.append(copy.deepcopy(e))
    if absolute:
        for item in out.iter("DataItem"):
            if item.get("Format") == "HDF" and item.text:
                name, _, dataset = item.text.strip().partition(":")
                item.text = f"{(src.parent / name).resolve()}:{dataset}"
    ET.indent(out)
    tmp = dest.with_name(f".{dest.name}.tmp")
    tmp.write_text('<?xml version="1.0"?>\n' + ET.tostring(out, encoding="unicode") + "\n")
    os.replace(tmp, dest)
    return dest
