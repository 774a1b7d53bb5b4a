"""A campaign's report: per law and group, contacts with a bound, distributions, worst draws.

``write_report(spec, rows, output, ...)`` writes into the output folder:

- ``report.md``: per group of draws (``within`` the model's limits, with recorded ``clips``,
  ``beyond`` the limits) and law: runs, errors, runs with a contact while the robot moves,
  the Clopper-Pearson one-sided 95 % upper bound on that rate, and percentiles of the
  minimum clearance to the true body while moving, of progress and of time stopped;
- ``hist_clearance.png``, ``hist_progress.png``, ``hist_stopped.png``: histograms per law
  (draws within the limits, and all draws);
- ``worst/``: per law the draws with the smallest clearance while moving and the lowest
  progress, as scenario files: ``hrc-drake simulate worst/FILE.yaml`` replays one to the
  metrics in its row (the draw is redrawn from (seed, index), so it is the one that ran).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy.stats import beta

from hrc_drake.campaign.spec import CampaignSpec

GROUPS = ("within", "clips", "beyond")
GROUP_TITLES = {"within": "within the model's limits (scripted workers)",
                "clips": "with recorded clips (not held to the model's limits)",
                "beyond": "beyond the model's limits"}
PERCENTILES = (0, 1, 5, 50, 95, 100)
CONFIDENCE = 0.95
LAW_COLOURS = {"occupancy": "tab:blue", "ssm": "tab:orange", "zone": "tab:green",
               "none": "tab:gray"}


def contact_upper_bound(contacts: int, runs: int, confidence: float = CONFIDENCE) -> float:
    """Clopper-Pearson one-sided upper confidence bound on a rate seen ``contacts`` times in
    ``runs`` (1 if there are no runs): with 0 contacts, ``1 - (1 - confidence)^(1/runs)``."""
    if runs <= 0:
        return 1.0
    if contacts >= runs:
        return 1.0
    return float(beta.ppf(confidence, contacts + 1, runs - contacts))


def _percentiles(values) -> str:
    values = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if values.size == 0:
        return "-"
    return " / ".join(f"{v:.2f}" for v in np.percentile(values, PERCENTILES))


def law_summary(rows: list[dict], law: str, group: str | None) -> dict:
    """Counts and distributions of one law's rows (of one group, or all when None)."""
    mine = [r for r in rows if r["law"] == law and (group is None or r["group"] == group)]
    ok = [r for r in mine if r["status"] == "ok"]
    contacts = sum(r["contact_moving_time"] > 0.0 for r in ok)
    return {
        "runs": len(ok),
        "errors": len(mine) - len(ok),
        "contacts_moving": contacts,
        "contacts_at_rest": sum(r["contact_at_rest_time"] > 0.0 for r in ok),
        "upper_bound": contact_upper_bound(contacts, len(ok)),
        "clearance": _percentiles(r["min_clearance_moving"] for r in ok),
        "never_moved": sum(not np.isfinite(r["min_clearance_moving"]) for r in ok),
        "progress": _percentiles(r["progress"] for r in ok),
        "stopped": _percentiles(r["time_stopped"] for r in ok),
        "mean_progress": float(np.mean([r["progress"] for r in ok])) if ok else math.nan,
    }


def worst_draws(rows: list[dict], law: str, count: int) -> list[tuple[str, dict]]:
    """The ``count`` runs of ``law`` with the smallest clearance while moving and the
    ``count`` with the lowest progress, as (kind, row)."""
    ok = [r for r in rows if r["law"] == law and r["status"] == "ok"]
    closest = sorted(ok, key=lambda r: (r["min_clearance_moving"], r["draw"]))[:count]
    slowest = sorted(ok, key=lambda r: (r["progress"], r["draw"]))[:count]
    return [("clearance", r) for r in closest] + [("progress", r) for r in slowest]


def write_worst(spec: CampaignSpec, rows: list[dict], output: Path) -> list[Path]:
    """Each law's worst draws as scenario files in ``output/worst`` (module docstring)."""
    from hrc_drake.campaign.draw import draw_scenario
    from hrc_drake.scenario import load_scenario

    folder = Path(output) / "worst"
    folder.mkdir(parents=True, exist_ok=True)
    base = load_scenario(spec.base_scenario_path())
    paths = []
    for law in spec.laws:
        ranks = {"clearance": 0, "progress": 0}
        for kind, row in worst_draws(rows, law, spec.worst):
            ranks[kind] += 1
            path = folder / f"{law}_{kind}_{ranks[kind]}_draw{row['draw']:04d}.yaml"
            header = (f"# Campaign {spec.name!r}, draw {row['draw']} (seed {spec.seed}) under "
                      f"{law}: {kind} among the worst.\n# Its row: progress {row['progress']:.4f}"
                      f" cycles, min clearance moving {row['min_clearance_moving']:.4f} m, at "
                      f"rest {row['min_clearance_at_rest']:.4f} m, stopped "
                      f"{row['time_stopped']:.3f} s.\n# Replay: hrc-drake simulate {path.name}\n")
            drawn = draw_scenario(spec, base, row["draw"])
            path.write_text(header + drawn.yaml_for(law))
            paths.append(path)
    return paths


def _histogram(rows, laws, key: str, xlabel: str, title: str, path: Path) -> Path:
    figure = Figure(figsize=(9, 3.6), dpi=110)
    axes = figure.subplots(1, 2, sharey=False)
    for axis, group, label in ((axes[0], "within", "draws within the limits"),
                               (axes[1], None, "all draws")):
        values = {law: np.array([r[key] for r in rows if r["law"] == law and r["status"] == "ok"
                                 and (group is None or r["group"] == group)
                                 and np.isfinite(r[key])]) for law in laws}
        finite = np.concatenate([v for v in values.values() if v.size] or [np.zeros(1)])
        bins = np.linspace(finite.min(), finite.max() + 1e-9, 31)
        for law in laws:
            if values[law].size:
                axis.hist(values[law], bins=bins, alpha=0.55, color=LAW_COLOURS.get(law),
                          label=f"{law} ({values[law].size})")
        if key == "min_clearance_moving":
            axis.axvline(0.0, color="red", linewidth=1.0, linestyle="--")
        axis.set_xlabel(xlabel)
        axis.set_ylabel("draws")
        axis.set_title(f"{title}: {label}", fontsize=9)
        axis.legend(fontsize=8)
        axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    return path


def write_histograms(rows: list[dict], laws, output: Path) -> list[Path]:
    output = Path(output)
    return [
        _histogram(rows, laws, "min_clearance_moving", "minimum clearance moving (m)",
                   "Closest a moving robot came to a true body", output / "hist_clearance.png"),
        _histogram(rows, laws, "progress", "progress (path cycles)", "Progress",
                   output / "hist_progress.png"),
        _histogram(rows, laws, "time_stopped", "time stopped (s)", "Time stopped",
                   output / "hist_stopped.png"),
    ]


def report_lines(spec: CampaignSpec, rows: list[dict], executions=()) -> list[str]:
    """The Markdown of ``report.md``; ``executions``: ``runner.read_executions`` of the
    output folder (the wall time of each run of the campaign into it)."""
    percent = "/".join(f"p{p}" for p in PERCENTILES).replace("p0/", "min/").replace(
        "/p100", "/max")
    lines = [f"# Campaign {spec.name}", "",
             f"{spec.draws} draws (seed {spec.seed}) of {spec.duration:g} s on "
             f"`{spec.base_scenario}`, laws {', '.join(spec.laws)}. Contacts are with a moving "
             "robot; the bound is the Clopper-Pearson one-sided 95 % upper confidence bound on "
             f"the rate of runs with one. Distributions: {percent} over the runs (a run whose "
             "robot never moved has no clearance while moving and is left out of that one).",
             ""]
    header = ("law", "runs", "errors", "contact moving", "rate bound (95 %)", "contact at rest",
              f"min clearance moving (m), {percent}", f"progress (cycles), {percent}",
              f"time stopped (s), {percent}")
    for group in GROUPS:
        if not any(r["group"] == group for r in rows):
            continue
        lines += [f"## Draws {GROUP_TITLES[group]}", "",
                  "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for law in spec.laws:
            s = law_summary(rows, law, group)
            never = f" ({s['never_moved']} never moved)" if s["never_moved"] else ""
            lines.append(f"| {law} | {s['runs']} | {s['errors']} | {s['contacts_moving']} | "
                         f"{s['upper_bound']:.4f} | {s['contacts_at_rest']} | {s['clearance']}"
                         f"{never} | {s['progress']} | {s['stopped']} |")
        lines.append("")
    errors = [r for r in rows if r["status"] != "ok"]
    if errors:
        lines += ["## Errors", ""]
        lines += [f"- draw {r['draw']}, {r['law']}: {r['error']}" for r in errors[:20]]
        if len(errors) > 20:
            lines.append(f"- ... and {len(errors) - 20} more (runs.csv)")
        lines.append("")
    if spec.worst:
        lines += ["## Worst draws", "",
                  "Replay one with `hrc-drake simulate worst/<file>` (same metrics).", "",
                  "| file | group | min clearance moving (m) | progress (cycles) | "
                  "time stopped (s) | workers (scripted + clips) |", "|---|---|---|---|---|---|"]
        for law in spec.laws:
            ranks = {"clearance": 0, "progress": 0}
            for kind, r in worst_draws(rows, law, spec.worst):
                ranks[kind] += 1
                lines.append(f"| `{law}_{kind}_{ranks[kind]}_draw{r['draw']:04d}.yaml` | "
                             f"{r['group']} | {r['min_clearance_moving']:.3f} | "
                             f"{r['progress']:.3f} | {r['time_stopped']:.2f} | "
                             f"{r['scripted']} + {r['clips']} |")
        lines.append("")
    ok = [r for r in rows if r["status"] == "ok"]
    if ok:
        simulated = sum(r["duration"] for r in ok)
        lines += [f"{len(rows)} runs, {simulated:.0f} s simulated; per run "
                  f"{np.mean([r['wall_time'] for r in ok]):.1f} s of wall time and "
                  f"{np.mean([r['cpu_time'] for r in ok]):.1f} s of CPU on average.", ""]
    for execution in executions:
        minutes = execution["wall_time"] / 60.0
        rate = execution["tasks"] / minutes if minutes > 0 else math.nan
        lines.append(f"- {execution['started_utc']}: {execution['tasks']} runs on "
                     f"{execution['workers']} Dask workers in {execution['wall_time']:.0f} s, "
                     f"{rate:.1f} runs per minute")
    if executions:
        lines.append("")
    return lines


def write_report(spec: CampaignSpec, rows: list[dict], output: Path) -> dict:
    """Write everything (module docstring) from ``rows`` and the executions recorded in
    ``output``; returns the paths."""
    from hrc_drake.campaign.runner import read_executions

    output = Path(output)
    report = output / "report.md"
    report.write_text("\n".join(report_lines(spec, rows, read_executions(output))) + "\n")
    return {"report": report, "histograms": write_histograms(rows, spec.laws, output),
            "worst": write_worst(spec, rows, output)}
