"""The float32 box tier (soa3.boxes_apart32) never clears boxes that touch or overlap.

Boxes are built in contact along a face of box A: B's extreme corner towards A sits on A's face
(a point inside that face), then B is moved by ``delta`` along the face's outward normal. With
``delta <= 0`` the boxes really touch or overlap, so no test may call them apart; with
``delta`` above 2.5 times the rounding allowance, A's face axis separates them, so the float32 test
must find it (it is not allowed to be useless either). Link poses reach 100 m from the origin,
where float32 rounds positions to ~4 µm.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from setup_assist.collision.soa3 import BOX32_TOLERANCE, boxes_apart32, mat_mat, mat_vec, obb_separated


def _rotations(rng: np.random.Generator, m: int) -> np.ndarray:
    """``(3, 3, m)`` uniformly random rotations (from unit quaternions)."""
    q = rng.normal(size=(4, m))
    w, x, y, z = q / np.linalg.norm(q, axis=0)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _contact_boxes(seed: int, scale: float, m: int = 2000):
    rng = np.random.default_rng(seed)
    eA = 10.0 ** rng.uniform(-3, 0, size=(3, m))
    eB = 10.0 ** rng.uniform(-3, 0, size=(3, m))
    # link A anywhere within `scale`, box A at an offset in it; the world box follows
    Ra, BRa = _rotations(rng, m), _rotations(rng, m)
    ta, Bta = rng.uniform(-scale, scale, (3, m)), rng.uniform(-0.5, 0.5, (3, m))
    RA, cA = mat_mat(Ra, BRa), mat_vec(Ra, Bta) + ta
    # a point inside one face of A, and that face's outward normal
    k = rng.integers(0, 3, m)
    sgn = rng.choice([-1.0, 1.0], m)
    w = rng.uniform(-0.9, 0.9, (3, m))
    w[k, np.arange(m)] = sgn
    p = cA + mat_vec(RA, w * eA)
    n = RA[:, k, np.arange(m)] * sgn
    # B's corner that lies deepest along -n touches p; then B moves by delta along n
    RB = _rotations(rng, m)
    u = -np.sign(np.einsum("jim,jm->im", RB, n))
    kind = rng.integers(0, 4, m)  # 0: overlap, 1: touching, 2: apart by < 2 tau, 3: by 2.5-5 tau
    cB0 = p - mat_vec(RB, u * eB)
    # the allowance boxes_apart32 computes, bounded above (+ 1.0 covers |Btb|_1 and the move)
    mag = np.abs(cA).sum(0) + np.abs(cB0).sum(0) + np.abs(Bta).sum(0) + 1.0 + eA.sum(0) + eB.sum(0)
    tau = BOX32_TOLERANCE * mag
    delta = np.select(
        [kind == 0, kind == 1, kind == 2],
        [-rng.uniform(0, 0.5, m) * eA[k, np.arange(m)], np.zeros(m), rng.uniform(0, 2, m) * tau],
        default=rng.uniform(2.5, 5, m) * tau,
    )
    cB = cB0 + delta * n
    # B's link pose from its world box and a random box offset in the link
    BRb = _rotations(rng, m)
    Btb = rng.uniform(-1 / 12, 1 / 12, (3, m))  # |Btb|_1 <= 0.25
    Rb = np.einsum("ijm,kjm->ikm", RB, BRb)  # RB BRb^T
    tb = cB - mat_vec(Rb, Btb)
    return (Ra, ta, BRa, Bta, eA, Rb, tb, BRb, Btb, eB), (RA, cA, RB, cB), kind


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([0.1, 1.0, 10.0, 100.0]))
def test_float32_box_test_is_conservative_and_useful(seed, scale):
    args, (RA, cA, RB, cB), kind = _contact_boxes(seed, scale)
    eA, eB = args[4], args[9]
    apart32 = boxes_apart32(*args)
    exact = obb_separated(RA, cA, eA, RB, cB, eB)
    assert not exact[kind == 0].any()  # the construction: overlapping boxes
    assert not apart32[kind <= 1].any(), "boxes that touch or overlap were cleared"
    assert apart32[kind == 3].all(), "boxes apart by 2.5x the allowance were kept"
    # never clears what the exact float64 test keeps
    assert not (apart32 & ~exact).any()


def test_allowance_is_small():
    # the allowance the usefulness law above is stated in: at most 0.1 mm per metre of magnitude
    assert 0 < BOX32_TOLERANCE <= 1e-4
