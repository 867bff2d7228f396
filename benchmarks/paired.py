"""Issue 26's targets as paired ratios: each call timed in turn with its yardstick.

Run from the repository's top folder with the kernel built: ``python benchmarks/paired.py``
(``--rounds N``, default 25). ``run.py`` times the yardstick once per part and the rows
after it; on a shared machine whose speed drifts during the run, its ratios drift too (the
same chain's "x cD" and "x own" then differ). Here every round times one block of the
yardstick (one StdVec ``constraintDynamics`` call on the same chain, ``run.yardstick``) and
then one block of the call, and the row is the median over the rounds of the ratio of the
two, so that a slow spell slows both. Compiled path (``NOC_KERNEL=compiled``), one thread.
Prints a Markdown table; asserts nothing.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from kernel import fivebar, use_path, yardstick_of  # noqa: E402

import noc  # noqa: E402

#: issue 26's target per row (the ratio at most)
TARGETS = {"inverse, one sample": 1.5, "inverse, batch per sample": 0.5,
           "five-bar, one sample with q_guess": 2.0, "five-bar, motion per sample": 0.5,
           "forward, one sample": 2.0, "forward, batch per sample": 2.0,
           "joint-space model, one sample": 2.0, "joint-space model, batch per sample": 2.0,
           'method="noc", one sample': 3.0}


def paired(call, stick, n: int, rounds: int, number: int) -> float:
    """The median over ``rounds`` of (seconds per sample of call) / (seconds of stick)."""
    ratios = []
    k = max(1, number // n)
    for _ in range(rounds):
        s = timeit.timeit(stick, number=number) / number
        c = timeit.timeit(call, number=k) / (k * n)
        ratios.append(c / s)
    return statistics.median(ratios)


def _psp3_rows(cut: str, traj, rounds: int) -> list[tuple[str, str, float]]:
    """The rows of one 3-PSP cut (the others of issue 26 on the spherical cut only)."""
    from psp3_pin import Psp3

    a, da, dda = traj.a[37].copy(), traj.da[37].copy(), traj.dda[37].copy()
    batch = (traj.a[:1000], traj.da[:1000], traj.dda[:1000])
    chain = Psp3().chain(cut)
    stick, res = yardstick_of(chain, a, da, dda)
    use_path("compiled")
    tau, taus = res.tau_a, noc.inverse_dynamics(chain, *batch)
    calls = {"inverse, one sample": (lambda: noc.inverse_dynamics(chain, a, da, dda), 1),
             "inverse, batch per sample": (lambda: noc.inverse_dynamics(chain, *batch), 1000)}
    if cut == "spherical":
        calls.update({
            'method="noc", one sample': (
                lambda: noc.inverse_dynamics(chain, a, da, dda, method="noc"), 1),
            "forward, one sample": (lambda: noc.forward_dynamics(chain, a, da, tau), 1),
            "forward, batch per sample": (
                lambda: noc.forward_dynamics(chain, *batch[:2], taus), 1000),
            "joint-space model, one sample": (lambda: noc.joint_space_model(chain, a, da), 1),
            "joint-space model, batch per sample": (
                lambda: noc.joint_space_model(chain, *batch[:2]), 1000)})
    out = []
    for name, (call, n) in calls.items():
        call()
        out.append((f"3-PSP {cut}", name, paired(call, stick, n, rounds, 1000)))
    return out


def rows(rounds: int) -> list[tuple[str, str, float]]:
    """(chain, call, paired ratio) for issue 26's rows."""
    from psp3_pin.trajectories import aggressive

    traj = aggressive().sample(1001)
    out = []
    for cut in ("spherical", "platform", "floating"):
        out += _psp3_rows(cut, traj, rounds)
    fb, (qa, dqa, ddqa), motion = fivebar(1000)
    stick, res = yardstick_of(fb, qa, dqa, ddqa, mu=1e-12)  # as benchmarks/kernel.py:
    guess = res.q  # the guess is the sample's closed q
    use_path("compiled")
    for name, (call, n) in {
            "five-bar, one sample with q_guess": (
                lambda: noc.inverse_dynamics(fb, qa, dqa, ddqa, q_guess=guess), 1),
            "five-bar, motion per sample": (
                lambda: noc.inverse_dynamics(fb, *motion, q_guess=guess), 1000)}.items():
        call()
        out.append(("five-bar", name, paired(call, stick, n, rounds, 1000)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=25)
    args = parser.parse_args()
    print("| chain | call | paired ratio | target: verdict |")
    print("|---|---|---|---|")
    for chain, call, ratio in rows(args.rounds):
        target = TARGETS[call]
        verdict = "met" if ratio <= target else "missed"
        print(f"| {chain} | {call} | {ratio:.2f} | {target:g}: {verdict} |")


if __name__ == "__main__":
    main()
