"""`bodyschema` (also `python -m suite`): list, learners, robots, run, data check, plot, report,
view.

Commands that run nothing (list, learners, robots, cache info, --help, --version) import neither
scikit-learn, matplotlib, pandas, MuJoCo nor the protocols and learners: every import of those is
inside the command that needs it (tests/test_cli_manners.py checks it)."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from ..protocol import SCALES, UsageError

EXIT_USAGE = 2
EXIT_BROKEN_PIPE = 141   # 128 + SIGPIPE, what a shell reports for a process whose reader left
# the packages of the `dask` extra (pyproject.toml), installable wherever the suite is installed
DASK_HINT = "pip install 'distributed>=2024.1'"
PROJECT = "bodyschema-suite"


def default_out(scale: str, custom_learners: bool) -> Path:
    """Full-scale runs of a protocol's own learners go to results/ (committed); anything else to
    a git-ignored folder so it never overwrites the reproduction."""
    if scale == "full" and not custom_learners:
        return Path("results")
    return Path("results") / ("_custom" if custom_learners else f"_{scale}")


def cmd_list(args) -> int:
    import protocols
    for pid, p in protocols.catalogue().items():   # the committed listing: nothing imported
        print(f"{pid:12s} {p.title}  [{p.thesis_ref}]")
    return 0


def cmd_learners(args) -> int:
    import learners
    for name, ep in learners.available().items():
        try:
            desc = learners.describe(name)
        except Exception as exc:  # a broken plug-in is listed, not fatal
            desc = f"(cannot load: {exc})"
        print(f"{name:14s} {desc}  [{ep.value}]")
    return 0


def cmd_robots(args) -> int:
    listing = _robot_listing()
    width = max(map(len, listing), default=14)
    for name, (n_dof, description) in listing.items():
        print(f"{name:{width}s} {n_dof:2d} DoF  {description}")
    return 0


def _robot_listing() -> dict:
    """name -> (DoF, description) of the named robots: the committed listing of the robots
    package (robots.LISTING, read without importing MuJoCo), else `robots.available()`."""
    from importlib.util import find_spec

    try:
        spec = find_spec("robots")
        folder = Path(next(iter(spec.submodule_search_locations)))
        listing = json.loads((folder / "catalogue.json").read_text(encoding="utf-8"))
        return {str(n): (int(v[0]), str(v[1])) for n, v in listing.items()}
    except (ImportError, OSError, ValueError, TypeError, AttributeError, IndexError,
            StopIteration):
        import robots
        return {n: (i.n_dof, i.description) for n, i in robots.available().items()}


def parse_overrides(items) -> dict:
    """`key=value` items; a value is read as JSON, else kept as a bare word."""
    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise UsageError(f"--set {item!r}: expected KEY=VALUE")
        try:
            parsed = json.loads(value)
        except json.JSONDecodeError:
            parsed = value
        out[key.strip()] = tuple(parsed) if isinstance(parsed, list) else parsed
    return out


def cmd_run(args) -> int:
    import time

    import protocols
    from .. import runner

    started = time.time()

    targets = list(protocols.available().values()) if args.protocol == "all" else [
        protocols.get(args.protocol)]
    overrides = parse_overrides(args.overrides or [])
    if args.wait is not None and not (math.isfinite(args.wait) and args.wait >= 0):
        raise UsageError(f"--wait must be a finite number of seconds >= 0, got {args.wait}")
    if args.data:
        readers = [pid for pid, p in protocols.available().items() if runner.reads_recording(p)]
        none = [p.id for p in targets if p.id not in readers]
        if none:
            which = (f"{len(none)} of the protocols of 'all' read" if args.protocol == "all"
                     else f"protocol {none[0]!r} reads")
            raise UsageError(f"--data: {which} no recording file; the protocols that read one "
                             f"(run each on its own): {', '.join(readers)}")
        if not Path(args.data).exists():
            raise UsageError(f"--data {args.data}: " + (
                "a broken symbolic link (to {}, which does not exist)".format(
                    os.readlink(args.data)) if Path(args.data).is_symlink()
                else "no such file or folder"))
        overrides["data_path"] = str(Path(args.data).resolve())
    if args.robot is not None:
        if "robot" in overrides and str(overrides["robot"]) != args.robot:
            raise UsageError(f"--robot {args.robot} and --set robot={overrides['robot']} name "
                             "two robots; give one")
        overrides["robot"] = args.robot
    if isinstance(overrides.get("robot"), str) and overrides["robot"].lower().endswith(
            MODEL_FILES):
        # a model file: by its absolute path (workers), its contents key the cells (runner)
        overrides["robot"] = str(Path(overrides["robot"]).resolve())
    custom = bool(args.learner or args.add_learner or overrides)
    out = Path(args.out) if args.out else default_out(args.scale, custom)
    common = dict(scale=args.scale, out_dir=out, jobs=args.jobs, seed=args.seed,
                  learners=args.learner or None, add_learners=args.add_learner or None,
                  overrides=overrides or None,
                  cell_timeout_s=args.cell_timeout, cell_memory_gb=args.cell_memory,
                  command="bodyschema " + " ".join(sys.argv[1:]))
    # runner.prepare checks every input (scale, learners, seed, jobs, limits, output folder, the
    # protocol's parameters); every protocol is prepared before any cell runs
    # `all`: each protocol gets the --set parameters it has (a parameter none has is refused)
    own = runner.shares(targets, args.scale, overrides) if len(targets) > 1 else [overrides]
    cache = None if args.no_cache else _cache()
    try:
        plans = [runner.prepare(proto, **{**common, "overrides": mine or None, "cache": cache})
                 for proto, mine in zip(targets, own)]
    except BaseException:
        if cache is not None:
            cache.close()
        raise
    _say_robots(plans)
    from .. import locks
    if args.scheduler:   # only then: it imports the workers' code (scipy, the learners)
        from .. import cluster

    client = None
    try:
        if args.scheduler:
            cluster.check_scheduler(args.scheduler)
            try:
                import distributed  # noqa: F401
            except ImportError:
                raise UsageError(f"--scheduler needs dask's distributed package: {DASK_HINT}") \
                    from None
        # one writer per output folder: a second run waits (at most --wait seconds)
        lock = locks.output_lock(out, args.wait)
        lock.__enter__()
    except BaseException:
        if cache is not None:
            cache.close()
        raise
    try:   # the scheduler must answer before any cell (within cluster.CONNECT_TIMEOUT_S)
        client = cluster.client_for(args.scheduler, args.jobs)[0] if args.scheduler else None
    except BaseException:
        lock.__exit__(None, None, None)
        if cache is not None:
            cache.close()
        raise
    try:
        if len(plans) == 1:
            results = [runner.run_plan(plans[0], progress=not args.quiet, cache=cache,
                                       scheduler=client)]
            _report(results[0])
        else:
            # one stream of all the protocols' cells, each protocol's outputs written (and
            # reported) as soon as its cells are in
            stats: dict = {}
            with _bar(sum(len(p.cells) for p in plans), "all protocols",
                      not args.quiet) as overall:
                results = runner.run_many(plans, jobs=args.jobs, cache=cache,
                                          scheduler=client, bar=overall,
                                          on_done=_report, stats=stats)
            print(closing_table(results), flush=True)
            if args.protocol == "all":
                from . import costs
                costs.write_run_record(out, results, stats, args, started)
    except runner.Interrupted as exc:
        print(f"bodyschema: {exc}", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            cluster.close(client)
        lock.__exit__(None, None, None)
        if cache is not None:
            cache.close()
    return 0 if all(res.ok for res in results) else 1


MODEL_FILES = (".xml", ".urdf")   # robots.files.FORMATS, without importing MuJoCo


def _say_robots(plans) -> None:
    """A user's robot (a model file, dm_control's, or a named one read with --set ee / meshes):
    what the run makes of it, its end point and how it was chosen first (the manifest has it
    too, `suite.data.robot_notes`)."""
    said = set()
    for plan in plans:
        if not any("robot" in c.p for c in plan.cells):
            continue
        import robots
        from .. import data
        named = robots.available()
        for name, opts in data.distinct_robots(plan.cells):
            if (name, *opts.values()) in said or (
                    name in named and opts["ee"] is None and opts["meshes"] == "load"
                    and not name.startswith(robots.DM_CONTROL)):
                continue
            said.add((name, *opts.values()))
            body = data.robot(name, **opts)
            lines = body.summary()
            if body.end.deepest:
                m = body.model
                sites = [m.site(i).name for i in range(m.nsite) if m.site(i).name != body.site]
                lines.insert(1, "  another end point: --set ee=NAME (a site or body of the model"
                             + (f"; its sites: {', '.join(sites[:12])}" if sites else "") + ")")
            print("\n".join(lines), flush=True)


def _report(res) -> None:
    """A protocol's one-line report, and its failures on stderr (above any progress bar)."""
    from tqdm import tqdm

    from ..outputs import verdict_of
    verdicts = [verdict_of(c) for c in res.claims]
    diverged = sum(v == "diverged" for v in verdicts)
    tqdm.write(f"{res.protocol.id}: {len(res.table)} rows in {res.wall_s:.1f} s -> "
               f"{res.out_dir}/ ; claims reproduced {verdicts.count('holds')}/"
               f"{len(verdicts)} (not evaluable {verdicts.count('not evaluable')}"
               + (f", diverged {diverged}" if diverged else "") + ")"
               + (f"; {res.warnings} warning(s) in {res.out_dir}/warnings.log"
                  if getattr(res, "warnings", 0) else ""), file=sys.stdout)
    if not res.ok:
        tqdm.write(f"{res.protocol.id}: {res.failed_cells} failed cell(s); see "
                   f"{res.out_dir}/summary.md", file=sys.stderr)
        for line in res.failures or ():
            tqdm.write(f"  {line}", file=sys.stderr)
        for err in res.output_errors:
            tqdm.write(f"{res.protocol.id}: {err}", file=sys.stderr)


def closing_table(results) -> str:
    """The table `run all` ends with: per protocol its cells (computed, cached, failed), claims
    reproduced (`outputs.counts_text`, the rule of REPRODUCTION.md), warnings and time; then the
    totals."""
    from ..outputs import counts_text

    head = ("protocol", "cells", "computed", "cached", "failed", "claims reproduced", "warnings",
            "time (s)")
    rows = [(r.protocol.id, r.cells, r.cells - r.cached_cells, r.cached_cells, r.failed_cells,
             counts_text(r.claims) if r.claims else "–", r.warnings, f"{r.wall_s:.1f}")
            for r in results]
    rows.append(("all", *(sum(r[i] for r in rows) for i in range(1, 5)),
                 f"{sum(len(r.claims) and sum(c.get('verdict') == 'holds' for c in r.claims) for r in results)}"
                 f"/{sum(len(r.claims) for r in results)} (every reading)",
                 sum(r[6] for r in rows), f"{sum(r.wall_s for r in results):.1f}"))
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    line = lambda r: "  ".join(str(x).ljust(w) if i in (0, 5) else str(x).rjust(w)  # noqa: E731
                               for i, (x, w) in enumerate(zip(r, widths)))
    return "\n".join([line(head), line(["-" * w for w in widths]), *map(line, rows[:-1]),
                      line(["-" * w for w in widths]), line(rows[-1])])


def _bar(total: int, desc: str, enabled: bool):
    from tqdm import tqdm
    from ..runner import BAR_FORMAT
    return tqdm(total=total, desc=desc, unit="cell", disable=not enabled, dynamic_ncols=True,
                file=sys.stderr, bar_format=BAR_FORMAT)


def _cache():
    from ..cache import CellCache
    return CellCache()


def cmd_cache(args) -> int:
    import protocols
    if args.protocol and args.protocol not in (known := protocols.catalogue()):
        raise UsageError(f"unknown protocol {args.protocol!r}; available: {', '.join(known)}")
    from ..cache import CellCache, folder_origin
    cache = CellCache(keyless=args.action == "clear")  # clearing needs no (intact) key
    try:
        if args.action == "clear":
            n = cache.clear(args.protocol)
            print(f"removed {n} cached cells" + (f" of {args.protocol}" if args.protocol else "")
                  + f" from {cache.folder}")
        else:
            info = cache.info(args.protocol)
            print(f"cache {info['folder']}: {sum(info['cells'].values())} cells, "
                  f"{info['bytes'] / 2**20:.1f} MiB")
            print(f"  location: {folder_origin()} (one per user, shared by every folder; "
                  "BODYSCHEMA_CACHE=DIR chooses another)")
            for pid, n in sorted(info["cells"].items()):
                print(f"  {pid:14s} {n:6d} cells")
            if info["damaged"]:
                print(f"damaged: {len(info['damaged'])} entries fail their integrity check "
                      f"(never used; a run deletes and recomputes them; `bodyschema cache "
                      f"clear` removes them), e.g. {info['damaged'][0]}")
            if info["legacy"]:
                print(f"old-format index {', '.join(info['legacy'])} in {info['folder']} "
                      "(pickles: never read; `bodyschema cache clear` removes it)")
    finally:
        cache.close()
    return 0


def cmd_data_check(args) -> int:
    """What the loader finds in a recording (trials, DoF, time spans and rates, Table 7.1's
    statistics of vision and FK against the ground truth) and its problems; nothing is run."""
    import robots
    from protocols.armar import recording
    from protocols.armar.simulation import channel_stats

    if args.n_learn < 0:
        raise UsageError(f"--n-learn must be a count of samples >= 0, got {args.n_learn}")
    robot = recording.nominal_robot(args.robot, ee=args.ee, meshes=args.meshes)
    try:
        rec = recording.check_recording(args.recording, args.n_learn, robot=robot,
                                        allow_extra=args.allow_extra_columns)
        problems = None
    except recording.RecordingError as exc:
        problems = str(exc)
        try:  # what the loader could read despite the problems (none if the format is wrong)
            rec, _ = recording.load_with_problems(args.recording, robot, True, None)
        except recording.RecordingError:
            rec = None
    print(f"recording {args.recording} checked with robot {robot.name} ({robot.n_dof} DoF)")
    if rec is not None:
        for line in describe_recording(rec, channel_stats):
            print(line)
    if problems is not None:
        print(f"bodyschema: error: {problems}", file=sys.stderr)
        return EXIT_USAGE
    print(_ik_line(args.recording, args.allow_extra_columns, robot))
    print(f"usable: no problems found (n_learn = {args.n_learn})")
    return 0


def _ik_line(path, allow_extra: bool, robot=None) -> str:
    """Whether fig-7.5 can run on the recording at `path` (its IK columns), and what it finds."""
    import numpy as np

    from protocols.armar import data, recording

    try:
        rec, Q_ik = data.joint_recording(path, allow_extra, robot=robot)
    except recording.RecordingError as exc:
        why = str(exc).partition(": ")[2].partition(";")[0]
        return f"fig-7.5: {why} (the IK's joint angles): fig-7.5 refuses this file, the tables " \
               "do not need them"
    shift = np.median(np.degrees(Q_ik - rec.Q), axis=0)
    names = data.ik_columns(rec.Q.shape[1])
    return (f"fig-7.5: IK columns {names[0]} ... {names[-1]} present; median IK - recorded over "
            "all samples, deg: " + ", ".join(f"{v:+.2f}" for v in shift))


def describe_recording(rec, channel_stats) -> list[str]:
    """The lines `data check` prints about a loaded recording."""
    import numpy as np

    lines = [f"{len(rec.trial):,} samples, {len(rec.trials)} trials, {rec.Q.shape[1]} DoF"]
    if rec.extra_columns:
        lines.append(f"columns beyond the format: {', '.join(rec.extra_columns)}")
    lines.append("trial  samples    start s      end s   span s   median step s   rate Hz")
    for k in rec.trials:
        t = rec.time[rec.of(k)]
        step = float(np.median(np.diff(t))) if len(t) > 1 else float("nan")
        lines.append(f"{str(k):>5s} {len(t):8,d} {t[0]:10.3f} {t[-1]:10.3f} {t[-1] - t[0]:8.2f}"
                     f" {step:15.5g} {1.0 / step if step > 0 else float('nan'):9.4g}")
    fk = ("fk columns of the file" if rec.fk_recorded
          else "no fk columns: the nominal model's FK at q1..qN")
    lines.append("against the ground truth (mocap), mm (Table 7.1's statistics):")
    lines.append("channel   mean     median   max      | mean |dx|  mean |dy|  mean |dz|")
    for name, label in (("vision", "vision"), ("fk", "FK")):
        s = channel_stats(rec, name)
        lines.append(f"{label:7s} {s['all']['mean']:8.3f} {s['all']['median']:8.3f} "
                     f"{s['all']['max']:8.3f}   {s['x']['mean']:9.3f}  {s['y']['mean']:9.3f}  "
                     f"{s['z']['mean']:9.3f}")
    lines.append(f"FK: {fk}")
    return lines


def _run_command(pid: str, scale: str, out: Path) -> str:
    """The command that writes a protocol's outputs into `out`."""
    cmd = f"bodyschema run {pid}" + (f" --scale {scale}" if scale != "full" else "")
    return cmd + (f" --out {out}" if out != default_out(scale, False) else "")


def _folder(args) -> Path:
    return Path(args.out) if args.out else default_out(args.scale, False)


def cmd_plot(args) -> int:
    import protocols
    from .. import io, outputs
    from ..table import read_run

    proto = protocols.get(args.protocol)
    out = _folder(args)
    folder = out / proto.id
    if not (folder / "results.csv").is_file():
        raise UsageError(f"no results for {proto.id} in {folder}; run "
                         f"`{_run_command(proto.id, args.scale, out)}` first")
    table, manifest = read_run(folder)
    proto = proto.for_table(table)
    # everything is computed before anything is written
    claims = outputs.evaluate_claims(proto, table, manifest.get("added_learners"))
    summary = outputs.summary_markdown(proto, table, claims, manifest)
    arrays = folder / "artifacts.npz"
    figure = (outputs.draw_figure(proto, table, io.read_arrays(arrays) if arrays.is_file() else {},
                                  manifest.get("scale")) if proto.figure is not None else None)
    io.write_json(folder / "claims.json", {"protocol": proto.id, "scale": manifest.get("scale"),
                                           "claims": claims})
    io.write_text(folder / "summary.md", summary)
    if figure is not None:
        outputs.save_figure(figure, folder / "figure")
    print(f"{proto.id}: figure, claims and summary redrawn from {folder / 'results.csv'}")
    return 0


def cmd_view(args) -> int:
    import protocols
    proto = protocols.get(args.protocol)
    out = _folder(args)
    rrd = out / proto.id / "recording.rrd"
    if not rrd.is_file():
        raise UsageError(f"no recording {rrd} (recordings are not committed); write it with "
                         f"`{_run_command(proto.id, args.scale, out)}`")
    from . import viewer
    if args.web:
        try:
            return viewer.serve_web(rrd, args.port, args.grpc_port, print_only=args.print_only,
                                    host=args.host)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    return viewer.open_native(rrd, print_only=args.print_only)


def cmd_report(args) -> int:
    from .. import io
    from . import html_report, report

    out = _folder(args)
    io.write_text(out / "REPRODUCTION.md", report.reproduction_report(out))
    io.write_text(out / "GALLERY.md", report.gallery(out))
    io.write_text(out / "index.html", html_report.html_report(out))
    wrote = [out / "REPRODUCTION.md", out / "GALLERY.md", out / "index.html"]
    from . import costs
    repo = Path(__file__).resolve().parents[2]
    # the committed results' cost is stated in the README, from their manifests (never typed)
    if out.resolve() == (repo / "results").resolve() and costs.sync_readme(repo / "README.md",
                                                                           out):
        wrote.append(repo / "README.md")
    print(f"wrote {', '.join(map(str, wrote[:-1]))} and {wrote[-1]}")
    return 0


def version() -> str:
    """The installed distribution's version (importlib.metadata), else the checkout's
    pyproject.toml's, else the package's own."""
    from importlib import metadata

    try:
        return metadata.version(PROJECT)
    except metadata.PackageNotFoundError:
        pass
    import re

    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    try:
        text = pyproject.read_text(encoding="utf-8")
    except OSError:
        text = ""
    project = text.partition("[project]")[2].partition("\n[")[0]
    found = re.search(r'^version\s*=\s*"([^"]+)"', project, re.M)
    if found:
        return found.group(1)
    from .. import __version__
    return __version__


class _Help(argparse.RawDescriptionHelpFormatter):
    """Descriptions and examples as written (line breaks kept); an option's default after its
    help, unless the help already names it or there is none to show (None, False)."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (default is None or isinstance(default, bool) or default == argparse.SUPPRESS
                or "default" in text or not action.option_strings):
            return text
        return f"{text} (default: {default})" if text else f"(default: {default})"


class _Version(argparse.Action):
    """--version: the version is looked up only when asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help=None):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog} {version()}")
        parser.exit()


def _sub(sub, name: str, help: str, description: str, examples: str):
    """A subcommand with its one-line help, a description and examples in its --help."""
    import textwrap

    return sub.add_parser(name, help=help, description=textwrap.fill(description, 78),
                          epilog="examples:\n" + "\n".join(
                              f"  {line}" for line in examples.strip().splitlines()),
                          formatter_class=_Help)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="bodyschema", formatter_class=_Help,
        description="Reproduce the figures and tables of Ulbrich's 2014 KBM thesis in MuJoCo,\n"
                    "and benchmark learners of forward kinematics against them.",
        epilog="examples:\n  bodyschema list\n  bodyschema run fig-6.3a --scale quick\n"
               "  bodyschema run fig-6.3a --learner sklearn.neighbors:KNeighborsRegressor\n"
               "  bodyschema cache info\n\n`bodyschema COMMAND --help` describes a command.")
    ap.add_argument("--version", action=_Version, help="print the version and exit")
    sub = ap.add_subparsers(dest="verb", required=True, metavar="COMMAND")
    _sub(sub, "list", "protocols with a one-line description",
         "Every protocol (a figure or table of the thesis, or a comparison beyond it): its id, "
         "what it shows and where in the thesis.",
         "bodyschema list\nbodyschema list | grep '^table-7'").set_defaults(fn=cmd_list)
    _sub(sub, "learners", "installed learner plug-ins",
         "The learners registered in the entry-point group bodyschema.learners: name, the first "
         "line of the class's own docstring, and module:Class. Any other regressor runs by "
         "module:Class with `run --learner`.",
         "bodyschema learners\nbodyschema run fig-6.3a --learner "
         "sklearn.neighbors:KNeighborsRegressor:n_neighbors=3").set_defaults(fn=cmd_learners)
    _sub(sub, "robots", "named robot models",
         "The named robot models (name, degrees of freedom, description), dm_control's arms "
         "among them (dm_control:NAME, from the installed package); any MJCF (.xml) or URDF "
         "(.urdf) file can be given by its path instead, a MuJoCo Menagerie folder's model as "
         "it ships: its end point is --set ee=NAME (a site or body; default: its site 'ee', "
         "else the deepest body that hinge joints move), every joint off the chain to it is held "
         "at the keyframe 'home' (else qpos0), --set meshes=skip leaves missing meshes out.",
         "bodyschema robots\nbodyschema run cmp-fk-6dof --robot ur5e --scale smoke\n"
         "bodyschema run fig-6.3a --robot franka_emika_panda/panda.xml --set ee=hand "
         "--scale smoke"
         ).set_defaults(fn=cmd_robots)
    run = _sub(sub, "run", "run a protocol (or 'all') and write its outputs",
               "Run a protocol's cells (each finished cell is kept in the per-user cell cache, so "
               "a rerun computes only what is missing) and write its outputs: results.csv, "
               "claims.json, summary.md, figure.png/pdf, recording.rrd, manifest.json.",
               "bodyschema run fig-6.3a --scale quick --jobs 2\n"
               "bodyschema run all --scale smoke\n"
               "bodyschema run fig-6.3a --learner kbm-llms:alpha=0.6 --learner "
               "mymodule:MyLearner\n"
               "bodyschema run table-7.2 --data my_recording.csv --robot my_arm.xml")
    run.add_argument("protocol", help="protocol id (see `bodyschema list`) or 'all'")
    run.add_argument("--scale", default="full", choices=SCALES,
                     help="grid size: full (the thesis's), quick (minutes) or smoke (seconds)")
    run.add_argument("--out", help="output folder (default: results/ at full scale, "
                     "results/_<scale>/ or results/_custom/ otherwise)")
    run.add_argument("--jobs", type=int, default=1, help="worker processes")
    run.add_argument("--seed", type=int, default=0,
                     help="the run's seed: every random stream derives from it")
    run.add_argument("--learner", action="append", metavar="SPEC",
                     help="run these learners instead of the protocol's (repeatable): "
                          "name[:key=value,...] or module:Class[:key=value,...]")
    run.add_argument("--add-learner", action="append", metavar="SPEC",
                     help="run these learners beside the protocol's own (or --learner's) "
                          "(repeatable), same forms as --learner; the own learners' cells come "
                          "from the cell cache when a run computed them before")
    run.add_argument("--set", action="append", metavar="KEY=VALUE", dest="overrides",
                     help="replace a parameter of every cell (repeatable); VALUE is JSON "
                          "(3, 0.5, \"dh4\", [1, 2]) or a bare word; a KEY the protocol does "
                          "not have is refused with the ones it has")
    run.add_argument("--data", metavar="PATH",
                     help="run the protocol on your own recorded data (the protocol's data "
                          "function reads it; same as --set data_path=PATH); a protocol that "
                          "reads no file refuses it")
    run.add_argument("--robot", metavar="NAME|PATH",
                     help="the robot of the protocol's cells (same as --set robot=...): a named "
                          "robot (see `bodyschema robots`) or an MJCF (.xml) or URDF (.urdf) "
                          "file, a MuJoCo Menagerie model as it ships (its end point: --set "
                          "ee=NAME, a site or body); with --data, the nominal ('inbuilt') model "
                          "of the arm "
                          "that made the recording (its joint ranges, its FK when the file has "
                          "no fk columns, the δ-rule's start, the robot drawn)")
    run.add_argument("--no-cache", action="store_true",
                     help="compute every cell, neither reading nor writing the cell cache")
    run.add_argument("--cell-timeout", type=float, metavar="SECONDS",
                     help="a cell running longer gets status timeout (default: the protocol's, "
                          "else 3600)")
    run.add_argument("--cell-memory", type=float, metavar="GB",
                     help="a cell allocating more gets status out-of-memory (default: the "
                          "protocol's, else 6)")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="run the cells on a Dask cluster (tcp://host:8786), or 'local' for a "
                          "LocalCluster of --jobs workers here")
    run.add_argument("--wait", type=float, metavar="SECONDS",
                     help="when another run is writing into the output folder, wait at most "
                          "this long for it (default: as long as it takes), then exit 2")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(fn=cmd_run)
    data = _sub(sub, "data", "inspect a recording file (--data) without running",
                "Inspect a recording file of your own arm (the format of "
                "protocols/armar/recording.py) before running a protocol on it.",
                "bodyschema data check my_recording.csv")
    dsub = data.add_subparsers(dest="action", required=True, metavar="ACTION")
    check = _sub(dsub, "check", "what the loader finds in a recording, and its "
                 "problems (exit 2 when it cannot be used)",
                 "What the loader finds in a recording (trials, DoF, time spans and rates, "
                 "vision and FK against motion capture as Table 7.1 computes them) and its "
                 "problems; nothing is run. Exit 0 when usable, 2 with the problems.",
                 "bodyschema data check my_recording.csv\n"
                 "bodyschema data check my_recording.npz --robot my_arm.xml --n-learn 2000")
    check.add_argument("recording", help="a recording file (CSV or NPZ, the format of "
                       "protocols/armar/recording.py)")
    check.add_argument("--robot", help="the robot the plausibility checks use: a named robot "
                       "(see `bodyschema robots`) or an MJCF file (default: ARMAR-IIIb's left "
                       "arm)")
    check.add_argument("--ee", metavar="NAME",
                       help="the end point of --robot's model: a site or body (as --set ee=NAME; "
                            "default: its site 'ee', else the deepest body that hinge joints "
                            "move)")
    check.add_argument("--meshes", choices=("load", "skip"), default="load",
                       help="skip: leave the model's mesh geoms and asset files out (as --set "
                            "meshes=skip)")
    check.add_argument("--n-learn", type=int, default=5000, metavar="N",
                       help="samples of each trial for learning: each trial needs more "
                            "(as --set n_learn)")
    check.add_argument("--allow-extra-columns", action="store_true",
                       help="ignore columns beyond the format instead of refusing them")
    check.set_defaults(fn=cmd_data_check)
    plot = _sub(sub, "plot", "redraw figure and claims from an existing results.csv",
                "Redraw a run's figure, claims and summary from its results.csv (checked "
                "against its manifest.json first), without running any cell.",
                "bodyschema plot fig-6.3a\nbodyschema plot fig-6.3a --scale quick")
    plot.add_argument("protocol", help="protocol id (see `bodyschema list`)")
    plot.add_argument("--scale", default="full", choices=SCALES,
                      help="the scale of the run (its default folder)")
    plot.add_argument("--out", help="the folder the run wrote into (default: that of --scale)")
    plot.set_defaults(fn=cmd_plot)
    cache = _sub(sub, "cache", "what the cell cache holds, or clear it",
                 "The cell cache: one per user ($BODYSCHEMA_CACHE, else "
                 "$XDG_CACHE_HOME/bodyschema, else ~/.cache/bodyschema), shared by every folder "
                 "a run starts from. `info`: its location, cells per protocol, size and damaged "
                 "entries; `clear`: remove its cells (of one protocol only, if given).",
                 "bodyschema cache info\nbodyschema cache clear fig-6.3a\n"
                 "BODYSCHEMA_CACHE=/tmp/mycache bodyschema run fig-6.3a --scale smoke")
    cache.add_argument("action", choices=("info", "clear"), help="info or clear")
    cache.add_argument("protocol", nargs="?", help="only this protocol's cells")
    cache.set_defaults(fn=cmd_cache)
    rep = _sub(sub, "report", "write REPRODUCTION.md, GALLERY.md and index.html: every "
               "protocol's figures, claims and verdicts",
               "Write REPRODUCTION.md, GALLERY.md and index.html from the run folders present "
               "(every protocol's figure, claims, measured values and verdicts).",
               "bodyschema report\nbodyschema report --scale quick")
    rep.add_argument("--scale", default="full", choices=SCALES,
                     help="the scale of the runs (their default folder)")
    rep.add_argument("--out", help="the folder the runs wrote into (default: that of --scale)")
    rep.set_defaults(fn=cmd_report)
    view = _sub(sub, "view", "open a protocol's recording in the Rerun viewer",
                "Open a run's recording.rrd in the Rerun viewer, or serve it in Rerun's web "
                "viewer (--web) on a machine without a display.",
                "bodyschema view fig-6.3a --scale quick\n"
                "bodyschema view fig-6.3a --web --port 9090")
    view.add_argument("protocol", help="protocol id (see `bodyschema list`)")
    view.add_argument("--scale", default="full", choices=SCALES,
                      help="the scale of the run (its default folder)")
    view.add_argument("--out", help="the folder the run wrote into (default: that of --scale)")
    view.add_argument("--print-only", action="store_true", help="print the viewer command")
    view.add_argument("--web", action="store_true",
                      help="serve the recording in Rerun's web viewer and print its URL")
    view.add_argument("--port", type=int, default=9090, help="the web viewer's HTTP port (--web)")
    view.add_argument("--grpc-port", type=int, default=9876,
                      help="the port of Rerun's gRPC proxy that serves the recording (--web)")
    view.add_argument("--host", default="127.0.0.1",
                      help="address to listen on (--web; 127.0.0.1: this machine only)")
    view.set_defaults(fn=cmd_view)
    return ap


def main(argv=None) -> int:
    import learners

    try:
        try:
            args = parser().parse_args(argv)
        except SystemExit:    # --help, --version, a usage error: their text out first
            sys.stdout.flush()
            raise
    except BrokenPipeError:   # `bodyschema --help | head -1`
        return _reader_left()
    # `module:Class` learner specs find modules in the current folder, after the standard
    # library and the dependencies (never before: a json.py there must not shadow json)
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.append(os.getcwd())
    try:
        code = args.fn(args)
        sys.stdout.flush()   # a closed pipe shows here, not in the interpreter's last flush
        return code
    except BrokenPipeError:  # `bodyschema list | head -1`: the reader has all it wanted
        return _reader_left()
    except (UsageError, learners.LearnerError) as exc:
        print(f"bodyschema: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("bodyschema: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        robots = sys.modules.get("robots")   # a RobotError only once robots was imported
        if robots is not None and isinstance(exc, robots.RobotError):
            print(f"bodyschema: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        raise


def _reader_left() -> int:
    """The reader of stdout closed it: end quietly (no traceback, no "Exception ignored" at
    exit), as a process that SIGPIPE ends."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout without a file descriptor
        pass
    return EXIT_BROKEN_PIPE
