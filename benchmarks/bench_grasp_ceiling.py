"""The grasp ceiling per candidate: the oracle's feasible candidates on the paper objects,
simulated one by one, for one grasp type and trial setting.

For each paper object and pose of the ``paper`` protocol (upright, YCB where available), the
oracle's sampler draws candidates around the true mesh; the static feasibility check rejects the
unreachable and colliding ones; the feasible ones are simulated from the
trial's start state. Printed: the share of feasible candidates that succeed, best-of-k (the share
of poses where one of the first k feasible candidates succeeds, k = 1, 4, 8), the failure split of
the simulated candidates, correct execution among lifts, and per object. ``--trial`` takes
``TrialConfig`` fields as JSON (e.g. ``'{"close": {"precision_mode": "joint"}}'`` for the paper's
precision controller), ``--physics`` a physics protocol name or JSON fields, ``--sampler``
``CandidateConfig`` fields as JSON.

Run: ``python benchmarks/bench_grasp_ceiling.py --type precision [--arm|--floating]
[--poses 5] [--k 12] [--trial JSON] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import Counter

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym

import grasp_type_bench  # noqa: F401  (registers the envs)
from grasp_type_bench.bench.protocol import get_protocol
from grasp_type_bench.grasp_types import parse_grasp_type
from grasp_type_bench.objects import object_set
from grasp_type_bench.planners.oracle import OraclePlanner


def run(args: argparse.Namespace) -> dict:
    gtype = parse_grasp_type(args.type)
    protocol = get_protocol("paper")
    env = gym.make(
        "GraspType-v0" if args.arm else "GraspTypeFloating-v0",
        object_ids=args.objects.split(",") if args.objects else None,
        object_set="paper",
        privileged=True,
        final_observation="initial",
        trial=json.loads(args.trial) if args.trial else None,
        physics=json.loads(args.physics) if args.physics.startswith("{") else args.physics,
    )
    oracle = OraclePlanner(
        k=args.k,
        candidates=args.candidates,
        sampler=json.loads(args.sampler) if args.sampler else None,
    )
    kinds: dict[str, Counter[str]] = {}
    stages = {0: Counter(), 1: Counter()}
    outcomes: Counter[str] = Counter()
    per_object: dict[str, list[int]] = {}
    best = {1: 0, 4: 0, 8: 0, args.k: 0}
    lifts = correct = poses = 0
    for oid in args.objects.split(",") if args.objects else object_set("paper"):
        hits = per_object.setdefault(oid, [0, 0, 0])  # successes, simulated, poses with a success
        for k in range(args.poses):
            _obs, info = env.reset(seed=protocol.pose_seed(oid, k), options={"object": oid})
            priv = info["privileged"]
            oracle.reset(seed=protocol.planner_seed(oid, k, 0))
            results = []
            for cand, check in oracle.feasible_candidates(priv, gtype):
                if check is None:
                    continue
                out = priv.simulate(cand.to_action())
                kinds.setdefault(cand.kind, Counter())[out["failure_reason"]] += 1
                stages[cand.params["stage"]][out["failure_reason"] == "none"] += 1
                results.append(out)
                outcomes[out["failure_reason"]] += 1
                lifts += out["lift_success"]
                correct += out["lift_success"] and out["executed_type"] == gtype.label
            poses += 1
            wins = [r["success"] for r in results]
            for kk in best:
                best[kk] += any(wins[:kk])
            hits[0] += sum(wins)
            hits[1] += len(wins)
            hits[2] += any(wins)
    simulated = sum(outcomes.values())
    return {
        "type": gtype.label,
        "hand": "arm" if args.arm else "floating",
        "poses": poses,
        "simulated": simulated,
        "per_candidate_success": outcomes["none"] / max(1, simulated),
        "best_of": {k: v / poses for k, v in best.items()},
        "failures": dict(outcomes),
        "correct_execution": correct / max(1, lifts),
        "per_object": per_object,
        "per_kind": {k: dict(v) for k, v in kinds.items()},
        "per_stage": {k: [v[True], v[True] + v[False]] for k, v in stages.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--type", default="precision")
    hand = parser.add_mutually_exclusive_group()
    hand.add_argument("--arm", dest="arm", action="store_true", default=True)
    hand.add_argument("--floating", dest="arm", action="store_false")
    parser.add_argument("--poses", type=int, default=5)
    parser.add_argument("--k", type=int, default=12, help="the oracle's k")
    parser.add_argument("--candidates", type=int, default=128, help="per stage")
    parser.add_argument("--trial", default=None)
    parser.add_argument("--physics", default="v2")
    parser.add_argument("--sampler", default=None, help="CandidateConfig fields as JSON")
    parser.add_argument("--objects", default=None, help="comma-separated ids (default: paper)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    start = time.perf_counter()
    res = run(args)
    res["wall_s"] = time.perf_counter() - start
    load = os.getloadavg()[0]
    print(f"load average {load:.2f}; {res['type']}, {res['hand']}, trial {args.trial}")
    print(
        f"feasible candidates simulated: {res['simulated']}; successful per candidate: "
        f"{100 * res['per_candidate_success']:.1f} %; best of 1/4/8/k: "
        + " / ".join(f"{100 * v:.1f} %" for v in res["best_of"].values())
    )
    print(
        f"failures: {res['failures']}; correct execution among lifts: "
        f"{100 * res['correct_execution']:.1f} %"
    )
    for stage, (won, total) in res["per_stage"].items():
        print(f"  stage {stage}: {won}/{total} successful")
    for kind, counts in res["per_kind"].items():
        total = sum(counts.values())
        print(f"  {kind}: {counts.get('none', 0)}/{total} successful; {counts}")
    for oid, (s, n, p) in res["per_object"].items():
        print(f"  {oid}: {s}/{n} candidates, {p}/{args.poses} poses")
    print(f"wall {res['wall_s']:.0f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=2)


if __name__ == "__main__":
    main()
