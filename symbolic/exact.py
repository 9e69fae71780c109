"""Exact model constants: 50-digit arithmetic from the files' decimal strings (round once, at emission).

Every number that reaches generated C — joint frames, screws, home poses, placements,
inertias — is computed here, in a private mpmath context of :data:`DIGITS` significant
digits, from the decimals the robot file, the URDF or the screw table wrote, and rounded to
the nearest double once, when a graph takes it (:func:`to_float`, :func:`dm`).  No BLAS, no
SIMD ufunc and no compiled library arithmetic is on that path, so the emitted constants are
the same bytes on every machine, and a URDF offset ``-0.00086`` is emitted as the double
nearest to it.

Arrays are numpy *object* arrays of this context's ``mpf``: numpy's ``@``, ``dot``,
``cross``, ``abs`` and comparisons on them are Python arithmetic on the entries (no BLAS);
:func:`sqrt`, :func:`sin`, :func:`cos`, :func:`atan2`, :func:`norm` replace the float ufuncs.

>>> to_float(num("-0.00086")) == float("-0.00086")
True
>>> x = arr(["0.1", "0.2"])
>>> to_float(dot(x, x)) == 0.05                   # 0.1² + 0.2², not 0.1**2 + 0.2**2 in doubles
True
>>> 0.1 ** 2 + 0.2 ** 2 == 0.05
False
"""
from __future__ import annotations

import numbers

import casadi as ca
import numpy as np
from mpmath.ctx_mp import MPContext

#: Working precision of every exact constant (significant decimal digits).
DIGITS = 50

#: The private context: nothing here changes mpmath's global precision (sympy's).
MP = MPContext()
MP.dps = DIGITS

mpf = MP.mpf
ZERO = mpf(0)
ONE = mpf(1)
HALF = mpf(1) / 2
SQRT_HALF = MP.sqrt(HALF)


def num(x):
    """One exact number from a decimal string, an int, a float or an ``mpf``.

    A float is taken as the shortest decimal that reads back to it (``repr``): the decimal a
    YAML or URDF file wrote, not the binary neighbour the parser made of it.

    >>> num(0.1) == mpf("0.1"), num("1e-3") == mpf(1) / 1000
    (True, True)
    """
    if isinstance(x, MP.mpf):
        return x
    if isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{x!r} is not a number")
    if isinstance(x, numbers.Integral):
        return mpf(int(x))
    if isinstance(x, (float, np.floating)):
        f = float(x)
        if f != f or f in (float("inf"), float("-inf")):
            raise ValueError(f"{x!r} is not finite")
        return mpf(repr(f))
    if isinstance(x, str):
        v = mpf(x.strip())
        if not MP.isfinite(v):
            raise ValueError(f"{x!r} is not finite")
        return v
    if hasattr(x, "_mpf_"):                        # an mpf of another context
        return mpf(x)
    raise TypeError(f"{x!r} is not a number")


def arr(values) -> np.ndarray:
    """An object array of exact numbers (any nesting numpy accepts).

    >>> arr([1, "0.5"]).tolist() == [mpf(1), mpf("0.5")]
    True"""
    a = np.array(values, dtype=object)
    out = np.empty(a.shape, dtype=object)
    for idx in np.ndindex(a.shape):
        out[idx] = num(a[idx])
    return out


def is_exact(a) -> bool:
    """True for an object array (or scalar) of this context's numbers.

    >>> is_exact(arr([1])), is_exact(np.zeros(1))
    (True, False)"""
    if isinstance(a, MP.mpf):
        return True
    return isinstance(a, np.ndarray) and a.dtype == object


def zeros(*shape) -> np.ndarray:
    """Exact zeros of ``shape``.

    >>> zeros(2).tolist() == [0, 0]
    True
    """
    return arr(np.zeros(shape, dtype=int))


def eye(n: int = 3) -> np.ndarray:
    """The exact n×n identity.

    >>> to_float(eye(2)).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    return arr(np.eye(n, dtype=int))


def to_float(a):
    """The nearest double of each entry (round to nearest, ties to even): the one rounding.

    >>> to_float(arr([[1, "0.5"]])).tolist()
    [[1.0, 0.5]]
    """
    if isinstance(a, MP.mpf):
        return float(a)
    return np.array(a, dtype=object).astype(float)


def dm(a) -> ca.DM:
    """``casadi.DM`` of exact numbers (rounded once) or of floats.

    >>> float(dm(arr(["0.1"]) * 3)) == 0.3 and 0.1 * 3 != 0.3
    True
    """
    return ca.DM(to_float(a) if is_exact(a) else np.asarray(a, dtype=float))


def sqrt(x):
    """√x, exact.

    >>> to_float(sqrt(2) ** 2)
    2.0
    """
    return MP.sqrt(x)


def sin(x):
    """sin x, exact.

    >>> to_float(sin(MP.pi / 6))
    0.5
    """
    return MP.sin(x)


def cos(x):
    """cos x, exact.

    >>> to_float(cos(MP.pi / 3))
    0.5
    """
    return MP.cos(x)


def atan2(y, x):
    """atan2(y, x), exact.

    >>> to_float(atan2(1, 1) * 4) == float(MP.pi)
    True
    """
    return MP.atan2(y, x)


def dot(a, b):
    """Σ a_i b_i (Python arithmetic on the entries).

    >>> to_float(dot(arr([1, 2]), arr([3, 4])))
    11.0
    """
    s = ZERO
    for x, y in zip(np.ravel(a), np.ravel(b)):
        s = s + x * y
    return s


def norm(a):
    """Euclidean norm, exact.

    >>> to_float(norm(arr([3, 4])))
    5.0
    """
    return sqrt(dot(a, a))


def cross(a, b) -> np.ndarray:
    """a × b, exact.

    >>> to_float(cross(arr([1, 0, 0]), arr([0, 1, 0]))).tolist()
    [0.0, 0.0, 1.0]
    """
    a1, a2, a3 = a
    b1, b2, b3 = b
    return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], dtype=object)


def matvec(R, v) -> np.ndarray:
    """R v, exact.

    >>> to_float(matvec(eye(2) * 2, arr([1, 3]))).tolist()
    [2.0, 6.0]
    """
    return np.array([dot(R[i], v) for i in range(len(R))], dtype=object)


def matmul(A, B) -> np.ndarray:
    """A B, exact.

    >>> to_float(matmul(eye(2), arr([[1, 2], [3, 4]]))).tolist()
    [[1.0, 2.0], [3.0, 4.0]]
    """
    A, B = np.asarray(A, dtype=object), np.asarray(B, dtype=object)
    return np.array([[dot(A[i], B[:, j]) for j in range(B.shape[1])] for i in range(A.shape[0])],
                    dtype=object)


def qmul(a, b) -> np.ndarray:
    """Hamilton product of quaternions ``[w, x, y, z]`` (A.2).

    >>> to_float(qmul(arr([0, 1, 0, 0]), arr([0, 0, 1, 0]))).tolist()      # i j = k
    [0.0, 0.0, 0.0, 1.0]
    """
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2],
                    dtype=object)


def qconj(a) -> np.ndarray:
    """Quaternion conjugate (A.6).

    >>> to_float(qconj(arr([1, 2, 3, 4]))).tolist()
    [1.0, -2.0, -3.0, -4.0]
    """
    return np.array([a[0], -a[1], -a[2], -a[3]], dtype=object)


def normalized(a) -> np.ndarray:
    """``a / |a|``, exact.

    >>> to_float(normalized(arr([0, 3, 4]))).tolist()
    [0.0, 0.6, 0.8]
    """
    n = norm(a)
    return np.array([x / n for x in np.ravel(a)], dtype=object).reshape(np.shape(a))


def rot(r) -> np.ndarray:
    """Rotation matrix of a quaternion (normalised first), exact.

    >>> (to_float(rot(arr([1, 0, 0, 1]))).round(12) + 0.0).tolist()[0]
    [0.0, -1.0, 0.0]
    """
    w, x, y, z = normalized(r)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]], dtype=object)


def quat(R) -> np.ndarray:
    """Unit quaternion of a rotation matrix (Shepperd's method), scalar ≥ 0.

    >>> to_float(quat(rot(arr([0, 1, 0, 0])))).tolist()
    [0.0, 1.0, 0.0, 0.0]
    """
    R = np.asarray(R, dtype=object)
    t = R[0, 0] + R[1, 1] + R[2, 2]
    cand = [t, R[0, 0], R[1, 1], R[2, 2]]
    k = max(range(4), key=lambda i: cand[i])
    if k == 0:
        s = 2 * sqrt(1 + t)
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2 * sqrt(1 + 2 * R[0, 0] - t)
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2 * sqrt(1 + 2 * R[1, 1] - t)
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2 * sqrt(1 + 2 * R[2, 2] - t)
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = normalized(np.array(q, dtype=object))
    return -q if q[0] < 0 else q


def axis_quat(a, theta) -> np.ndarray:
    """``cos θ/2 + sin θ/2 a`` (A.36) for a unit axis ``a``.

    >>> (to_float(axis_quat(arr([0, 0, 1]), MP.pi)).round(15) + 0.0).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    h = num(theta) / 2
    c, s = cos(h), sin(h)
    return np.array([c] + [s * x for x in a], dtype=object)


def rpy(r, p, y) -> np.ndarray:
    """URDF ``rpy``: ``R = Rz(yaw) Ry(pitch) Rx(roll)``, exact.

    >>> (to_float(rpy(0, 0, MP.pi / 2)).round(12) + 0.0).tolist()[1]
    [1.0, 0.0, 0.0]
    """
    cr, sr, cp, sp, cy, sy = cos(r), sin(r), cos(p), sin(p), cos(y), sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]], dtype=object)


def lstsq(A, b) -> np.ndarray:
    """Least-squares solution of ``A x = b`` (normal equations, exact; A with ≤ 3 columns of
    full rank, as the joint-offset fit has).

    >>> to_float(lstsq(arr([[1], [1]]), arr([1, 3]))).tolist()
    [2.0]
    """
    A = np.asarray(A, dtype=object)
    At = A.T
    N = matmul(At, A)
    rhs = matvec(At, b)
    m = N.shape[0]
    M = [list(N[i]) + [rhs[i]] for i in range(m)]
    for c in range(m):                               # Gauss–Jordan with partial pivoting
        piv = max(range(c, m), key=lambda i: abs(M[i][c]))
        M[c], M[piv] = M[piv], M[c]
        if M[c][c] == 0:
            return np.array([ZERO] * m, dtype=object)
        for i in range(m):
            if i != c:
                f = M[i][c] / M[c][c]
                M[i] = [u - f * v for u, v in zip(M[i], M[c])]
    return np.array([M[i][m] / M[i][i] for i in range(m)], dtype=object)


#: The values structure snapping rounds to (:func:`snap`): 0, ±½, ±√½, ±1, exact.
SNAP_VALUES = (ZERO, HALF, -HALF, SQRT_HALF, -SQRT_HALF, ONE, -ONE)


def snap(a, tol):
    """Entries within ``tol`` of 0, ±½, ±√½, ±1 replaced by exactly that value.

    >>> to_float(snap(arr(["0.70710678118828", "0.5000000000024", "1.1e-9"]), 1e-9)).tolist() == [0.5 ** 0.5, 0.5, 1.1e-9]
    True
    """
    scalar = isinstance(a, MP.mpf)
    out = np.array(a, dtype=object, copy=True).reshape(-1) if not scalar else np.array([a], dtype=object)
    if tol > 0:
        for i, x in enumerate(out):
            for v in SNAP_VALUES:
                if abs(x - v) < tol:
                    out[i] = v
                    break
    return out[0] if scalar else out.reshape(np.shape(a))


def dq_mul(a, b) -> np.ndarray:
    """Dual-quaternion product ``(a_r + ε a_d)(b_r + ε b_d)`` (A.23), exact.

    >>> to_float(dq_mul(arr([1, 0, 0, 0, 0, 1, 0, 0]), arr([1, 0, 0, 0, 0, 0, 1, 0]))).tolist()
    [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0]
    """
    return np.r_[qmul(a[:4], b[:4]), qmul(a[:4], b[4:]) + qmul(a[4:], b[:4])]


def dq_conj(a) -> np.ndarray:
    """Quaternion conjugate of both parts ``x* = r* + ε d*`` (A.25), exact.

    >>> to_float(dq_conj(arr([1, 0, 0, 0, 0, 1, 0, 0]))).tolist()
    [1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0]
    """
    return np.r_[qconj(a[:4]), qconj(a[4:])]


def adjoint(x, s) -> np.ndarray:
    """``x ŝ x*`` of a line ``s = [l; m]`` (A.50), exact: the line moved by the pose ``x``.

    >>> x = arr([1, 0, 0, 0, 0, "0.5", 0, 0])                 # a translation by 1 along x
    >>> to_float(adjoint(x, arr([0, 0, 1, 0, 0, 0]))).tolist()  # z axis through the origin
    [0.0, 0.0, 1.0, 0.0, -1.0, 0.0]
    """
    sh = np.array([ZERO, s[0], s[1], s[2], ZERO, s[3], s[4], s[5]], dtype=object)
    y = dq_mul(dq_mul(x, sh), dq_conj(x))
    return np.r_[y[1:4], y[5:8]]
