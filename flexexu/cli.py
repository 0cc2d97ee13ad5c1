"""Command-line interface: ``flexexu modes | run | calibrate | validate | bench``.

Bad input ends with exit code 2 and one line on stderr naming the parameter; a failed
solve ends with exit code 1 and says so. Nothing needs a display.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from contextlib import ExitStack

from flexexu import __version__, staging
from flexexu.errors import InputError, Interrupted, SolverError, note, take_noted
from flexexu.mechanisms import MODELS, replay
from flexexu.mechanisms import static as _static
from flexexu._checks import require_int_at_least, require_output_file
from flexexu.results import json_text

__all__ = ["UsageError", "main"]


class UsageError(InputError):
    """Bad command-line input (exit code 2)."""


HELP_WIDTH = 100
"""Widest line of ``-h`` output (columns); narrower terminals get their own width."""


class _HelpFormatter(argparse.HelpFormatter):
    """Help that states each option's default and fits in :data:`HELP_WIDTH` columns.

    The default is appended as ``(default: X)`` unless the help already says it, the option is
    a flag (``store_true``), or there is no default (None). Long metavars of ``nargs="+"``
    options are shown as ``X ...`` so that no usage line is wider than the limit.
    """

    def __init__(self, prog: str, indent_increment: int = 2, max_help_position: int = 28,
                 width: int | None = None):
        import shutil

        if width is None:
            width = min(HELP_WIDTH, shutil.get_terminal_size().columns - 2)
        super().__init__(prog, indent_increment, max_help_position, max(width, 40))

    def _get_help_string(self, action: argparse.Action) -> str:
        help_text = action.help or ""
        default = action.default
        shown = ("default" in help_text or default is None or default is argparse.SUPPRESS
                 or isinstance(default, bool) or not action.option_strings)
        return help_text if shown else f"{help_text} (default: %(default)s)"

    def _format_args(self, action: argparse.Action, default_metavar: str) -> str:
        if action.nargs == argparse.ONE_OR_MORE and default_metavar is not None:
            metavar = self._metavar_formatter(action, default_metavar)(1)[0]
            if isinstance(metavar, str) and len(metavar) > 10:
                return f"{metavar} ..."
        return super()._format_args(action, default_metavar)


class _Parser(argparse.ArgumentParser):
    """argparse that reports an error as one line and exit code 2 (no usage dump); its help
    shows every option's default (:class:`_HelpFormatter`)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        raise UsageError(message)


def _print_table(headers: list[str], rows: list[list[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)]
    print("  ".join(h.rjust(w) for h, w in zip(headers, widths)))
    for r in rows:
        print("  ".join(c.rjust(w) for c, w in zip(r, widths)))


PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".eps", ".ps")
"""File types ``--plot`` writes (matplotlib's formats)."""


def _cmd_modes(args: argparse.Namespace) -> int:
    if args.plot is not None:  # checked before any work; written whole or not at all
        require_output_file("--plot", args.plot)
        if args.plot.suffix.lower() not in PLOT_SUFFIXES:
            raise UsageError(f"--plot = {str(args.plot)!r}: give a file ending in "
                             f"{', '.join(PLOT_SUFFIXES)}")
    if args.model is None and args.params is not None:  # a mechanism file
        from flexexu.mechanisms.frequencies import file_modes_cli

        return file_modes_cli(args)
    args.elements_given = args.elements is not None
    if args.method is None:
        args.method = ("fem" if args.spin is not None else "amm") if args.model is None else "lagrange-amm"
    if args.elements is None:
        args.elements = 8 if args.model is None else 4
    if args.model is None and args.method == "amm" and args.modes is not None:
        raise UsageError("--modes applies to a --model; a single link's amm uses --count")
    from flexexu.beam import BeamProperties, TipBody
    from flexexu.analysis.modal import link_modes

    if args.spin is None and args.plane is not None:
        raise UsageError("--plane applies with --spin")
    if args.model is not None:
        if args.spin is not None:
            raise UsageError("--spin applies to a single link (mechanisms: "
                             "flexexu.reference.lagrange.steady_motion_modes in Python)")
        return _mechanism_modes(args)
    missing = [n for n in ("length", "rhoA", "EI") if getattr(args, n) is None]
    if missing:
        raise UsageError(f"--{missing[0]} is required for a single-link modal analysis")
    beam = BeamProperties(length=args.length, rhoA=args.rhoA, EI=args.EI, EA=args.EA)
    tip = TipBody(mass=args.tip_mass, inertia=args.tip_inertia, first_moment=args.tip_moment)
    if args.spin is not None:
        from flexexu.analysis.modal import spinning_link_modes

        result = spinning_link_modes(beam, args.spin, plane=args.plane or "in", method=args.method,
                                     count=args.count, elements=args.elements, tip=tip)
    else:
        result = link_modes(beam, tip, method=args.method, count=args.count, elements=args.elements)
    if args.plot:
        from flexexu.plotting import plot_modal_result

        with staging.staged_file(args.plot) as tmp:
            plot_modal_result(result, tmp, title=f"Clamped link, {args.method}: "
                              f"l={beam.length} m, ρA={beam.rhoA} kg/m, EI={beam.EI} N m²")
    if args.json:
        print(json_text(result.to_dict(), reasons={}))
        return 0
    headers = ["mode"] + (["beta"] if result.beta is not None else []) + ["omega [rad/s]", "f [Hz]"]
    rows = []
    for i, (w, f) in enumerate(zip(result.omega_rad_s, result.frequency_hz)):
        row = [str(i + 1)]
        if result.beta is not None:
            row.append(f"{result.beta[i]:.6f}")
        rows += [row + [f"{w:.6g}", f"{f:.6g}"]]
    desc = {"amm": "assumed modes (exact frequency equation)", "fem": "Hermite cubic FEM",
            "ancf": "Exudyn ANCFCable2D"}.get(args.method, args.method)
    if args.spin is not None:
        desc = (f"{result.method}, spinning at {args.spin} rad/s, "
                f"{'in the plane of rotation' if result.info['plane'] == 'in' else 'flapwise'}")
    extra = f", {result.elements} elements" if result.elements else ""
    print(f"# {desc}{extra}; tip: Mp={tip.mass} kg, Jp={tip.inertia} kg m², MDp={tip.first_moment} kg m")
    if len(rows) < args.count:
        print(f"# only {len(rows)} modes exist with {result.elements} elements (--count {args.count})")
    _print_table(headers, rows)
    if args.plot:
        print(f"# plot written to {args.plot}")
    return 0


def load_model(name: str):
    """The registered mechanism ``name`` (:func:`flexexu.mechanisms.load`)."""
    from flexexu.mechanisms import load

    try:
        return load(name)
    except InputError as exc:
        raise UsageError(str(exc)) from None


def _folder(text: str) -> Path:
    """``--out`` of a run: a folder name (not empty)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is empty; give a folder")
    return Path(text)


def _model_parser(name: str, module) -> _Parser:
    p = _Parser(prog=f"flexexu run {name}", description=(module.__doc__ or "").strip().split("\n")[0])
    p.add_argument("--out", type=_folder, help="folder for summary.json, CSV and PNG plots "
                   "(written under a temporary name beside it, moved into place when complete)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    replay.add_run_options(p)
    module.add_arguments(p)
    return p


def _cmd_run(args: argparse.Namespace) -> int:
    _PHASE[0] = f"loading the model {args.model}"
    module = load_model(args.model)
    margs = _model_parser(args.model, module).parse_args(args.rest)
    _PHASE[0] = f"running {args.model}"
    with ExitStack() as stack:  # --out: written as a whole or not at all (flexexu.staging)
        if margs.out is not None:
            margs.out = stack.enter_context(staging.staged_dir(margs.out))
        with replay.run_outputs(margs):
            code = int(module.cli(margs) or 0)
        _PHASE[0] = f"moving the outputs of {args.model} into place"
    return code


def _calibratable() -> list[str]:
    """Registered models that have a calibration (``calibrate_cli``), found without importing
    them: the registry's modules are scanned for the function's definition."""
    import importlib.util

    names = []
    for name, module in MODELS.items():
        spec = importlib.util.find_spec(module)
        paths = [Path(spec.origin)] if spec and spec.origin else []
        if spec and spec.submodule_search_locations:
            paths = list(Path(next(iter(spec.submodule_search_locations))).glob("*.py"))
        if any("def calibrate_cli" in p.read_text(encoding="utf-8") for p in paths):
            names.append(name)
    return names


def _cmd_calibrate(args: argparse.Namespace) -> int:
    module = load_model(args.model)
    if not hasattr(module, "calibrate_cli"):
        raise UsageError(f"model {args.model!r} has no calibration; allowed: "
                         f"{', '.join(_calibratable())}")
    p = _Parser(prog=f"flexexu calibrate {args.model}")
    p.add_argument("--json", action="store_true", help="print the result as JSON on stdout")
    module.add_calibrate_arguments(p)
    cargs = p.parse_args(args.rest)
    if getattr(cargs, "write", None) is not None:  # checked before the fit
        require_output_file("--write", cargs.write)
    _PHASE[0] = f"calibrating {args.model}"
    return int(module.calibrate_cli(cargs) or 0)


EXPECTED_DURATION = {"bench": "about 5 min", "validate": "about 6 min"}
"""Wall time of the full ``bench`` and ``validate`` on the 2-core development machine (told
on stderr before they start)."""


def _cmd_bench(args: argparse.Namespace) -> int:
    from flexexu import bench

    full = not any(getattr(args, k, None) for k in ("quick", "only", "repeats", "elements",
                                                      "end_time", "profiles"))
    if full:  # the default, complete benchmark (options: checked by bench itself)
        print(f"flexexu bench: the full benchmark takes {EXPECTED_DURATION['bench']} (--quick "
              "is shorter)", file=sys.stderr, flush=True)
    return int(bench.cli(args) or 0)


def _cmd_validate(args: argparse.Namespace) -> int:
    from flexexu.validation import run_suite

    if not (args.quick or args.only):
        print(f"flexexu validate: the full suite takes {EXPECTED_DURATION['validate']} (--quick "
              "is the short CI subset)", file=sys.stderr, flush=True)
    _PHASE[0] = "running the validation suite"
    with staging.staged_dir(args.out) as tmp:  # the report folder: as a whole or not at all
        summary = run_suite(tmp, quick=args.quick, only=args.only, suite_dir=args.suite_dir)
        _PHASE[0] = "moving the validation report into place"
    print(f"validation {'passed' if summary['passed'] else 'FAILED'}: {summary['n_checks']} checks, "
          f"{summary['n_failed']} failed, {summary['n_comparisons']} comparisons; "
          f"report: {Path(args.out) / 'report.html'}")
    return 0 if summary["passed"] else 1


def _mechanism_modes(args: argparse.Namespace) -> int:
    from flexexu.mechanisms.frequencies import mechanism_frequencies, read_params_file

    q = None
    if args.q is not None:
        try:
            q = [float(v) for v in args.q.split(",")]
        except ValueError:
            raise UsageError(f"--q = {args.q!r}: give joint angles [rad] as a,b,c") from None
    if args.modes is not None and args.elements_given:
        raise UsageError("give either --elements (fem, ancf) or --modes (amm), not both")
    n = require_int_at_least(f"--{'modes' if args.modes is not None else 'elements'}",
                             args.modes if args.modes is not None else args.elements, 1)
    params = read_params_file(args.params) if args.params else None
    result = mechanism_frequencies(args.model, args.method, q=q, joints=args.joints,
                                   count=args.count, n=n, params=params)
    if args.json:
        print(json_text(result.to_dict(), reasons={}))
        return 0
    print(f"# {args.model}, {args.method}, joints {args.joints}, n = {n}")
    _print_table(["mode", "omega [rad/s]", "f [Hz]"],
                 [[str(i + 1), f"{w:.6g}", f"{f:.6g}"]
                  for i, (w, f) in enumerate(zip(result.omega_rad_s, result.frequency_hz))])
    return 0


def _build_parser() -> _Parser:
    p = _Parser(prog="flexexu", description="Flexible-link manipulators on Exudyn, validated.")
    p.add_argument("--version", action="version", version=f"flexexu {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True

    m = sub.add_parser("modes", help="natural frequencies of a link with a tip body, or of a "
                       "whole mechanism (--model)")
    m.add_argument("--length", type=float, help="link length l [m] (> 0)")
    m.add_argument("--rhoA", type=float, help="mass per length ρA [kg/m] (> 0)")
    m.add_argument("--EI", type=float, help="bending stiffness EI [N m²] (> 0)")
    m.add_argument("--EA", type=float, default=1.0e7, help="axial stiffness EA [N] (ancf only)")
    m.add_argument("--tip-mass", type=float, default=0.0, help="tip mass Mp [kg] (>= 0)")
    m.add_argument("--tip-inertia", type=float, default=0.0,
                   help="tip rotary inertia Jp about the beam end [kg m²] (>= 0)")
    m.add_argument("--tip-moment", type=float, default=0.0,
                   help="tip first moment MDp about the beam end [kg m] (MDp² <= Mp·Jp)")
    m.add_argument("--method", default=None,
                   help="amm | fem | ancf (a link; default amm), lagrange-amm | lagrange-fem | "
                        "ancf (a --model; default lagrange-amm)")
    m.add_argument("--elements", type=int, default=None, help="elements per link (fem, ancf; "
                   ">= 1; default 8 for a link, 4 for a mechanism)")
    m.add_argument("--model", help="a whole mechanism instead of a link: three-r-arm | solar-panel")
    m.add_argument("--params", type=Path, help="TOML parameter file of the --model; without "
                   "--model a mechanism file (any serial arm, see the README)")
    m.add_argument("--q", help="configuration: joint angles [rad], comma separated")
    m.add_argument("--joints", default="locked", help="locked | free (with --model)")
    m.add_argument("--modes", type=int, help="assumed modes per link (lagrange-amm)")
    m.add_argument("--count", type=int, default=4, help="number of modes (>= 1)")
    m.add_argument("--spin", type=float, help="hub rate W [rad/s]: modes of the link spinning "
                   "steadily about its root (centrifugal stiffening, spin softening, Coriolis); "
                   "--method fem (default with --spin) | lagrange-amm | lagrange-fem | ancf; "
                   "--elements = elements or assumed modes")
    m.add_argument("--plane", choices=("in", "out"), default=None,
                   help="with --spin: in the plane of rotation (default) or out of it (flapwise)")
    m.add_argument("--json", action="store_true", help="print one JSON object")
    m.add_argument("--plot", type=Path, help="write a PNG of frequencies and mode shapes")
    m.set_defaults(func=_cmd_modes)

    r = sub.add_parser("run", help="run a worked model: " + ", ".join(MODELS))
    r.add_argument("model", help="one of: " + ", ".join(MODELS))
    r.add_argument("rest", nargs=argparse.REMAINDER, help="model options (flexexu run MODEL -h)")
    r.set_defaults(func=_cmd_run)

    c = sub.add_parser("calibrate", help="fit a model's unknown parameters to targets")
    c.add_argument("model", help="one of: " + ", ".join(_calibratable()))
    c.add_argument("rest", nargs=argparse.REMAINDER, help="calibration options")
    c.set_defaults(func=_cmd_calibrate)

    b = sub.add_parser("bench", help="benchmarks: simulated seconds per wall second, etc.")
    from flexexu import bench as _bench  # light: no Exudyn/numpy at import

    _bench.add_arguments(b)
    b.set_defaults(func=_cmd_bench, bench_parser=b)

    replay.add_view_parser(sub)

    _static.add_parser(sub)  # flexexu static (flexexu.mechanisms.static)
    v = sub.add_parser("validate", help="run the cross-check suite and write the report")
    v.add_argument("--out", type=_folder, required=True, help="output folder for the report "
                   "(written under a temporary name beside it, moved into place when complete)")
    v.add_argument("--quick", action="store_true", help="the quick subset (CI)")
    v.add_argument("--only", nargs="+", help="run only these studies (by name)")
    v.add_argument("--suite-dir", type=Path, help="folder of validation/check_*.py files")
    v.set_defaults(func=_cmd_validate)
    return p


_PHASE = ["reading the command line"]  # where the CLI is, for an interruption report


def _on_signal(signum, frame):
    """SIGINT/SIGTERM: raise :class:`~flexexu.errors.Interrupted` (noted, so that a solve it
    stops reports it as such); a second signal during the unwinding gets the default action."""
    import signal

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)
    exc = Interrupted(signum)
    note(exc)
    raise exc


def _one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (Exudyn's messages span several, with banners)."""
    lines = [ln.strip() for ln in str(exc).splitlines()]
    return " ".join(ln for ln in lines if ln and set(ln) - set("*=-")) or type(exc).__name__


def _where(exc: BaseException) -> str:
    """The innermost flexexu function of the traceback (outside this module), e.g.
    ``flexexu.plant.runner._solve_segment``."""
    import traceback

    root = Path(__file__).resolve().parent
    where = None
    for fs in traceback.extract_tb(exc.__traceback__):
        path = Path(fs.filename).resolve()
        if root in path.parents and path.name != "cli.py":
            mod = ".".join(path.relative_to(root.parent).with_suffix("").parts)
            where = f"{mod.removesuffix('.__init__')}.{fs.name}"
    return f" in {where}" if where else ""


def _is_linalg_error(exc: BaseException) -> bool:
    """True for numpy's and scipy's LinAlgError (numpy is loaded if a solver ran)."""
    numpy = sys.modules.get("numpy")
    return numpy is not None and isinstance(exc, numpy.linalg.LinAlgError)


def _interrupted(exc: Interrupted) -> int:
    from flexexu import staging

    written = staging.unfinished() or "no output files were being written"
    print(f"flexexu: interrupted by {exc.signal_name} while {_PHASE[0]}{_where(exc)}; "
          f"{written}", file=sys.stderr)
    return exc.exit_code


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code.

    0 ok; 1 a failed solve (:class:`~flexexu.errors.SolverError`) or an internal error; 2 bad
    input (:class:`~flexexu.errors.InputError`, or a path that cannot be read or written);
    130 interrupted (SIGINT, Ctrl-C); 143 terminated (SIGTERM) — also when the signal stops a
    solve, an import or the writing of outputs (the line says where, and what was written).
    Each failure is one line on stderr, and no RuntimeWarning reaches it; set
    ``FLEXEXU_DEBUG=1`` to get the traceback of an internal error instead.
    """
    import os
    import signal
    import threading
    import warnings

    signals = (signal.SIGINT, signal.SIGTERM)
    main_thread = threading.current_thread() is threading.main_thread()
    # an inherited SIG_IGN (a background job, nohup) is respected, as Python itself does
    signals = tuple(s for s in signals if signal.getsignal(s) is not signal.SIG_IGN)
    previous = [signal.signal(s, _on_signal) for s in signals] if main_thread else []
    _PHASE[0] = "reading the command line"
    take_noted()
    try:
        with warnings.catch_warnings():
            # overflow/invalid-value warnings of extreme inputs: the checks report those
            warnings.simplefilter("ignore", RuntimeWarning)
            parser = _build_parser()
            args = parser.parse_args(argv)
            _PHASE[0] = f"running {args.command}"
            return int(args.func(args) or 0)
    except Interrupted as exc:
        return _interrupted(exc)
    except KeyboardInterrupt as exc:  # not through our handler (e.g. a non-main thread)
        return _interrupted(Interrupted(signal.SIGINT).with_traceback(exc.__traceback__))
    except InputError as exc:  # UsageError is an InputError
        print(f"flexexu: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path given on the command line cannot be read or written
        where = f" {exc.filename}" if exc.filename else ""
        print(f"flexexu: error: cannot access{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except UnicodeDecodeError as exc:  # a reader that does not name its file
        print(f"flexexu: error: a file given is not UTF-8 text ({exc.reason} at byte "
              f"{exc.start})", file=sys.stderr)
        return 2
    except SolverError as exc:
        print(f"flexexu: failed: {_one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: one line, unless debugging
        if _is_linalg_error(exc):  # a singular or non-convergent matrix: a failed solve
            print(f"flexexu: failed: linear algebra of the model failed ({_one_line(exc)}); "
                  "are the parameters degenerate (zero or denormal stiffness, mass)?",
                  file=sys.stderr)
            return 1
        if os.environ.get("FLEXEXU_DEBUG"):
            raise
        print(f"flexexu: internal error ({type(exc).__name__}): {_one_line(exc)} "
              "(FLEXEXU_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 1
    finally:
        take_noted()
        staging.unfinished()  # forget what this call's stages left (reported above)
        for s, p in zip(signals, previous):
            signal.signal(s, p)


if __name__ == "__main__":
    sys.exit(main())
