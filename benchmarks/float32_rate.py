"""How much faster is float32 than float64 arithmetic in Taichi's CPU code on this machine?

    python benchmarks/float32_rate.py [--n 1048576] [--rounds 7] [--threads 1]

Two kernels over contiguous arrays, each compiled for float32 and for float64 and timed
alternately in one process: a branch-free stand-in for the contact law (two square roots and
a division per element, as in Eqs. 3–4) and a vector kernel (a cross product, a norm, a
normalisation). On data streamed in order, with nothing to gather, this is the most that
computing the law in float32 can gain. Prints nanoseconds per element and the ratios.
"""

import argparse
import statistics
import time

import numpy as np


def kernels(ti, dtype, n):
    """(scalar law, vector kernel) on fields of ``dtype``."""
    np_type = np.float32 if dtype == ti.f32 else np.float64
    rng = np.random.default_rng(0)
    d, v, out = (ti.field(dtype, n) for _ in range(3))
    d.from_numpy((rng.random(n) * 1e-6).astype(np_type))
    v.from_numpy(rng.random(n).astype(np_type))

    @ti.func
    def c(x):
        return ti.cast(x, dtype)

    @ti.kernel
    def law():
        for i in range(n):
            root = ti.sqrt(c(5e-4) * d[i])
            k_n = c(1e10) * root
            f_n = k_n * d[i] + c(1.5e-7) * k_n * v[i]
            f_t = c(0.3) * f_n / (c(1.0) + v[i] * v[i])
            out[i] = ti.sqrt(f_n * f_n + f_t * f_t)

    @ti.kernel
    def vector():
        for i in range(n // 4):
            a = ti.Vector([d[4 * i], d[4 * i + 1], d[4 * i + 2]])
            b = ti.Vector([v[4 * i], v[4 * i + 1], v[4 * i + 2]])
            cr = a.cross(b)
            s = ti.sqrt(cr.norm_sqr() + c(1e-30))
            e = cr / s
            out[4 * i] = e.dot(b) * a.dot(e) + s

    return law, vector


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=1 << 20)
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    import taichi as ti

    ti.init(arch=ti.cpu, default_fp=ti.f64, cpu_max_num_threads=args.threads)
    built = {"float64": kernels(ti, ti.f64, args.n), "float32": kernels(ti, ti.f32, args.n)}
    for k, name in enumerate(("scalar law", "vector kernel")):
        times = {p: [] for p in built}
        for p in built:
            built[p][k]()  # compile
        for _ in range(args.rounds):
            for p in built:
                ti.sync()
                t0 = time.perf_counter()
                built[p][k]()
                ti.sync()
                times[p].append(time.perf_counter() - t0)
        ns = {p: statistics.median(t) * 1e9 / args.n for p, t in times.items()}
        print(f"{name}: float64 {ns['float64']:.2f} ns, float32 {ns['float32']:.2f} ns per element; "
              f"float64/float32 {ns['float64'] / ns['float32']:.2f}")


if __name__ == "__main__":
    main()
