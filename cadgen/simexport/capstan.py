"""The capstan correction of the MuJoCo ramps for one design at the two fingers' current poses,
value for value what :func:`cadgen.kinetics.torques.joint_torques` gives, at a fraction of the cost.

The ramp asks for the correction every few dozen MuJoCo steps, always for one design at two
poses (right and left finger), thousands of times per run; the batched numpy code spends almost
all of that on the fixed cost of ~150 ufunc calls on (1, 2) arrays. Here the per-design
constants are read once, the arithmetic (+, -, *, /, comparisons: IEEE-exact, so the same in
Python floats as in numpy) runs on Python floats, and every transcendental function (cos, sin,
hypot, arctan2, arccos, exp) is still numpy's, applied to all the values of one dependency stage
in a single call, so that each result is exactly the batched code's (numpy's float64 loops give
an element the same value whatever the array around it; ``math``'s functions differ from them in
the last bit on some inputs, which is why they are not used). The expressions mirror
:mod:`cadgen.kinetics.torques` and :mod:`cadgen.kinetics.tendon` operation for operation;
tests/test_simexport_capstan.py pins the equality bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..kinetics.tendon import TWO_PI


def _seg_inputs(ax, ay, bx, by, ox, oy):
    """(pa, pb, straight) vectors of the string A -> B about O, as string_past_disc forms them."""
    return (ax - ox, ay - oy), (bx - ox, by - oy), (bx - ax, by - ay)


def _sweep(diff: float) -> float:
    if diff < 0.0:
        return diff + TWO_PI
    if diff == 0.0 or diff == TWO_PI:
        return 0.0
    return diff


class CapstanScalar:
    """fric - free flexor torque per newton (N·mm/N) at J1 and J2 for one design, for any number
    of poses (in practice the two fingers)."""

    def __init__(self, params, lengths, entry):
        p = np.asarray(params, dtype=float).reshape(-1)
        (self.t0x, self.t0y, self.t1x, self.t1y, self.t2x, self.t2y, self.t3x, self.t3y) = (
            float(v) for v in p[:8])
        self.r1, self.r2 = float(p[14]), float(p[15])
        self.rr1 = self.r1 * (1.0 + 1e-12)
        self.rr2 = self.r2 * (1.0 + 1e-12)
        L = np.asarray(lengths, dtype=float).reshape(-1)
        self.L0, self.L1, self.L2 = float(L[0]), float(L[1]), float(L[2])
        self.j1x = 0.5 * self.L0
        ex, ey = entry
        norm = np.hypot(ex, ey)
        self.ex, self.ey = float(ex / norm), float(ey / norm)

    def extra_per_n(self, theta1, theta2, mu: float):
        """([d1 per pose], [d2 per pose]) = arm * capstan cut - frictionless arm at J1 and J2."""
        n = len(theta1)
        th1 = [float(v) for v in theta1]
        phi2 = [th1[i] + float(theta2[i]) for i in range(n)]
        ang = th1 + phi2
        cos = np.cos(ang).tolist()
        sin = np.sin(ang).tolist()
        j1x = self.j1x
        geo = []
        hy_x, hy_y, at_y, at_x = [], [], [], []
        for i in range(n):
            t1 = th1[i]
            c1, s1, c2, s2 = cos[i], sin[i], cos[n + i], sin[n + i]
            j2x, j2y = j1x + self.L1 * c1, self.L1 * s1
            tipx, tipy = j2x + self.L2 * c2, j2y + self.L2 * s2
            p0 = (j1x + self.t0x + 0.0 * t1, self.t0y + 0.0 * t1)
            p1 = (j2x + self.t1x * c1 - self.t1y * s1, j2y + self.t1x * s1 + self.t1y * c1)
            p2 = (j2x + self.t2x * c1 - self.t2y * s1, j2y + self.t2x * s1 + self.t2y * c1)
            p3 = (tipx + self.t3x * c2 - self.t3y * s2, tipy + self.t3x * s2 + self.t3y * c2)
            d = (p2[0] - p1[0], p2[1] - p1[1])
            s1v = _seg_inputs(p0[0], p0[1], p1[0], p1[1], j1x, 0.0)
            s2v = _seg_inputs(p2[0], p2[1], p3[0], p3[1], j2x, j2y)
            geo.append((d, s1v, s2v))
            for v in (d, *s1v, *s2v):
                hy_x.append(v[0])
                hy_y.append(v[1])
            for sv in (s1v, s2v):
                for v in sv[:2]:
                    at_y.append(v[1])
                    at_x.append(v[0])
        hy = np.hypot(hy_x, hy_y).tolist()
        at = np.arctan2(at_y, at_x).tolist()
        # d_a, d_b of both segments, then beta = arccos(r / d).
        dist = []
        for i in range(n):
            h = hy[7 * i:7 * i + 7]
            dist += [max(h[1], self.rr1), max(h[2], self.rr1), max(h[4], self.rr2), max(h[5], self.rr2)]
        rs = [self.r1, self.r1, self.r2, self.r2] * n
        beta = np.arccos([rs[k] / dist[k] for k in range(4 * n)]).tolist()
        segs, phis = [], []
        for i in range(n):
            d, s1v, s2v = geo[i]
            h = hy[7 * i:7 * i + 7]
            for k, (sv, r, s_len) in enumerate(((s1v, self.r1, h[3]), (s2v, self.r2, h[6]))):
                alpha_a, alpha_b = at[4 * i + 2 * k], at[4 * i + 2 * k + 1]
                beta_a, beta_b = beta[4 * i + 2 * k], beta[4 * i + 2 * k + 1]
                wrap = _sweep(alpha_a - alpha_b) - beta_a - beta_b
                wrapped = wrap > 0.0
                s_safe = s_len if s_len > 0.0 else 1.0
                ux, uy = sv[2][0] / s_safe, sv[2][1] / s_safe
                pbx, pby = sv[1]
                arm = r if wrapped else (pbx * (-uy) - pby * (-ux))
                segs.append([arm, wrap if wrapped else 0.0, wrapped, ux, uy])
                phis += [alpha_a - beta_a, alpha_b + beta_b]
        ps = np.sin(phis).tolist()
        pc = np.cos(phis).tolist()
        cr, dt = [], []
        u12 = []
        for i in range(n):
            d = geo[i][0]
            d12 = hy[7 * i]
            d12_safe = d12 if d12 > 0 else 1.0
            u = (d[0] / d12_safe, d[1] / d12_safe)
            u12.append(u)
            dirs = []
            for k in range(2):
                arm, wrap, wrapped, ux, uy = segs[2 * i + k]
                for e in range(2):
                    j = 4 * i + 2 * k + e
                    dirs.append((ps[j], -pc[j]) if wrapped else (ux, uy))
            (ua1, ub1, ua2, _ub2) = dirs
            for (a, b) in (((self.ex, self.ey), ua1), (ub1, u), (u, ua2)):
                cr.append(abs(a[0] * b[1] - a[1] * b[0]))
                dt.append(a[0] * b[0] + a[1] * b[1])
        turn = np.arctan2(cr, dt).tolist()
        neg = -mu
        expo = []
        for i in range(n):
            turn0, turn1, turn2 = turn[3 * i:3 * i + 3]
            angle1 = turn0 + segs[2 * i][1]
            angle2 = turn1 + turn2 + segs[2 * i + 1][1]
            expo += [neg * angle1, neg * angle2]
        ex = np.exp(expo).tolist()
        d1, d2 = [], []
        for i in range(n):
            arm1, arm2 = segs[2 * i][0], segs[2 * i + 1][0]
            cut1 = ex[2 * i]
            cut2 = cut1 * ex[2 * i + 1]
            d1.append(arm1 * cut1 - (arm1 + 0.0 * arm2))
            d2.append(arm2 * cut2 - (arm2 + 0.0 * arm1))
        return d1, d2
