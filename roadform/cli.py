"""Command line: ``roadform`` (also ``python -m roadform``).

``roadform`` alone runs the main job on the built-in EBZ200 preset: it prints
the derived boom dynamics and simulates a swing, saving a plot.
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

from . import __version__
from .config import RoadheaderConfig, load_config
from .errors import RoadformError
from .presets import PRESETS, get_preset
from .swing import HarmonicLoad, simulate_swing

#: Illustrative moment for the swing demo, until the pick-load model lands:
#: a mean 200 kN m (a lift force of about 48 kN at l = 4.2 m) with a 100 kN m
#: ripple at 2.3 Hz (46 rpm x 3 cutting lines).  Not the paper's load.
DEMO_LOAD = HarmonicLoad(constant=2.0e5, amplitudes=[1.0e5], frequencies=[2.3])

COMMANDS = ("swing", "preset")


def _config_from(args: argparse.Namespace) -> RoadheaderConfig:
    return load_config(args.config) if args.config else get_preset(args.preset)


def dynamics_report(config: RoadheaderConfig) -> str:
    """Text table of the derived boom dynamics (MODEL.md sec. 5 and 9)."""
    d = config.dynamics
    rows = [
        ("J, inertia about the lift pivot (Eq. 7)", f"{d.inertia:.6g} kg m^2", "paper: 63945"),
        ("k_h, hydraulic spring (Eq. 3-4)", f"{d.hydraulic_stiffness:.6g} N/m", "paper: 511.18 'MPa/m'"),
        ("S = V_t / A_p, stroke (Eq. 4)", f"{d.stroke:.4f} m", ""),
        ("k = lr^2 cos(theta3) k_h (Eq. 8)", f"{d.rotational_stiffness:.6g} N m/rad", ""),
        ("c = lr^2 cos(theta3) c_h (Eq. 8)", f"{d.rotational_damping:.6g} N m s/rad", ""),
        ("natural frequency f_n", f"{d.natural_frequency:.4f} Hz", ""),
        ("damping ratio zeta", f"{d.damping_ratio:.4g}", ""),
        ("static compliance 1/k", f"{d.static_compliance:.4g} rad/(N m)", ""),
    ]
    width = max(len(r[0]) for r in rows)
    lines = [f"Boom dynamics of {config.name}"]
    lines += [f"  {name:<{width}}  {value:<24} {note}".rstrip() for name, value, note in rows]
    if d.damping_ratio < 1e-3:
        lines.append(f"  note: zeta = {d.damping_ratio:.2g}: the model is all but undamped; "
                     "free vibration at f_n does not decay")
    return "\n".join(lines)


def run_swing(args: argparse.Namespace) -> int:
    config = _config_from(args)
    print(f"roadform {__version__}: boom swing of {config.name} (MODEL.md sec. 5)\n")
    print(dynamics_report(config))
    t_eval = np.linspace(0.0, args.duration, max(2, int(round(args.duration * 1000)) + 1))
    result = simulate_swing(config, (0.0, args.duration), DEMO_LOAD, t_eval=t_eval,
                            rtol=args.rtol, atol=1e-9)
    static = DEMO_LOAD.constant * config.dynamics.static_compliance
    print(f"\nSwing from rest under an illustrative load (not the paper's): {DEMO_LOAD!r}")
    print(f"  swing range           {result.min_swing_deg:+.4f} .. {result.max_swing_deg:+.4f} deg")
    print(f"  static deflection     {math.degrees(static):+.4f} deg (mean moment x compliance)")
    print(f"  solver                {result.naccept} steps, {result.nreject} rejected, "
          f"{result.nfev} evaluations (rtol {args.rtol:g})")
    if not args.no_plot:
        try:
            fig = result.plot(title=f"{config.name}: boom swing under an illustrative harmonic moment")
        except ImportError as exc:
            print(f"\nplot skipped: {exc}")
        else:
            os.makedirs(args.out, exist_ok=True)
            path = os.path.join(args.out, "swing.png")
            fig.savefig(path, dpi=120)
            print(f"\nplot saved to {path}")
    return 0


def run_preset(args: argparse.Namespace) -> int:
    sys.stdout.write(get_preset(args.name).to_toml())
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="roadform",
        description="Roadway contour formed by a roadheader's cutting head. Without a command, "
                    "runs 'swing' on the EBZ200 preset.")
    parser.add_argument("--version", action="version", version=f"roadform {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    swing = sub.add_parser("swing", help="derived boom dynamics and a simulated swing (default)",
                           description="Print the derived boom dynamics and simulate a swing "
                                       "under an illustrative load, saving a plot.")
    source = swing.add_mutually_exclusive_group()
    source.add_argument("--preset", default="ebz200", choices=sorted(PRESETS),
                        help="built-in configuration (default: ebz200)")
    source.add_argument("--config", metavar="FILE.toml", help="configuration file")
    swing.add_argument("--duration", type=float, default=2.0, help="simulated time, s (default 2)")
    swing.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    swing.add_argument("--out", default="roadform-out", help="output folder (default roadform-out)")
    swing.add_argument("--no-plot", action="store_true", help="do not save a plot")
    swing.set_defaults(func=run_swing)

    preset = sub.add_parser("preset", help="print a preset as TOML",
                            description="Print a built-in configuration as TOML.")
    preset.add_argument("name", choices=sorted(PRESETS))
    preset.set_defaults(func=run_preset)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``roadform`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or (argv[0] not in COMMANDS and argv[0] not in ("-h", "--help", "--version")):
        argv = ["swing", *argv]
    args = build_parser().parse_args(argv)
    if getattr(args, "duration", 1.0) <= 0 or not math.isfinite(getattr(args, "duration", 1.0)):
        print("roadform: error: --duration must be a positive number of seconds", file=sys.stderr)
        return 2
    try:
        return args.func(args)
    except (RoadformError, OSError) as exc:
        print(f"roadform: error: {exc}", file=sys.stderr)
        return 1
