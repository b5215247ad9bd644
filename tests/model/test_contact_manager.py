"""The contact manager's node reader against Exudyn's own node outputs."""
from __future__ import annotations

import exudyn as exu
import numpy as np
import pytest
from exudyn.utilities import InertiaCuboid, RotationVector2RotationMatrix

from bunker_exudyn.model.contact_manager import RigidNodeReader, rotation_from_euler_parameters


def test_rotation_from_euler_parameters_is_a_rotation_for_unit_parameters():
    rng = np.random.default_rng(1)
    ep = rng.normal(size=(50, 4))
    ep /= np.linalg.norm(ep, axis=1, keepdims=True)
    r = rotation_from_euler_parameters(ep)
    np.testing.assert_allclose(np.einsum("nji,njk->nik", r, r), np.broadcast_to(np.eye(3), r.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)
    # a rotation by theta about unit axis a has e0 = cos(theta/2), (e1, e2, e3) = a sin(theta/2)
    axis, theta = np.array([0.0, 0.0, 1.0]), 0.7
    ep1 = np.array([[np.cos(theta / 2), *(axis * np.sin(theta / 2))]])
    np.testing.assert_allclose(rotation_from_euler_parameters(ep1)[0], RotationVector2RotationMatrix(axis * theta),
                               atol=1e-15)


def test_reader_equals_exudyn_node_outputs():
    # bodies at random poses whose Euler parameters are off unit length by up to 1e-6 (as
    # they are within the solver tolerance during a run): the reader must give Exudyn's own
    # positions and matrices, not a renormalised rotation
    rng = np.random.default_rng(2)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = []
    for _ in range(6):
        rv = rng.normal(size=3)
        body = mbs.CreateRigidBody(referencePosition=list(rng.normal(size=3)),
                                   referenceRotationMatrix=RotationVector2RotationMatrix(rv),
                                   inertia=InertiaCuboid(1000, [0.1, 0.2, 0.3]),
                                   nodeType=exu.NodeType.RotationEulerParameters)
        nodes.append(mbs.GetObject(body)["nodeNumber"])
    with pytest.raises(ValueError, match="not assembled"):  # wrong use is refused, not read as garbage
        RigidNodeReader(mbs, nodes)
    mbs.Assemble()
    reader = RigidNodeReader(mbs, nodes)
    q = np.asarray(mbs.systemData.GetODE2Coordinates())
    q = q + rng.uniform(-1e-6, 1e-6, q.size) + np.tile([0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 0.0], len(nodes))
    mbs.systemData.SetODE2Coordinates(q)
    pos, rot = reader.read(mbs)
    out = exu.OutputVariableType
    np.testing.assert_allclose(pos, [mbs.GetNodeOutput(n, out.Position) for n in nodes], rtol=0, atol=1e-15)
    np.testing.assert_allclose(rot, np.reshape([mbs.GetNodeOutput(n, out.RotationMatrix) for n in nodes], (-1, 3, 3)),
                               rtol=0, atol=1e-15)
