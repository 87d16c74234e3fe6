#!/usr/bin/env python3
"""Peer benchmark: PySPH's own 2D Poiseuille example (TVF scheme, Adami 2013).

Runs ``pysph.examples.poiseuille`` unchanged except for the resolution
(module globals ``dx``, ``h0 = hdx*dx``, ``ghost_extent = 5*dx``, which the
example hard-codes to dx = 1/60) and the final time (``--tf``, the example's
default is 100).  For every (nx, threads) pair:

1. a warm-up subprocess (``--max-steps 2``) fills PySPH's compile cache
   (~/.pysph/source), so compilation is never timed;
2. a timed subprocess builds the case (``Application.setup``; not timed) and
   then times ``solver.solve()`` -- the stepping loop, including PySPH's one
   initial acceleration evaluation -- with ``time.perf_counter``;
3. the fluid u(y) at t_mid (default tf/2) and at t_final is compared with the
   analytic start-up series (walls at y = 0 and y = W = 1):

   u(y,t) = F/(2 nu) y (W-y)
            - sum_{n odd} 4 F W^2/(nu pi^3 n^3) sin(n pi y/W) exp(-n^2 pi^2 nu t/W^2)

Output: one JSON line per run on stdout (progress on stderr).
"threads": 1 is a build without OpenMP (--no-openmp, OMP_NUM_THREADS=1);
"threads": 2 is the OpenMP build with OMP_NUM_THREADS=2 (OMP_WAIT_POLICY as
inherited, or set by --omp-wait-policy; it is recorded).  Each timed case runs
--repeat times (default 2) in fresh processes; the fastest is reported, with
all wall times, the 1-minute load average and the busy cores measured just
before each run (after waiting up to --quiet-wait s for an idle machine), and
the machine's busy cores during each run, in total and excluding this run's
own process (other_busy_cores_during_all: > ~0.1 means the run was contended).

Usage (from the worktree root, with the venv's python):
  ~/.cache/vestib/pysph-venv/bin/python bench/peer/pysph_poiseuille.py
  ... --nx 20 40 60 --threads 1 2 --tf 10 --repeat 2   (the defaults)
"""
import argparse
import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

# Example constants (pysph/examples/poiseuille.py): channel width W = Ly = 2*d
W = 1.0
DEFAULT_TF = 10.0


def analytic_u(y, t, F, nu, w=W, nterms=2001):
    """Start-up Poiseuille series; walls at y=0 and y=w, fluid at rest at t=0."""
    import numpy as np
    y = np.asarray(y, dtype=float)
    u = F / (2.0 * nu) * y * (w - y)
    for n in range(1, nterms + 1, 2):
        a = 4.0 * F * w * w / (nu * math.pi ** 3 * n ** 3)
        decay = math.exp(-n * n * math.pi ** 2 * nu * t / (w * w))
        if decay == 0.0:
            break
        u = u - a * np.sin(n * math.pi * y / w) * decay
    return u


def l2_rel(y, u, t, F, nu):
    import numpy as np
    ue = analytic_u(y, t, F, nu)
    return float(np.sqrt(np.sum((u - ue) ** 2) / np.sum(ue ** 2)))


def worker(args):
    """Run one case in this process; print one JSON line."""
    import numpy as np
    import pysph
    import pysph.examples.poiseuille as ex
    from pysph.solver.tools import Tool

    nx = args.nx
    dx = W / nx
    # The example reads these module globals at run time.
    ex.dx = dx
    ex.h0 = ex.hdx * dx
    ex.ghost_extent = 5 * dx

    class Snapshot(Tool):
        """Copy fluid y, u after the step that reaches t_mid."""
        def __init__(self, app, t_mid):
            self.app = app
            self.t_mid = t_mid
            self.data = None

        def post_step(self, solver):
            # solver.t is updated after post_step callbacks: t_new = t + dt
            if self.data is None and self.t_mid is not None:
                t_new = solver.t + solver.dt
                if t_new >= self.t_mid - 1e-9 * max(1.0, self.t_mid):
                    fl = self.app.particles[0]
                    n = fl.num_real_particles
                    self.data = (t_new, fl.y[:n].copy(), fl.u[:n].copy())

    outdir = tempfile.mkdtemp(prefix="pysph_poiseuille_")
    try:
        app = ex.PoiseuilleFlow(fname="poiseuille", output_dir=outdir)
        argv = ["-q", "--disable-output", "-d", outdir,
                "--tf", repr(args.tf)]
        argv.append("--openmp" if args.threads > 1 else "--no-openmp")
        if args.max_steps is not None:
            argv += ["--max-steps", str(args.max_steps)]
        t0 = time.perf_counter()
        app.setup(argv)
        setup_s = time.perf_counter() - t0
        snap = Snapshot(app, args.t_mid if args.t_mid > 0 else None)
        app.add_tool(snap)

        fluid, channel = app.particles[0], app.particles[1]
        assert fluid.name == "fluid" and channel.name == "channel"
        # Real particles only: the periodic DomainManager appends ghost
        # copies after the real ones (get_number_of_particles counts them).
        n_fluid = fluid.num_real_particles
        n_wall = channel.num_real_particles
        n_fluid_total = fluid.get_number_of_particles()
        solver = app.solver
        dt = solver.dt
        count0 = solver.count

        t0 = time.perf_counter()
        c0 = time.process_time()
        solver.solve(show_progress=False)
        wall_s = time.perf_counter() - t0
        cpu_s = time.process_time() - c0  # all threads of this process

        steps = solver.count - count0
        t_final = solver.t
        F, nu = app.fx, app.nu
        assert fluid.num_real_particles == n_fluid
        yf = fluid.y[:n_fluid].copy()
        uf = fluid.u[:n_fluid].copy()
        rec = {
            "nx": nx,
            "n_fluid": n_fluid,
            "n_wall": n_wall,
            "steps": steps,
            "wall_s": round(wall_s, 4),
            "updates_per_s": round(n_fluid * steps / wall_s, 1),
            "cpu_s": round(cpu_s, 4),
            "updates_per_cpu_s": round(n_fluid * steps / cpu_s, 1),
            "t_final": t_final,
            "l2_rel_error": l2_rel(yf, uf, t_final, F, nu),
            "threads": args.threads,
            "openmp": args.threads > 1,
            "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
            "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
            "dx": dx,
            "dt": dt,
            "setup_s": round(setup_s, 3),
            "n_fluid_with_periodic_ghosts": n_fluid_total,
        }
        if snap.data is not None:
            tm, ym, um = snap.data
            rec["t_mid"] = tm
            rec["l2_rel_error_mid"] = l2_rel(ym, um, tm, F, nu)
        rec["u_max_final"] = float(np.max(uf))
        rec["u_max_analytic_final"] = float(
            np.max(analytic_u(np.linspace(0, W, 201), t_final, F, nu)))
        rec["pysph"] = pysph.__version__
        print(json.dumps(rec), flush=True)
    finally:
        shutil.rmtree(outdir, ignore_errors=True)


def _cpu_jiffies():
    """(busy, total) jiffies of all CPUs from /proc/stat."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    total = sum(v[:8])  # guest time is already inside user/nice
    return total - v[3] - v[4], total


def busy_cores(interval):
    b0, t0 = _cpu_jiffies()
    time.sleep(interval)
    b1, t1 = _cpu_jiffies()
    return (os.cpu_count() or 1) * (b1 - b0) / max(1, t1 - t0)


def wait_quiet(max_wait, threshold=0.3):
    """Wait up to max_wait s for the other processes to use < threshold cores."""
    t0 = time.perf_counter()
    load = busy_cores(0.5)
    while load >= threshold and time.perf_counter() - t0 < max_wait:
        load = busy_cores(0.5)
    return load, time.perf_counter() - t0


def run_child(args, nx, threads, warm):
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = str(threads)
    if threads > 1 and args.omp_wait_policy:
        # GOMP's default (spinning) waits are fastest on an idle machine but
        # collapse 10-20x when the 2 cores are shared with other work;
        # "passive" survives contention but is ~1.5x slower when idle.
        env["OMP_WAIT_POLICY"] = args.omp_wait_policy
    cmd = [sys.executable, os.path.abspath(__file__), "--worker",
           "--nx", str(nx), "--threads", str(threads),
           "--tf", repr(args.tf), "--t-mid", repr(args.t_mid_eff)]
    if warm:
        cmd += ["--max-steps", "2"]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    b0, j0 = _cpu_jiffies()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    b1, j1 = _cpu_jiffies()
    elapsed = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    child_cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        return None
    lines = [l for l in p.stdout.splitlines() if l.startswith("{")]
    if not lines:
        return None
    rec = json.loads(lines[-1])
    # CPU use of everything during the child's lifetime (in cores), and an
    # estimate of how much of it was other processes' (contention).
    ncpu = os.cpu_count() or 1
    busy = ncpu * (b1 - b0) / max(1, j1 - j0)
    rec["machine_busy_cores_during_run"] = round(busy, 2)
    rec["other_busy_cores_during_run"] = round(
        max(0.0, busy - child_cpu / max(elapsed, 1e-9)), 2)
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--nx", type=int, nargs="+", default=[20, 40, 60],
                    help="fluid particles across the channel (example: 60)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                    help="1 = no OpenMP; >1 = OpenMP with that many threads")
    ap.add_argument("--tf", type=float, default=DEFAULT_TF,
                    help="final time (example default 100; default here %g)"
                    % DEFAULT_TF)
    ap.add_argument("--t-mid", type=float, default=None,
                    help="time of the intermediate profile (default tf/2; "
                    "0 disables)")
    ap.add_argument("--repeat", type=int, default=2,
                    help="timed runs per case; the fastest is reported")
    ap.add_argument("--omp-wait-policy", default=None,
                    choices=["active", "passive"],
                    help="OMP_WAIT_POLICY for the OpenMP runs (default: "
                    "inherit the environment; unset = GOMP's default)")
    ap.add_argument("--quiet-wait", type=float, default=10.0,
                    help="before each timed run wait up to this many s for "
                    "the machine to be idle (< 0.3 busy cores)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--max-steps", type=int, default=None,
                    help=argparse.SUPPRESS)
    ap.add_argument("--out", default=None,
                    help="also append the JSON lines to this file")
    args = ap.parse_args()
    args.t_mid_eff = args.tf / 2 if args.t_mid is None else args.t_mid

    if args.worker:
        args.t_mid = args.t_mid_eff
        args.nx = args.nx[0]
        args.threads = args.threads[0]
        worker(args)
        return

    t_start = time.perf_counter()
    ok = True
    for threads in args.threads:
        for nx in args.nx:
            tw = time.perf_counter()
            if run_child(args, nx, threads, warm=True) is None:
                sys.stderr.write("warm-up failed: nx=%d threads=%d\n"
                                 % (nx, threads))
                ok = False
                continue
            sys.stderr.write("warm-up nx=%d threads=%d: %.1f s\n"
                             % (nx, threads, time.perf_counter() - tw))
            recs = []
            for _ in range(args.repeat):
                other, waited = wait_quiet(args.quiet_wait)
                load1 = os.getloadavg()[0]
                r = run_child(args, nx, threads, warm=False)
                if r is None:
                    break
                r["loadavg_1min_before"] = load1
                r["other_busy_cores_before"] = round(other, 2)
                recs.append(r)
            if len(recs) < args.repeat:
                sys.stderr.write("run failed: nx=%d threads=%d\n"
                                 % (nx, threads))
                ok = False
                continue
            # Report the fastest repeat (the machine may be shared); keep all.
            rec = min(recs, key=lambda r: r["wall_s"])
            rec["repeats"] = len(recs)
            rec["finished_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                time.gmtime())
            rec["wall_s_all"] = [r["wall_s"] for r in recs]
            rec["loadavg_1min_all"] = [r["loadavg_1min_before"] for r in recs]
            rec["other_busy_cores_before_all"] = [
                r["other_busy_cores_before"] for r in recs]
            rec["machine_busy_cores_all"] = [
                r["machine_busy_cores_during_run"] for r in recs]
            rec["other_busy_cores_during_all"] = [
                r["other_busy_cores_during_run"] for r in recs]
            for k in ("loadavg_1min_before", "other_busy_cores_before",
                      "machine_busy_cores_during_run",
                      "other_busy_cores_during_run"):
                del rec[k]
            line = json.dumps(rec)
            print(line, flush=True)
            if args.out:
                with open(args.out, "a") as f:
                    f.write(line + "\n")
    sys.stderr.write("total %.1f s\n" % (time.perf_counter() - t_start))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
