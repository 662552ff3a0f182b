"""Do the intervals hold the truth? A coverage study over PRBS rotations (§4.7).

For each plant (an MJCF path) and each PRBS rotation: SYSID2 on a fresh twin of the
plant at the thesis's settings, the black-box and (optionally) the grey-box fits, and
whether their 95 % intervals of k, T3 + T4 and T3·T4 hold the plant's true linear model
(:func:`twin.plant.linear_model_fd`, independent of any estimator). Slow (a grey-box fit
per run): run by ``tests/test_coverage.py`` (marked ``slow``) or by hand::

    .venv/bin/python -m identification.coverage --plants 3 --rotations 20 --out cov.jsonl
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from twin.plant import PlantChanges, linear_model_fd, write_altered_model

from .experiment import thesis_settings
from .workflow import identify_joint

__all__ = ["ALTERED_BODIES", "CoverageRun", "coverage_run", "summarise", "main"]

#: Three altered bodies whose true T3 or T4 move by 30 % or more from the thesis's
#: (tests/test_coverage.py checks the move): R × 1.5 (T3 −50 %), link mass × 20
#: (T4 +73 %), rotor armature × 2 (T4 +143 %).
ALTERED_BODIES = (
    PlantChanges(joint="body", resistance=1.5),
    PlantChanges(joint="body", link_mass=20.0),
    PlantChanges(joint="body", armature=2.0),
)
KEYS = ("k", "T3_plus_T4", "T3_times_T4")


@dataclass(frozen=True)
class CoverageRun:
    """One run: which truths each method's 95 % intervals hold, and the relative errors."""

    plant: int
    rotation: int
    blackbox_holds: dict
    greybox_holds: dict | None
    blackbox_error: dict
    greybox_error: dict | None
    warnings: list


def _holds(u, truth: dict) -> dict:
    return {k: bool(getattr(u, k).contains(truth[k])) for k in KEYS}


def _errors(k, t3, t4, truth: dict) -> dict:
    if t3 is None:
        return {"k": k / truth["k"] - 1.0, "T3": None, "T4": None}
    return {"k": k / truth["k"] - 1, "T3": t3 / truth["T3"] - 1, "T4": t4 / truth["T4"] - 1}


def coverage_run(model_path: str, plant: int, rotation: int, greybox: bool) -> CoverageRun:
    """Identify the body of ``model_path`` with PRBS rotation ``rotation``."""
    from twin.system import Twin

    lp = linear_model_fd(model_path, "body")
    truth = {
        "k": lp.k, "T3": lp.T3, "T4": lp.T4,
        "T3_plus_T4": lp.T3 + lp.T4, "T3_times_T4": lp.T3 * lp.T4,
    }  # fmt: skip
    settings = thesis_settings("body", rotation=rotation)
    r = identify_joint(
        Twin(model_path=model_path), "body", settings=settings, step_test=False,
        method="both" if greybox else "thesis",
    )  # fmt: skip
    g = r.greybox
    gu = None if g is None else g.linear_uncertainty
    return CoverageRun(
        plant=plant,
        rotation=rotation,
        blackbox_holds=_holds(r.assessment.uncertainty, truth),
        greybox_holds=None if gu is None else _holds(gu, truth),
        blackbox_error=_errors(r.form.k, r.form.T3, r.form.T4, truth),
        greybox_error=None if g is None else _errors(g.linear_k, g.linear_T3, g.linear_T4, truth),
        warnings=r.warnings(),
    )


def summarise(runs: list[dict]) -> dict:
    """Fraction of runs whose intervals hold each truth, per method."""
    out = {}
    for method in ("blackbox", "greybox"):
        rows = [r[f"{method}_holds"] for r in runs if r.get(f"{method}_holds")]
        if rows:
            out[method] = {k: sum(r[k] for r in rows) / len(rows) for k in KEYS}
            out[method]["runs"] = len(rows)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plants", type=int, default=3)
    ap.add_argument("--rotations", type=int, default=20)
    ap.add_argument("--no-greybox", action="store_true")
    ap.add_argument("--plant-index", type=int, default=None, help="only this plant (0..2)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, ch in enumerate(ALTERED_BODIES[: args.plants]):
            if args.plant_index is not None and i != args.plant_index:
                continue
            path = str(write_altered_model(ch, Path(tmp) / f"plant{i}.xml"))
            for j in range(args.rotations):
                run = asdict(coverage_run(path, i, 1 + 197 * j, not args.no_greybox))
                runs.append(run)
                with open(args.out, "a") as fh:
                    fh.write(json.dumps(run) + "\n")
                print(i, j, run["blackbox_holds"], run["greybox_holds"], file=sys.stderr)
    print(json.dumps(summarise(runs), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
