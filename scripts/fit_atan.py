#!/usr/bin/env python3
"""Coefficients of uv_kinematics' atan2 (crates/uv_kinematics/src/atan2.rs).

atan(t) on |t| <= tan(pi/12) is written t + t*z*P(z), z = t^2, and P is the Chebyshev fit
(mpmath.chebyfit, 50 digits) of (atan(sqrt z)/sqrt z - 1)/z on [0, tan^2(pi/12)], degree 8.
Prints the coefficients (constant term first) and the fit's error times z's range, which
bounds the polynomial's part of the error of atan(t) relative to t.

Needs mpmath (pip install mpmath). Run: python3 scripts/fit_atan.py
"""
import mpmath as mp

mp.mp.dps = 50
Z_MAX = mp.tan(mp.pi / 12) ** 2
DEGREE_PLUS_ONE = 9


def p_of_z(z):
    if z == 0:
        return mp.mpf(-1) / 3
    s = mp.sqrt(z)
    return (mp.atan(s) / s - 1) / z


poly, err = mp.chebyfit(p_of_z, [0, Z_MAX], DEGREE_PLUS_ONE, error=True)
# chebyfit gives the highest power first
for c in reversed(poly):
    print(repr(float(c)))
print("relative error bound of the polynomial:", mp.nstr(err * Z_MAX, 5))
print("tan(pi/12) =", repr(float(mp.tan(mp.pi / 12))))
