"""A run's results as files OpenSim reads, beside ``motion.mot``:

* ``ground_reactions.xml`` + ``ground_reactions.mot``: the solved contact
  forces as an OpenSim ExternalLoads, one ExternalForce per body that carries
  contact points (``calcn_r``, ``toes_r`` …).  Each is the body's net contact
  force applied at its centre of pressure, plus the free moment that makes
  the wrench exactly that of the individual point forces; force, point and
  torque are expressed in ground.  Use the .xml as the ``external_loads_file``
  of OpenSim's InverseDynamicsTool with ``motion.mot`` as its coordinates.
* ``activations.sto`` and ``muscle_forces.sto`` (N), one column per muscle;
* ``tau_ext.sto``: the external joint torques τ_ext on the non-root
  coordinates, and ``balance.sto``: the balance term (τ_ext on the root
  coordinates, the residuals OpenSim's ID would report), columns named as
  InverseDynamicsTool names them (``<coordinate>_moment`` / ``_force``);
* a table per state carried along the motion (``ocp.convert.states``:
  ``State.tables``), e.g. ``fatigue.sto`` (each chosen muscle's pH) and
  ``fatigue_force_scale.sto`` (its factor on the maximum force).

All tables are sampled at the solution's collocation times (where the
problem defines the forces; OpenSim fits them with natural cubic splines).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..convert.solution import Solution
from ..io import atomic_write_text
from ..model.types import Model
from ..motion.sto import write_sto
from ..motion.tables.coordinates import CoordinateTable

GRF_XML, GRF_MOT = "ground_reactions.xml", "ground_reactions.mot"
_FY_MIN = 1e-9   # N: below this a body carries no load and its point is the contacts' mean


def write_opensim_files(out: Path, sol: Solution, model: Model) -> list[Path]:
    out = Path(out)
    t = np.asarray(sol.t, float)
    files = []
    if sol.contact_points:
        files += write_ground_reactions(out, sol, model)
    files.append(write_sto(out / "activations.sto", CoordinateTable(
        t, tuple(sol.muscles), np.asarray(sol.activations).reshape(len(t), -1), name="activations")))
    files.append(write_sto(out / "muscle_forces.sto", CoordinateTable(
        t, tuple(sol.muscles), np.asarray(sol.forces).reshape(len(t), -1), name="muscle_forces")))
    root = np.asarray(sol.root, bool)
    labels = np.array(generalized_force_labels(sol), dtype=object)
    tau = np.asarray(sol.tau_ext, float)
    files.append(write_sto(out / "tau_ext.sto", CoordinateTable(
        t, tuple(labels[~root]), tau[:, ~root], name="tau_ext")))
    files.append(write_sto(out / "balance.sto", CoordinateTable(
        t, tuple(labels[root]), tau[:, root], name="balance")))
    for name, columns in sol.state_columns.items():
        files.append(write_sto(out / f"{name}.sto", CoordinateTable(
            t, tuple(columns), np.asarray(sol.states[name], float).reshape(len(t), -1), name=name)))
    return files


def generalized_force_labels(sol: Solution) -> list[str]:
    return [f"{c}_{'moment' if r else 'force'}" for c, r in zip(sol.coordinates, sol.rotational)]


def body_wrenches(sol: Solution, model: Model) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per body with contact points: (force, point, torque), each (N, 3) in
    ground, so that the force at the point plus the torque equals the sum of
    the point forces at their points."""
    body_of = {p.name: p.body for p in model.contact_points}
    groups: dict[str, list[int]] = {}
    for k, name in enumerate(sol.contact_points):
        groups.setdefault(body_of[name], []).append(k)
    f_all = np.asarray(sol.contact_forces, float)
    p_all = np.asarray(sol.contact_positions, float)
    out = {}
    for body, idx in groups.items():
        f, p = f_all[:, idx], p_all[:, idx]
        force = f.sum(axis=1)
        fy = f[..., 1].sum(axis=1)
        loaded = fy > _FY_MIN
        point = p.mean(axis=1)
        point[loaded] = np.einsum("nk,nkj->nj", f[loaded][..., 1], p[loaded]) / fy[loaded, None]
        torque = np.cross(p - point[:, None, :], f).sum(axis=1)
        out[body] = (force, point, torque)
    return out


def write_ground_reactions(out: Path, sol: Solution, model: Model) -> list[Path]:
    wrenches = body_wrenches(sol, model)
    labels, columns = [], []
    root = ET.Element("OpenSimDocument", Version="40000")
    loads = ET.SubElement(root, "ExternalLoads", name="ground_reactions")
    objects = ET.SubElement(loads, "objects")
    for body, (force, point, torque) in wrenches.items():
        prefix = f"{body}_ground"
        ef = ET.SubElement(objects, "ExternalForce", name=prefix)
        for tag, text in (("applied_to_body", body), ("force_expressed_in_body", "ground"),
                          ("point_expressed_in_body", "ground"),
                          ("force_identifier", f"{prefix}_force_v"),
                          ("point_identifier", f"{prefix}_force_p"),
                          ("torque_identifier", f"{prefix}_torque_"),
                          ("data_source_name", GRF_MOT)):
            ET.SubElement(ef, tag).text = text
        for what, values in (("force_v", force), ("force_p", point), ("torque_", torque)):
            labels += [f"{prefix}_{what}{a}" for a in "xyz"]
            columns.append(values)
    ET.SubElement(loads, "datafile").text = GRF_MOT
    ET.indent(root, space="\t")
    table = CoordinateTable(np.asarray(sol.t, float), tuple(labels), np.hstack(columns),
                            name="ground_reactions")
    return [write_sto(out / GRF_MOT, table),
            atomic_write_text(out / GRF_XML, '<?xml version="1.0" encoding="UTF-8" ?>\n'
                              + ET.tostring(root, "unicode") + "\n")]
