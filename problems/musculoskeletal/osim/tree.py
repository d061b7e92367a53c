"""Checks shared by the planar and the 3-D import: gravity along -y and a tree of joints (one joint
per body, none with ground as its child)."""
from __future__ import annotations

import numpy as np

from problems.errors import ModelError
from problems.musculoskeletal.multibody import GROUND
from problems.musculoskeletal.osim.frames import PLANAR_TOL


def check_tree(osim, source) -> float:
    """The gravity magnitude (m/s^2); ModelError unless gravity points along -y and every body is
    the child of exactly one joint."""
    g = np.asarray(osim.gravity, dtype=float)
    if abs(g[0]) > PLANAR_TOL or abs(g[2]) > PLANAR_TOL or g[1] > 0:
        raise ModelError(f"{source}: gravity {g.tolist()} must point along -y")
    by_child = {}
    for joint in osim.joints:
        if joint.child in by_child:
            raise ModelError(f"{source}: body {joint.child!r} is the child of joints "
                             f"{by_child[joint.child].name!r} and {joint.name!r} (closed loop)")
        if joint.child == GROUND:
            raise ModelError(f"{source}: joint {joint.name!r} has ground as its child")
        by_child[joint.child] = joint
    missing = [b for b in osim.bodies if b not in by_child]
    if missing:
        raise ModelError(f"{source}: bodies {missing} have no joint")
    return float(-g[1])
