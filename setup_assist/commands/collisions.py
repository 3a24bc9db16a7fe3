"""``setup-assist collisions``: compute the self-collision matrix (the SRDF's disable_collisions)."""

from __future__ import annotations

import argparse
import sys
from contextlib import ExitStack

from setup_assist.commands._common import (
    add_geometry_arguments,
    add_model_arguments,
    add_report_argument,
    check_geometry_arguments,
    decomposition_from_args,
    emit_json,
    load_robot_from_args,
    show_progress,
    to_stdout,
    write_report_from_args,
)
from setup_assist.executors import add_executor_arguments, executor_from_args

#: Restarts per Never candidate (kept here too so that ``--help`` does not import the stage).
FALSIFY_RESTARTS = 32

NAME = "collisions"
HELP = "sample configurations and classify link pairs Adjacent/Default/Always/Never (MoveIt's ACM), write the SRDF"
EXAMPLES = """\
  setup-assist collisions robots/demo_arm/urdf/demo_arm.urdf.xacro                 # summary table
  setup-assist collisions robot.urdf -o config/robot.srdf --samples 100000 --seed 1   # minimal SRDF (ACM only)
  setup-assist collisions robot.urdf --srdf config/robot.srdf -o config/robot.srdf    # update the ACM in place
  setup-assist collisions robot.urdf --json report.json --geometry mesh --backend fcl --jobs 2
  setup-assist collisions robot.urdf --geometry decomposed --decomposition-dir build/decomposed -o robot.srdf
  setup-assist collisions robot.urdf -o robot.srdf --report collisions.html
  setup-assist collisions robot.urdf --no-falsify --default-hide-limit 1 -o robot.srdf  # MoveIt's plain rules
  setup-assist collisions robot.urdf --geometry mesh -o robot.srdf                  # one geometry for every decision

Each decision is taken on the geometry that makes it safe: Never on an outer bound of the
URDF's collision geometry (hulls; --geometry decomposed: convex pieces that cover the meshes),
after the audit's targeted search failed to find a collision (--no-falsify: sampling only);
Default and Always on the URDF's meshes, what MoveIt checks. A Default pair that also collides
in at least --default-hide-limit of random configurations (and less than half) stays enabled.
An explicit --geometry uses that one geometry for every decision.
"""


def _nonneg_int(s: str) -> int:
    v = int(s)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {s}")
    return v


def _pos_int(s: str) -> int:
    v = int(s)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {s}")
    return v


def _unit(s: str) -> float:
    v = float(s)
    if not (0.0 <= v <= 1.0):
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {s}")
    return v


def _fraction(s: str) -> float:
    v = float(s)
    if not (0.0 < v <= 1.0):
        raise argparse.ArgumentTypeError(f"must be in (0, 1], got {s}")
    return v


def add_policy_arguments(group) -> None:
    """``--no-falsify``, ``--falsify-restarts``, ``--default-hide-limit``: the safety policy of the
    ACM (``collisions`` and ``generate`` share them, with the same defaults)."""
    group.add_argument(
        "--no-falsify",
        dest="falsify",
        action="store_false",
        help="write Never from the samples alone (MoveIt's rule), without the targeted search for a collision",
    )
    group.add_argument(
        "--falsify-restarts",
        type=_pos_int,
        default=FALSIFY_RESTARTS,
        metavar="R",
        help=f"restarts of the targeted search per Never candidate (default {FALSIFY_RESTARTS}, as the audit: "
        "then an audit repeats the same search)",
    )
    group.add_argument(
        "--default-hide-limit",
        type=_unit,
        default=0.01,
        metavar="F",
        help="a Default pair colliding on the meshes in at least F (and under half) of random configurations "
        "stays enabled (default 0.01; 1 = disable every Default pair, as MoveIt's assistant)",
    )


def add_decision_geometry_arguments(group, parser: argparse.ArgumentParser) -> None:
    """``--geometry`` (default None: each decision on its safe geometry), ``--decomposition-dir``,
    ``--backend``; resolve with :func:`decision_geometry_from_args`."""
    add_geometry_arguments(
        group,
        geometry_help="default: Never on convex hulls (an outer bound), Default/Always on the meshes; "
        "given explicitly, that one geometry decides everything (hull, mesh: triangles as MoveIt, "
        "decomposed: convex pieces)",
    )
    parser.set_defaults(geometry=None)  # None = the per-decision default above


def decision_geometry_from_args(args: argparse.Namespace) -> str | None:
    """Set ``args.geometry`` to the sampling geometry; return the Default/Always decision geometry
    (``mesh`` by default, None when ``--geometry`` was given: that one geometry decides everything)."""
    one_geometry = args.geometry is not None
    args.geometry = args.geometry or "hull"
    return None if one_geometry else "mesh"


def stage_progress(stack: ExitStack, args: argparse.Namespace):
    """``on_stage(stage, done, total)`` callback of the collision stage's later stages: one
    progress bar each (the targeted search of Never pairs), closed with ``stack``."""
    from setup_assist.progress import progress_bar

    bars: dict = {}

    def on_stage(stage: str, done: int, total: int) -> None:
        if stage not in bars:
            bars[stage] = stack.enter_context(
                progress_bar("targeted search of Never pairs", enabled=show_progress(args), unit="pair")
            )
        if bars[stage]:
            bars[stage](done, total)

    return on_stage


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register ``collisions``' options."""
    add_model_arguments(parser)
    io = parser.add_argument_group("SRDF")
    io.add_argument(
        "--srdf", metavar="IN.srdf", help="existing SRDF: its ACM is replaced, everything else kept (User entries too)"
    )
    io.add_argument(
        "-o",
        "--output",
        metavar="OUT.srdf",
        help="write the SRDF here (may equal --srdf); without --srdf: an SRDF with only the ACM",
    )
    io.add_argument(
        "--json", metavar="REPORT.json", help="write the per-pair report as JSON ('-' for stdout, no table)"
    )
    add_report_argument(io)
    s = parser.add_argument_group("sampling")
    s.add_argument(
        "--samples", type=_nonneg_int, default=100_000, metavar="N", help="random samples for Never (default 100000)"
    )
    s.add_argument(
        "--seed", type=_nonneg_int, default=0, metavar="S", help="random seed (default 0); same seed, same output"
    )
    s.add_argument(
        "--min-collision-fraction",
        type=_fraction,
        default=0.95,
        metavar="F",
        help="Always = collides in more than floor(200 F) of a batch of 200 (default 0.95; 1.0 = all 200)",
    )
    s.add_argument(
        "--jobs", "-j", type=_pos_int, default=None, metavar="J", help="worker processes (default: all cores)"
    )
    add_policy_arguments(s)
    add_executor_arguments(s)
    g = parser.add_argument_group("geometry")
    add_decision_geometry_arguments(g, parser)


def run(args: argparse.Namespace) -> int:
    """Compute, then print / write; exit 0 on success."""
    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.progress import progress_bar

    decision_geometry = decision_geometry_from_args(args)
    check_geometry_arguments(args)
    executor = executor_from_args(args)
    model = load_robot_from_args(args)
    srdf_text, srdf_diags = None, []
    if args.srdf:
        srdf_text, srdf_diags = check_srdf(args.srdf, model)
    decomposition = decomposition_from_args(args, model)
    opts = CollisionOptions(
        samples=args.samples,
        seed=args.seed,
        min_collision_fraction=args.min_collision_fraction,
        geometry=args.geometry,
        backend=args.backend,
        jobs=args.jobs,
        decomposition=decomposition,
        decision_geometry=decision_geometry,
        falsify=args.falsify,
        falsify_restarts=args.falsify_restarts,
        default_hide_limit=args.default_hide_limit,
        executor=executor,
    )
    with ExitStack() as stack:
        stack.enter_context(executor)
        cb = stack.enter_context(progress_bar("collision samples", enabled=show_progress(args), unit="sample"))
        on_stage = stage_progress(stack, args)

        cm = compute_collision_matrix(model, opts, on_progress=cb, on_stage=on_stage)
    degenerate = [d for d in model.diagnostics if d.code == "degenerate-collision-mesh"]
    diags = degenerate + list(srdf_diags) + list(cm.diagnostics)
    if srdf_text is not None:
        diags += _reasonless_notice(args.srdf, srdf_text)
    for d in diags:
        print(str(d), file=sys.stderr)
    if args.output:
        from setup_assist.fileio import write_output
        from setup_assist.srdf import render_minimal_srdf, update_disabled_collisions

        pairs = srdf_pairs(cm)
        if srdf_text is not None:
            text = update_disabled_collisions(srdf_text, pairs, keep_user=True)
        else:
            text = render_minimal_srdf(model.name, pairs)
        write_output(args.output, text)
    if args.json:
        report = cm.to_json()
        report["diagnostics"] = [d.to_dict() for d in diags]
        emit_json(report, args.json)
    if not args.quiet and not to_stdout(args.json):
        sys.stdout.write(format_summary(cm, output=args.output))
    if args.report:
        from setup_assist.srdf import parse_srdf

        srdf = None
        if args.output:
            srdf = parse_srdf(args.output)
        elif args.srdf:
            srdf = parse_srdf(args.srdf, text=srdf_text)
        write_report_from_args(args, model, srdf=srdf, acm=cm, decomposition=decomposition)
    return 0


def _reasonless_notice(path: str, text: str) -> list:
    """A warning when the input SRDF has entries without ``reason`` (they are recomputed)."""
    from setup_assist.errors import Diagnostic
    from setup_assist.srdf import parse_srdf

    missing = [d for d in parse_srdf(path, text=text).disabled if d.reason is None]
    if not missing:
        return []
    return [
        Diagnostic(
            "warning",
            "srdf-no-reason",
            f"{len(missing)} disable_collisions entr{'y has' if len(missing) == 1 else 'ies have'} no reason "
            "attribute: they were recomputed from the samples, not kept (MoveIt would read them as User); "
            'give an entry reason="User" to keep it disabled whatever the samples say',
            path=path,
            line=missing[0].line,
        )
    ]


def check_srdf(path: str, model) -> tuple[str, list]:
    """Read an input SRDF and check it against ``model``.

    Returns:
        ``(text, diagnostics)``: the SRDF text, with User entries naming unknown links removed
        (each one reported), and the findings.

    Raises:
        SrdfError: unreadable or malformed SRDF, or an SRDF of another robot.
    """
    from setup_assist.errors import Diagnostic, InputNotFoundError, SrdfError
    from setup_assist.readers import read_text_capped
    from setup_assist.srdf import parse_srdf, remove_disabled_pairs

    text = read_text_capped(
        path, what="SRDF", kind="xml", error=SrdfError, missing=InputNotFoundError, named=True, errors="strict"
    )
    srdf = parse_srdf(path, text=text)
    if srdf.robot_name != model.name:
        raise SrdfError(
            f"this SRDF is for robot '{srdf.robot_name}' but the URDF is robot '{model.name}'; "
            "pass the SRDF of this robot (or omit --srdf to write a new one with -o)",
            path=path,
        )
    diags, drop = [], []
    geo = set(model.collision_links)
    for d in srdf.disabled:
        bad = [x for x in (d.link1, d.link2) if not model.has_link(x)]
        if bad:
            drop.append(d.key)
            diags.append(
                Diagnostic(
                    "warning",
                    "srdf-unknown-link",
                    f"disable_collisions names unknown link(s) {', '.join(repr(b) for b in bad)}; "
                    "the entry is dropped from the output",
                    path,
                    d.line,
                )
            )
        elif (d.link1 not in geo or d.link2 not in geo) and d.reason in (None, "", "User"):
            diags.append(
                Diagnostic(
                    "info",
                    "srdf-no-geometry",
                    f"disable_collisions {d.link1}/{d.link2}: a link has no collision geometry, the entry has no effect",
                    path,
                    d.line,
                )
            )
    if drop:
        text = remove_disabled_pairs(text, drop)
    return text, diags


def srdf_pairs(cm) -> list:
    """The matrix's disabled pairs as SRDF entries (sorted, reasons written)."""
    from setup_assist.srdf import DisabledPair

    return [DisabledPair(a, b, r) for a, b, r in cm.disabled]


def format_summary(cm, *, output: str | None = None) -> str:
    """Human-readable summary: header, counts per reason, one row per pair."""
    c = cm.counts()
    n_total = cm.samples + cm.always_samples
    lines = [
        f"{cm.robot}: {len(cm.links)} links with collision geometry, {len(cm.pairs)} pairs; "
        f"{cm.samples} samples + {cm.always_samples} for Always, seed {cm.seed}, "
        f"geometry {geometry_text(cm)}, backend {cm.backend}, {cm.elapsed_s:.2f} s",
        "  "
        + "  ".join(f"{k} {c[k]}" for k in ("Adjacent", "Default", "Always", "Never"))
        + f"  enabled {c['enabled']}",
        "",
    ]
    w1 = max([len("link1")] + [len(p.link1) for p in cm.pairs])
    w2 = max([len("link2")] + [len(p.link2) for p in cm.pairs])
    lines.append(f"{'link1':<{w1}}  {'link2':<{w2}}  {'reason':<8}  {'collided':>17}  note")
    for p in cm.pairs:
        hits = f"{p.collisions}/{p.samples}" if p.samples else "-"
        note = ""
        if p.reason == "Never":
            note = f"p<{p.p_upper_95:.2g}"
            if p.min_distance is not None:
                note += f", closest seen {p.min_distance * 1000:.1f} mm"
            if p.falsify_evaluations:
                note += f", targeted search: no collision in {p.falsify_evaluations} evaluations"
        elif p.reason == "Default":
            note = "in collision at the default state"
            if p.mesh_samples:
                note += f"; disabling hides collisions in {p.mesh_collisions / p.mesh_samples:.1%} of configurations"
        elif p.note:
            note = _NOTE_TEXT[p.note](p)
        lines.append(f"{p.link1:<{w1}}  {p.link2:<{w2}}  {p.reason or '-':<8}  {hits:>17}  {note}".rstrip())
    lines.append("")
    for text in kept_lines(cm):
        lines.append(text)
    lines.append(
        f"Never: not seen colliding in {n_total} samples; p = 95 % upper bound on the chance a random "
        "configuration collides. '-' = stays enabled (checked at run time)."
    )
    if output:
        lines.append(f"wrote {output}")
    return "\n".join(lines) + "\n"


def geometry_text(cm) -> str:
    dg = cm.decision_geometry or cm.geometry
    return cm.geometry if dg == cm.geometry else f"{cm.geometry} for Never, {dg} for Default/Always"


def _depth(p) -> str:
    return "" if p.depth is None else f", {p.depth * 1000:.2f} mm deep on {p.witness_geometry}"


_NOTE_TEXT = {
    "falsified": lambda p: f"enabled: the targeted search found a collision ({' x '.join(p.elements or ('?', '?'))}"
    f"{_depth(p)}; meshes {'collide' if p.witness_geometry == 'mesh' else 'do not collide'} there)",
    "default_hides_collisions": lambda p: "enabled: in collision at the default state, and in "
    f"{p.mesh_collisions / max(p.mesh_samples or 1, 1):.1%} of random configurations (disabling would hide those)",
    "hull_default_only": lambda p: "enabled: only the hulls overlap at the default state, not the meshes",
    "hull_always_only": lambda p: "enabled: the hulls almost always overlap, the meshes only in "
    f"{(p.mesh_collisions or 0)}/{p.mesh_samples or 200} samples",
}


def kept_lines(cm) -> list[str]:
    """One summary line per reason a pair was kept enabled that sampling alone would disable."""
    out = []
    fals = [p for p in cm.pairs if p.note == "falsified"]
    if cm.falsify:
        out.append(
            f"Targeted search ({cm.falsify_restarts} restarts per Never candidate, {cm.falsify_evaluations} "
            f"evaluations): {len(fals)} Never candidate(s) found colliding, kept enabled"
            + (": " + ", ".join(f"{p.link1}/{p.link2}" for p in fals) if fals else "")
        )
    else:
        out.append("Targeted search off (--no-falsify): Never rests on the samples alone")
    hid = [p for p in cm.pairs if p.note == "default_hides_collisions"]
    if hid:
        out.append(
            f"Default kept enabled ({len(hid)}): "
            + ", ".join(f"{p.link1}/{p.link2} collides in {p.mesh_collisions / p.mesh_samples:.1%}" for p in hid)
            + f" of configurations (--default-hide-limit {cm.default_hide_limit:g})"
        )
    hull = [p for p in cm.pairs if p.note in ("hull_default_only", "hull_always_only")]
    if hull:
        out.append(
            f"Kept enabled, hull-only overlap ({len(hull)}): " + ", ".join(f"{p.link1}/{p.link2}" for p in hull)
        )
    return out
