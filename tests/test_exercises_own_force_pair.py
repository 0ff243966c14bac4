"""Tutorial 06's force check on the pair-function form (PairForce): each typical mistake gets its own hint."""
from __future__ import annotations

import numpy as np

from sphlab.exercises import check_cosine_force
from sphlab.exercises._solutions_force import CosineForceReference
from sphlab.forces.base import PairForce

S, H = 1e-3, 1e-4


def assert_right(res):
    assert res.ok, res.message


def assert_wrong(res, *words):
    assert not res.ok
    text = f"{res.message} {res.hint}".lower() if hasattr(res, "hint") else str(res).lower()
    for w in words:
        assert w.lower() in text, text


class _Base(PairForce):
    groups = ("ff",)
    along = ("x",)

    def __init__(self, s, h_tm):
        self.s, self.h_tm = s, h_tm

    def cutoff(self, kernel):
        return self.h_tm


def make(body, cut=True):
    """A PairForce whose pair function is ``body`` (a staticmethod-able function)."""
    attrs = {"pair": staticmethod(body)}
    if not cut:
        attrs["cutoff"] = PairForce.cutoff
    return type("Student", (_Base,), attrs)(S, H)


def test_reference_is_right():
    assert_right(check_cosine_force(CosineForceReference(S, H), S, H))
    assert_right(check_cosine_force(make(lambda m_i, r, s, h_tm: s * np.cos(1.5 * np.pi * r / h_tm) / (r * m_i)),
                                    S, H))


def test_each_mistake_has_its_hint():
    c = np.cos
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: None), S, H), "nothing", "r*m_i")
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: -s * c(1.5 * np.pi * r / h_tm) / (r * m_i)), S, H),
                 "sign")
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: 2 * s * c(1.5 * np.pi * r / h_tm) / (r * m_i)), S, H),
                 "twice", "reaction")
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: s * c(1.5 * np.pi * r / h_tm) / m_i), S, H),
                 "unit vector", "divide by r")
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: s * c(1.5 * np.pi * r / h_tm) / r), S, H),
                 "acceleration", "m_i")
    assert_wrong(check_cosine_force(make(lambda m_j, r, s, h_tm: s * c(1.5 * np.pi * r / h_tm) / (r * m_j)), S, H),
                 "wrong mass", "m_i")
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: s * c(1.5 * np.pi * r / h_tm) / (r * m_i), cut=False),
                                    S, H), "beyond h_tm", "cutoff")
    assert_wrong(check_cosine_force(make(lambda m_i, r, s, h_tm: s * c(1.5 * r / h_tm) / (r * m_i)), S, H),
                 "do not match")


def test_math_cos_on_arrays_is_reported_not_raised():
    import math
    res = check_cosine_force(make(lambda m_i, r, s, h_tm: s * math.cos(1.5 * math.pi * r / h_tm) / (r * m_i)), S, H)
    assert_wrong(res, "raised", "np.cos")
