"""A perturbed state of an assembled vehicle, built without solving: the state the kernel tests
(tests/model/test_compiled_forces.py, tests/model/test_energy.py) evaluate the forces at."""
from __future__ import annotations

import exudyn as exu
import numpy as np


def perturbed_state(mbs, rng) -> tuple[np.ndarray, np.ndarray]:
    """The assembled system's initial state with every node moved by ~0.1 mm and ~1 mrad and
    given random velocities (0.1 m/s, 2 rad/s), unit Euler parameters."""
    sd = mbs.systemData
    q = np.array(sd.GetODE2Coordinates())
    q_t = rng.normal(0.0, 0.1, q.shape)
    reference = np.array(sd.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
    for node in range(mbs.systemData.NumberOfNodes()):
        if mbs.GetNode(node)["nodeType"] != "RigidBodyEP":
            continue
        i = mbs.GetNodeODE2Index(node)
        q[i:i + 3] += rng.normal(0.0, 1e-4, 3)
        e = reference[i + 3:i + 7] + q[i + 3:i + 7] + rng.normal(0.0, 5e-4, 4)
        e /= np.linalg.norm(e)
        q[i + 3:i + 7] = e - reference[i + 3:i + 7]
        q_t[i + 3:i + 7] = rng.normal(0.0, 1.0, 4)
        q_t[i + 3:i + 7] -= e * (e @ q_t[i + 3:i + 7])  # e . e_t = 0 (unit norm kept)
    return q, q_t
