""":func:`cadgen.kinetics.torques.joint_torques` for one design at a handful of poses, value for
value the same, at a fraction of the cost.

The MuJoCo ramps ask for the capstan correction every few dozen steps and the quasi-static
simulation for the torque field at every solver iteration, always for one design at one to five
poses, thousands of times per run; the batched numpy code spends almost all of that on the fixed
cost of ~150 ufunc calls on (1, P) arrays. Here the per-design constants are read once, the
arithmetic (+, -, *, /, comparisons: IEEE-exact, so the same in Python floats as in numpy) runs
on Python floats, and every transcendental function (cos, sin, hypot, arctan2, arccos, sqrt,
exp) is still numpy's, applied to all the values of one dependency stage in a single call, so
that each result is exactly the batched code's (numpy's float64 loops give an element the same
value whatever the array around it; ``math``'s functions differ from them in the last bit on some
inputs, which is why they are not used). The expressions mirror :mod:`cadgen.kinetics.torques`
and :mod:`cadgen.kinetics.tendon` operation for operation; tests/test_kinetics_few_poses.py pins
the equality bit for bit.
"""

from __future__ import annotations

import numpy as np

from .tendon import TWO_PI
from .torques import Torques


def _sweep(diff: float) -> float:
    """tendon._sweep on one value."""
    if diff < 0.0:
        return diff + TWO_PI
    if diff == 0.0 or diff == TWO_PI:
        return 0.0
    return diff


class FewPoseTorques:
    """One design's flexor and passive torques at a few poses (rad in, N·mm per newton and
    N·mm out)."""

    def __init__(self, params, lengths, *, entry=(0.0, 1.0), open_theta=(0.0, 0.0)):
        p = [float(v) for v in np.asarray(params, dtype=float).reshape(-1)]
        (self.t0x, self.t0y, self.t1x, self.t1y, self.t2x, self.t2y, self.t3x, self.t3y,
         self.k1, self.pre1, self.k2, self.pre2, self.kl, self.dl, self.r1, self.r2) = p
        self.rr1 = self.r1 * (1.0 + 1e-12)
        self.rr2 = self.r2 * (1.0 + 1e-12)
        L = [float(v) for v in np.asarray(lengths, dtype=float).reshape(-1)]
        self.L0, self.L1, self.L2 = L
        self.j1x = 0.5 * self.L0
        ex, ey = entry
        norm = np.hypot(ex, ey)
        self.ex, self.ey = float(ex / norm), float(ey / norm)
        self.open_theta = (float(open_theta[0]), float(open_theta[1]))

    def _flexor(self, th1, th2, mu, with_length: bool):
        """Per pose: (arm1, arm2, cut1, cut2, wrapped1, wrapped2, flexor length or None)."""
        n = len(th1)
        ang = th1 + [th1[i] + th2[i] for i in range(n)]
        cos = np.cos(ang).tolist()
        sin = np.sin(ang).tolist()
        j1x = self.j1x
        geo, hy_x, hy_y, at_y, at_x = [], [], [], [], []
        for i in range(n):
            t1 = th1[i]
            c1, s1, c2, s2 = cos[i], sin[i], cos[n + i], sin[n + i]
            j2x, j2y = j1x + self.L1 * c1, self.L1 * s1
            tipx, tipy = j2x + self.L2 * c2, j2y + self.L2 * s2
            p0x, p0y = j1x + self.t0x + 0.0 * t1, self.t0y + 0.0 * t1
            p1x, p1y = j2x + self.t1x * c1 - self.t1y * s1, j2y + self.t1x * s1 + self.t1y * c1
            p2x, p2y = j2x + self.t2x * c1 - self.t2y * s1, j2y + self.t2x * s1 + self.t2y * c1
            p3x, p3y = tipx + self.t3x * c2 - self.t3y * s2, tipy + self.t3x * s2 + self.t3y * c2
            # The t1-t2 span, then per segment (A - O, B - O, B - A) as string_past_disc forms them.
            vecs = ((p2x - p1x, p2y - p1y),
                    (p0x - j1x, p0y - 0.0), (p1x - j1x, p1y - 0.0), (p1x - p0x, p1y - p0y),
                    (p2x - j2x, p2y - j2y), (p3x - j2x, p3y - j2y), (p3x - p2x, p3y - p2y))
            geo.append(vecs)
            for vx, vy in vecs:
                hy_x.append(vx)
                hy_y.append(vy)
            for k in (1, 2, 4, 5):
                at_y.append(vecs[k][1])
                at_x.append(vecs[k][0])
        hy = np.hypot(hy_x, hy_y).tolist()
        at = np.arctan2(at_y, at_x).tolist()
        dist, rs = [], []
        for i in range(n):
            h = hy[7 * i:7 * i + 7]
            dist += [max(h[1], self.rr1), max(h[2], self.rr1), max(h[4], self.rr2), max(h[5], self.rr2)]
            rs += [self.r1, self.r1, self.r2, self.r2]
        beta = np.arccos([rs[k] / dist[k] for k in range(4 * n)]).tolist()
        tangent = None
        if with_length:
            tangent = np.sqrt([dist[k] * dist[k] - rs[k] * rs[k] for k in range(4 * n)]).tolist()
        segs, phis = [], []
        for i in range(n):
            vecs = geo[i]
            h = hy[7 * i:7 * i + 7]
            for k, r in enumerate((self.r1, self.r2)):
                j = 4 * i + 2 * k
                alpha_a, alpha_b, beta_a, beta_b = at[j], at[j + 1], beta[j], beta[j + 1]
                wrap = _sweep(alpha_a - alpha_b) - beta_a - beta_b
                wrapped = wrap > 0.0
                s_len = h[3 + 3 * k]
                s_safe = s_len if s_len > 0.0 else 1.0
                sx, sy = vecs[3 + 3 * k]
                ux, uy = sx / s_safe, sy / s_safe
                pbx, pby = vecs[2 + 3 * k]
                arm = r if wrapped else (pbx * (-uy) - pby * (-ux))
                length = None
                if with_length:
                    length = (tangent[j] + tangent[j + 1] + r * max(wrap, 0.0)) if wrapped else s_len
                segs.append((arm, wrap if wrapped else 0.0, wrapped, ux, uy, length))
                phis += [alpha_a - beta_a, alpha_b + beta_b]
        ps = np.sin(phis).tolist()
        pc = np.cos(phis).tolist()
        cr, dt = [], []
        for i in range(n):
            dx, dy = geo[i][0]
            d12 = hy[7 * i]
            d12_safe = d12 if d12 > 0 else 1.0
            u = (dx / d12_safe, dy / d12_safe)
            dirs = []
            for k in range(2):
                _arm, _wrap, wrapped, ux, uy, _len = segs[2 * i + k]
                for e in range(2):
                    j = 4 * i + 2 * k + e
                    dirs.append((ps[j], -pc[j]) if wrapped else (ux, uy))
            ua1, ub1, ua2, _ub2 = dirs
            for a, b in (((self.ex, self.ey), ua1), (ub1, u), (u, ua2)):
                cr.append(abs(a[0] * b[1] - a[1] * b[0]))
                dt.append(a[0] * b[0] + a[1] * b[1])
        turn = np.arctan2(cr, dt).tolist()
        neg = -mu
        expo = []
        for i in range(n):
            turn0, turn1, turn2 = turn[3 * i:3 * i + 3]
            expo += [neg * (turn0 + segs[2 * i][1]), neg * (turn1 + turn2 + segs[2 * i + 1][1])]
        ex = np.exp(expo).tolist()
        out = []
        for i in range(n):
            s1, s2 = segs[2 * i], segs[2 * i + 1]
            cut1 = ex[2 * i]
            length = (s1[5] + hy[7 * i] + s2[5]) if with_length else None
            out.append((s1[0], s2[0], cut1, cut1 * ex[2 * i + 1], s1[2], s2[2], length))
        return out

    def extra_per_n(self, theta1, theta2, mu: float):
        """([J1 per pose], [J2 per pose]): flexor torque per newton with capstan friction ``mu``
        minus the frictionless one (fric - free of :class:`Torques`)."""
        th1 = [float(v) for v in theta1]
        th2 = [float(v) for v in theta2]
        d1, d2 = [], []
        for arm1, arm2, cut1, cut2, *_ in self._flexor(th1, th2, mu, False):
            d1.append(arm1 * cut1 - (arm1 + 0.0 * arm2))
            d2.append(arm2 * cut2 - (arm2 + 0.0 * arm1))
        return d1, d2

    def torques(self, theta1, theta2, mu: float) -> Torques:
        """:func:`joint_torques` of this design at the poses (arrays of shape (1, P))."""
        th1 = [float(v) for v in np.atleast_1d(theta1)]
        th2 = [float(v) for v in np.atleast_1d(theta2)]
        flex = self._flexor(th1, th2, mu, True)
        cols = {k: [] for k in ("fric1", "fric2", "free1", "free2", "passive1", "passive2",
                                "flexor_length", "extensor_force", "wrapped1", "wrapped2")}
        o1, o2 = self.open_theta
        for i, (arm1, arm2, cut1, cut2, w1, w2, length) in enumerate(flex):
            d1 = th1[i] - o1
            d2 = th2[i] - o2
            stretch = self.dl + self.r1 * d1 + self.r2 * d2
            f_ext = self.kl * max(stretch, 0.0)
            cols["fric1"].append(arm1 * cut1)
            cols["fric2"].append(arm2 * cut2)
            cols["free1"].append(arm1 + 0.0 * arm2)
            cols["free2"].append(arm2 + 0.0 * arm1)
            cols["passive1"].append(-self.k1 * (self.pre1 + d1) - f_ext * self.r1)
            cols["passive2"].append(-self.k2 * (self.pre2 + d2) - f_ext * self.r2)
            cols["flexor_length"].append(length)
            cols["extensor_force"].append(f_ext)
            cols["wrapped1"].append(w1)
            cols["wrapped2"].append(w2)
        return Torques(**{k: np.array([v]) for k, v in cols.items()})
