"""``wbc bench ik``: wbc's IK solvers against TRAC-IK on TRAC-IK's own protocol.

Protocol (Beeson & Ames 2015, TRAC-IK's ``ik_tests``): N joint vectors drawn uniformly within
the chain's limits (continuous joints in [-pi, pi]) with a fixed seed; forward kinematics gives
each target; every solver starts from the same seed, the middle of the limits (0 for
continuous joints), with a 5 ms budget and eps = 1e-5. Reported per solver: success rate, mean,
median and 95th-percentile time over all targets (failures included, so a failure costs its
whole budget), and the largest position and rotation errors of the returned solutions, all
recomputed here by Pinocchio forward kinematics on the full model.

Solvers: ``racing`` (wbc.ik.solve's default), ``pseudoinverse``, ``sqp`` and, when the
``pytracik`` package is installed and the robot has a URDF, ``tracik`` (TRAC-IK "Speed" mode,
run on the same URDF in the same process). The solvers take turns on each target (who goes
first rotates), so load on a shared machine hits them alike.

What is timed, per target, with :func:`time.perf_counter`: for wbc, one ``solver.solve(T)``
call (input checks, the iterations, the final forward-kinematics check, the result object); for
TRAC-IK, one ``pytracik.ik`` call (its pybind11 entry, KDL and NLopt), with the target's
quaternion computed beforehand, outside the timer. The solver objects are built and warmed up
before timing; the garbage collector stays on.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.bench.common import machine_info, write_json
from wbc.errors import WbcError
from wbc.ik import SQPIK, PseudoinverseIK, RacingIK, get_chain

__all__ = ["DEFAULT_CHAINS", "main", "run"]

DEFAULT_CHAINS = {
    "fetch": ("torso_lift_link", "gripper_link"),
    "panda": ("panda_link0", "panda_link8"),
}
#: Packages whose versions go into the JSON's machine entry.
_PACKAGES = ("numpy", "numba", "pinocchio", "proxsuite", "pytracik")


def _panda_urdf() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).endswith("panda_description/urdf/panda.urdf"):
            return Path(str(dist.locate_file(f)))
    raise WbcError("example-robot-data has no panda.urdf")


def load_model(spec: str) -> tuple[pin.Model, Path | None, str]:
    """Model, URDF path and short name for ``--robot``: a ``.urdf`` file, a robot name or
    robot.yaml for :func:`wbc.robot.load_robot`, or ``panda`` (example-robot-data's Panda)."""
    path = Path(spec)
    if path.suffix.lower() == ".urdf":
        if not path.is_file():
            raise WbcError(f"no such URDF: {spec}")
        return pin.buildModelFromUrdf(str(path)), path, path.stem
    from wbc.robot import available_robots, load_robot

    if spec == "panda" and "panda" not in available_robots():
        urdf = _panda_urdf()
        return pin.buildModelFromUrdf(str(urdf)), urdf, "panda"
    robot = load_robot(spec)
    return robot.model, Path(robot.urdf_path), robot.name


def _chain_defaults(model: pin.Model, name: str) -> tuple[str, str] | None:
    if name in DEFAULT_CHAINS:
        return DEFAULT_CHAINS[name]
    for base, tip in DEFAULT_CHAINS.values():
        if model.existFrame(base) and model.existFrame(tip):
            return base, tip
    return None


class _TracIK:
    """TRAC-IK through pytracik, timed at its C++ entry point."""

    def __init__(self, urdf: Path, base: str, tip: str, timeout: float, eps: float, chain):
        import pytracik

        self._ik = pytracik.ik
        self._solver = pytracik.TRAC_IK(base, tip, urdf.read_text(), timeout, eps,
                                        pytracik.SolveType.Speed)
        self.n = pytracik.get_num_joints(self._solver)
        if self.n != chain.n:
            raise WbcError(f"TRAC-IK's chain has {self.n} joints, ours {chain.n}")
        # pytracik reads some URDFs' limits wrongly (example-robot-data's Panda, whose joints
        # carry a <safety_controller>, comes out as [0, 0]): give it the model's limits then.
        lo = np.array(pytracik.get_joint_lower_bounds(self._solver))
        hi = np.array(pytracik.get_joint_upper_bounds(self._solver))
        bounded = ~chain.continuous
        self.limits_overridden = bool(
            np.any(np.abs(lo[bounded] - chain.lower[bounded]) > 1e-6)
            or np.any(np.abs(hi[bounded] - chain.upper[bounded]) > 1e-6)
        )
        if self.limits_overridden:
            lo[bounded] = chain.lower[bounded]
            hi[bounded] = chain.upper[bounded]
            pytracik.set_joint_limits(self._solver, lo.tolist(), hi.tolist())

    def solve(self, T: pin.SE3, q_seed: np.ndarray) -> tuple[bool, np.ndarray, float]:
        quat = pin.Quaternion(T.rotation)
        x, y, z = T.translation
        qx, qy, qz, qw = quat.x, quat.y, quat.z, quat.w
        t0 = time.perf_counter()
        r = self._ik(self._solver, q_seed, x, y, z, qx, qy, qz, qw)
        dt = time.perf_counter() - t0
        return bool(r[0] >= 0), np.asarray(r[1:]), dt


def run(model: pin.Model, base: str, tip: str, *, n: int = 10_000, seed: int = 0,
        timeout: float = 0.005, eps: float = 1e-5, urdf: Path | None = None,
        solvers: tuple[str, ...] = ("racing", "pseudoinverse", "sqp", "tracik"),
        progress: bool = False) -> dict:
    """Run the protocol; returns ``{solver: stats}`` (see the module docstring)."""
    chain = get_chain(model, base, tip)
    rng = np.random.default_rng(seed)
    Q = rng.uniform(chain.sample_lower, chain.sample_upper, size=(n, chain.n))
    targets = [chain.fk(q) for q in Q]
    q_seed = chain.middle()
    check = model.createData()

    ours = {"racing": RacingIK, "pseudoinverse": PseudoinverseIK, "sqp": SQPIK}
    runners = {}
    notes = {}
    for name in solvers:
        if name in ours:
            ik = ours[name](model, base, tip)
            ik.solve(targets[0], q_seed, timeout=timeout, eps=eps)  # warm up

            def run_ours(T, ik=ik):
                r = ik.solve(T, q_seed, timeout=timeout, eps=eps)
                return r.success, r.q, r.solve_time_s

            runners[name] = run_ours
        elif name == "tracik":
            if urdf is None:
                continue
            try:
                tr = _TracIK(urdf, base, tip, timeout, eps, chain)
            except ImportError:
                continue
            notes["tracik_limits_overridden"] = tr.limits_overridden
            tr.solve(targets[0], q_seed)
            runners[name] = lambda T, tr=tr: tr.solve(T, q_seed)
        else:
            raise WbcError(f"unknown solver {name!r}")

    times = {k: np.empty(n) for k in runners}
    ok = {k: np.zeros(n, dtype=bool) for k in runners}
    pos_err: dict[str, list[float]] = {k: [] for k in runners}  # [m]
    rot_err: dict[str, list[float]] = {k: [] for k in runners}  # [rad]
    in_limits = {k: 0 for k in runners}
    step = max(1, n // 10)
    order = list(runners)
    for i, T in enumerate(targets):
        r = i % len(order)
        for k in order[r:] + order[:r]:  # who goes first rotates from target to target
            success, q, dt = runners[k](T)
            times[k][i] = dt
            if success:
                ok[k][i] = True
                e = chain.error_twist(q, T, check)
                pos_err[k].append(float(np.linalg.norm(e[:3])))
                rot_err[k].append(float(np.linalg.norm(e[3:])))
                in_limits[k] += chain.within_limits(chain.wrap(q), tol=1e-9)
        if progress and (i + 1) % step == 0:
            print(f"  {i + 1}/{n}", file=sys.stderr, flush=True)

    stats = {}
    for k in runners:
        t = times[k] * 1e3
        stats[k] = {
            "success_pct": 100.0 * float(ok[k].mean()),
            "mean_ms": float(t.mean()),
            "median_ms": float(np.median(t)),
            "p95_ms": float(np.percentile(t, 95)),
            "max_pos_err_m": max(pos_err[k], default=math.nan),
            "max_rot_err_rad": max(rot_err[k], default=math.nan),
            "solutions_within_limits_pct": 100.0 * in_limits[k] / max(1, int(ok[k].sum())),
        }
    if "tracik" in stats:
        stats["tracik"]["limits_overridden"] = notes["tracik_limits_overridden"]
    return stats


def _table(stats: dict) -> str:
    head = (f"{'solver':<14} {'success %':>9} {'mean ms':>8} {'median ms':>9} {'p95 ms':>7}"
            f" {'max pos err m':>13} {'max rot err rad':>15}")
    lines = [head, "-" * len(head)]
    for k, s in stats.items():
        lines.append(
            f"{k:<14} {s['success_pct']:>9.2f} {s['mean_ms']:>8.3f} {s['median_ms']:>9.3f}"
            f" {s['p95_ms']:>7.3f} {s['max_pos_err_m']:>13.2e} {s['max_rot_err_rad']:>15.2e}"
        )
    if "tracik" in stats and "racing" in stats:
        r, t = stats["racing"], stats["tracik"]
        lines.append(
            f"racing / tracik: mean {r['mean_ms'] / t['mean_ms']:.2f}x, "
            f"median {r['median_ms'] / t['median_ms']:.2f}x"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table, optionally write JSON. Exit 0, or 2 on bad input."""
    parser = argparse.ArgumentParser(
        prog="wbc bench ik",
        description="IK benchmark on TRAC-IK's protocol: random reachable targets, seed at the "
                    "middle of the limits, 5 ms budget; wbc's solvers and TRAC-IK side by side.",
    )
    parser.add_argument("--robot", default="fetch",
                        help="robot name, robot.yaml or .urdf file; 'panda' = example-robot-data's "
                             "Panda (default: fetch)")
    parser.add_argument("--base", default=None, help="chain base frame (default per robot)")
    parser.add_argument("--tip", default=None, help="chain tip frame (default per robot)")
    parser.add_argument("--n", type=int, default=10_000, help="number of targets (10000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random targets (0)")
    parser.add_argument("--timeout", type=float, default=0.005, help="budget per solve [s]")
    parser.add_argument("--eps", type=float, default=1e-5, help="per-axis tolerance [m, rad]")
    parser.add_argument("--solvers", default="racing,pseudoinverse,sqp,tracik",
                        help="comma-separated subset of racing,pseudoinverse,sqp,tracik")
    parser.add_argument("--json", type=Path, default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    if args.n < 1 or not args.timeout > 0 or not args.eps > 0:
        print("error: --n, --timeout and --eps must be positive", file=sys.stderr)
        return 2
    try:
        model, urdf, name = load_model(args.robot)
        defaults = _chain_defaults(model, name)
        base = args.base or (defaults[0] if defaults else None)
        tip = args.tip or (defaults[1] if defaults else None)
        if base is None or tip is None:
            print("error: give --base and --tip for this robot", file=sys.stderr)
            return 2
        solvers = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
        print(f"IK benchmark: {name} {base} -> {tip}, n={args.n}, seed={args.seed}, "
              f"timeout={args.timeout * 1e3:g} ms, eps={args.eps:g}", file=sys.stderr)
        stats = run(model, base, tip, n=args.n, seed=args.seed, timeout=args.timeout,
                    eps=args.eps, urdf=urdf, solvers=solvers, progress=True)
    except (WbcError, ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(_table(stats))
    if "tracik" not in stats and "tracik" in solvers:
        print("(TRAC-IK not run: pytracik not installed or no URDF)")
    if args.json is not None:
        payload = {
            "machine": machine_info(_PACKAGES),
            "n": args.n,
            "seed": args.seed,
            "timeout_s": args.timeout,
            "eps": args.eps,
            "robot": name,
            "base": base,
            "tip": tip,
            "solvers": stats,
        }
        write_json(args.json, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
