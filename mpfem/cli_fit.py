"""``mpfem fit HISTORY --law LAW``: fit a compaction law to a run's density-pressure history."""

from __future__ import annotations

import argparse
import json

from mpfem.cli_pack import non_negative_float, positive_float
from mpfem.fits import COMPACTION_LAWS, FitResult, fit_history, history_path

STAGES = ("load", "hold", "release", "all")


def add_fit_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``mpfem fit``."""
    fit = sub.add_parser(
        "fit",
        help="fit a compaction law (Heckel, double-log, Panelli-Ambrozio) to a run's history",
        description="Fit relative density against punch pressure from a run's history.csv "
        "(loading rows by default): heckel ln(1/(1-rho)) = K P + A; doublelog "
        "m log10 ln[(1-rho0) rho/((1-rho) rho0)] = log10 P - log10 M; panelli "
        "ln(1/(1-rho)) = A sqrt(P) + B. Pressures in MPa. Prints the parameters with "
        "confidence intervals, R^2 and the points used and dropped.",
    )
    fit.add_argument("history", help="history.csv, or a run's output folder holding it")
    fit.add_argument("--law", choices=sorted(COMPACTION_LAWS), required=True, help="compaction law")
    fit.add_argument("--rho-min", type=positive_float, help="fit only rho >= this")
    fit.add_argument("--rho-max", type=positive_float, help="fit only rho <= this")
    fit.add_argument("--p-min", type=non_negative_float, help="fit only P >= this, MPa")
    fit.add_argument("--p-max", type=non_negative_float, help="fit only P <= this, MPa")
    fit.add_argument(
        "--rho0",
        type=positive_float,
        help="initial relative density of the double-log law (default: the first row's)",
    )
    fit.add_argument(
        "--stage", choices=STAGES, default="load", help="history rows to fit (default: load)"
    )
    fit.add_argument(
        "--confidence",
        type=positive_float,
        default=0.95,
        help="two-sided confidence level of the intervals (default: 0.95)",
    )
    fit.add_argument("--json", action="store_true", help="print the fit as JSON")


def run_fit(args: argparse.Namespace) -> None:
    """Fit the law named by ``args.law`` and print a table, or JSON with ``--json``."""
    path = history_path(args.history)
    stage = None if args.stage == "all" else args.stage
    result = fit_history(
        path,
        COMPACTION_LAWS[args.law],
        stage=stage,
        initial_density=args.rho0,
        rho_min=args.rho_min,
        rho_max=args.rho_max,
        p_min=args.p_min,
        p_max=args.p_max,
        confidence=args.confidence,
    )
    if args.json:
        print(json.dumps({"history": str(path), "stage": args.stage, **result.to_dict()}, indent=2))
    else:
        print(fit_table(result, f"{path} (stage {args.stage})"))


def fit_table(result: FitResult, source: str) -> str:
    """A readable summary of a fit: parameters with intervals and units, R^2, points used."""
    reasons = ", ".join(f"{k}: {v}" for k, v in result.dropped.items() if v)
    d = result.to_dict()
    (rho_lo, rho_hi), (p_lo, p_hi) = d["relative_density_range"], d["pressure_range_MPa"]
    lines = [
        f"law        {result.law.name}: {result.law.equation}",
        f"history    {source}",
        f"points     {result.n_used} used, {result.n_dropped} dropped"
        + (f" ({reasons})" if reasons else ""),
        f"range      rho {rho_lo:.6g} to {rho_hi:.6g}, P {p_lo:.6g} to {p_hi:.6g} MPa",
    ]
    if result.initial_density is not None:
        lines.append(f"rho0       {result.initial_density:.6g}")
    level = f"{100 * result.confidence:g}% interval"
    lines.append(f"{'parameter':<10} {'value':>13}   {level:<29} unit")
    for p in result.parameters:
        interval = f"[{p.lower:.6g}, {p.upper:.6g}]"
        lines.append(f"{p.name:<10} {p.value:>13.6g}   {interval:<29} {p.unit}")
    lines.append(f"R^2        {result.r_squared:.6f}")
    lines.append(f"intervals  {result.law.interval_method}")
    return "\n".join(lines)
