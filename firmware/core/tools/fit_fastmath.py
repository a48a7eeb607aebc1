#!/usr/bin/env python3
"""Fits the polynomial kernels of fw::atan2_f / fw::acos_f (firmware/core/include/quadfx/fw/
fastmath.hpp): Remez exchange on the relative error, in double, then the coefficients rounded
to float and the error re-checked on a grid. Pure Python. Prints the coefficients.
  atan(u) ~ u + u^3 P(u^2),  |u| <= 1/2, P of degree 5
  asin(s) ~ s + s^3 Q(s^2),  0 <= s <= 1/2, Q of degree 5
"""
import math, struct, sys
def f32(x): return struct.unpack('f', struct.pack('f', x))[0]

def series_atan_g(z):  # (atan(s) - s)/s^3 = sum (-1)^k z^(k-1)/(2k+1), k>=1
    return sum((-1)**k * z**(k-1)/(2*k+1) for k in range(1, 40))
def series_asin_g(z):  # (asin(s) - s)/s^3
    tot, c = 0.0, 1.0
    for k in range(1, 60):
        c *= (2*k-1)/(2*k)  # (2k)!/(4^k k!^2)
        tot += c * z**(k-1)/(2*k+1)
    return tot

def solve(A, b):
    n = len(b); M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for i in range(n):
        p = max(range(i, n), key=lambda r: abs(M[r][i])); M[i], M[p] = M[p], M[i]
        for r in range(n):
            if r != i:
                fac = M[r][i] / M[i][i]
                for c in range(i, n+1): M[r][c] -= fac * M[i][c]
    return [M[i][n] / M[i][i] for i in range(n)]

def remez(g, w, zmax, deg, iters=30, grid=20000):
    npts = deg + 2
    ref = [zmax * (1 - math.cos(math.pi * i / (npts - 1))) / 2 for i in range(npts)]
    zs = [zmax * i / grid for i in range(grid + 1)]
    gz = [g(z) for z in zs]; wz = [w(z) for z in zs]
    for it in range(iters):
        A = [[z**j for j in range(deg + 1)] + [(-1)**i / max(w(z), 1e-300)] for i, z in enumerate(ref)]
        sol = solve(A, [g(z) for z in ref]); c = sol[:-1]
        err = [wz[i] * (sum(c[j] * zs[i]**j for j in range(deg+1)) - gz[i]) for i in range(len(zs))]
        # local extrema with alternating sign
        ext = [0]
        for i in range(1, len(zs) - 1):
            if (err[i] - err[i-1]) * (err[i+1] - err[i]) <= 0 and abs(err[i]) > 0: ext.append(i)
        ext.append(len(zs) - 1)
        # merge same-sign neighbours keeping the largest
        m = []
        for i in ext:
            if m and (err[i] >= 0) == (err[m[-1]] >= 0):
                if abs(err[i]) > abs(err[m[-1]]): m[-1] = i
            else: m.append(i)
        while len(m) > npts:  # drop the smallest at an end
            if abs(err[m[0]]) < abs(err[m[-1]]): m.pop(0)
            else: m.pop()
        if len(m) == npts: ref = [zs[i] for i in m]
    return c, max(abs(e) for e in err)


def main():
    ga = lambda z: series_atan_g(z) if z < 1e-2 else (math.atan(math.sqrt(z)) - math.sqrt(z)) / z**1.5
    wa = lambda z: z / (math.atan(math.sqrt(z)) / math.sqrt(z)) if z > 0 else 0.0
    gs = lambda z: series_asin_g(z) if z < 1e-2 else (math.asin(math.sqrt(z)) - math.sqrt(z)) / z**1.5
    ws = lambda z: z / (math.asin(math.sqrt(z)) / math.sqrt(z)) if z > 0 else 0.0
    for name, g, w in (('atan', ga, wa), ('asin', gs, ws)):
        c, _ = remez(g, w, 0.25, 5)
        cf = [f32(x) for x in c]
        zs = [0.25 * i / 20000 for i in range(1, 20001)]
        worst = max(abs(w(z) * (sum(cf[j] * z**j for j in range(6)) - g(z))) for z in zs)
        print(f"{name}: relative error {worst:.2e} ({worst / 2**-24:.3f} ulp) with float coefficients")
        print("  " + ", ".join("%.9ef" % x for x in cf))


if __name__ == '__main__':
    main()
