"""Small symbolic inverses shared by the reference projections (explicit adjugate / determinant,
staged so that CSE keeps one 1/det)."""

import sympy as sp


def inverse(block, m):
    """Explicit inverse of a small (≤ 3×3) matrix: staged entries, adjugate, one staged 1/det."""
    m = block.let_matrix(m)
    if m.shape == (1, 1):
        return sp.Matrix([[block.let(1 / m[0, 0])]])
    inv_det = block.let(1 / m.det(method="berkowitz"))
    return (m.adjugate() * inv_det).applyfunc(block.let)


def simplified_inverse(matrix):
    """Adjugate and determinant of a generic (leg) Jacobian, each entry factored and trig-simplified.

    Done once per robot on the generic leg (joint symbols only): the simplified entries are far
    smaller than the raw ones (e.g. det = q3² sin q2 for the UPS leg), and every leg substitutes
    its joints. Returns (adjugate, det); the inverse is adjugate / det.
    """
    def simp(e):
        return sp.trigsimp(sp.factor(e))

    return matrix.adjugate().applyfunc(simp), simp(matrix.det(method="berkowitz"))


def staged_inverse(block, adjugate, det, subs):
    """adjugate / det of a generic inverse at the substitution ``subs``, staged (one 1/det)."""
    inv_det = block.let(1 / det.xreplace(subs))
    return adjugate.xreplace(subs).applyfunc(lambda e: block.let(e * inv_det))


def embed(rows, values):
    """A 3-vector with ``values`` in ``rows`` (the free translational rows) and zeros elsewhere."""
    out = sp.zeros(3, 1)
    for k, i in enumerate(rows):
        out[i] = values[k]
    return out
