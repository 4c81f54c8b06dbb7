"""Summary of benchmarks/coupled_before_after.sh: for each workload and integrator, the best
particle-steps/s of the earlier build and of this one over the alternated rounds, the median of
the ratios of the rounds' pairs, and the share of each part of the step in the best run.

    python benchmarks/coupled_before_after.py OUT_DIR
"""

import json
import re
import statistics
import sys
from collections import defaultdict
from pathlib import Path

NAME = re.compile(r"(?P<workload>.+)-(?P<integrator>rk2|verlet)-(?P<who>before|after)-(?P<round>\d+)\.json$")


def gas_step_ms(result: dict) -> float:
    if "ms_per_gas_step" in result:  # a small-bed timing of its own
        return result["ms_per_gas_step"]
    return 1e3 * result["seconds"] / (result["particle_steps"] / result["particle_substeps"])


def load(folder: Path) -> dict:
    runs = defaultdict(dict)
    for path in sorted(folder.glob("*.json")):
        match = NAME.match(path.name)
        if not match:
            continue
        data = json.loads(path.read_text())
        result = data["results"][0] if "results" in data else data
        key = (match["workload"], match["integrator"])
        runs[key][(match["who"], int(match["round"]))] = result
    return runs


def main(folder: str) -> None:
    for (workload, integrator), runs in sorted(load(Path(folder)).items()):
        rounds = sorted({r for _, r in runs})
        ms = {who: [gas_step_ms(runs[(who, r)]) for r in rounds if (who, r) in runs] for who in ("before", "after")}
        ratios = [gas_step_ms(runs[("before", r)]) / gas_step_ms(runs[("after", r)]) for r in rounds
                  if ("before", r) in runs and ("after", r) in runs]
        if not ratios:
            continue
        best = {who: min(v) for who, v in ms.items()}
        line = (f"{workload:8s} {integrator:6s} ms per gas step, best of {len(ratios)}: before {best['before']:.4g}, "
                f"after {best['after']:.4g} ({best['before'] / best['after']:.2f}x); median pair ratio "
                f"{statistics.median(ratios):.2f} (range {min(ratios):.2f}-{max(ratios):.2f})")
        print(line)
        for who in ("before", "after"):
            fastest = min((r for r in rounds if (who, r) in runs), key=lambda r: gas_step_ms(runs[(who, r)]))
            result = runs[(who, fastest)]
            if "share" in result:
                share = ", ".join(f"{k} {100 * v:.0f} %" for k, v in result["share"].items())
                rate = result["particle_steps_per_second"]
                print(f"    {who}: {rate:.3g} particle-steps/s [{share}]")


if __name__ == "__main__":
    main(sys.argv[1])
