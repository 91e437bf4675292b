#!/usr/bin/python3
"""Closed-loop studies: a study file's cells flown by `paplan sim` on Dask, kept, and tabulated.

    tools/sweep/sweep.py run STUDY OUT [--workers N | --serial | --scheduler tcp://HOST:8786]
                                        [--resume | --force] [--retries 2] [--paplan PATH]
    tools/sweep/sweep.py report STUDY OUT [--paplan PATH]
    tools/sweep/sweep.py status STUDY OUT [--paplan PATH]
    tools/sweep/sweep.py cells STUDY [--paplan PATH]

run       flies every cell of STUDY (one `paplan sim` each) into OUT/cells/<cell>/, then writes the
          tables and figures the study names into OUT. Default: a Dask LocalCluster with one
          worker process per core; --workers N sets how many; --scheduler flies on a running
          Dask cluster; --serial flies in this process, one cell after another, without Dask.
          --resume keeps each flown cell whose record matches (the command, the binary, the
          resolved configuration) and names every one it does not keep; --force flies them all
          again. Without either, an OUT that holds cells of the study is refused.
report    the tables and figures again from OUT's cell folders, flying nothing: the same bytes
          as `run` wrote.
status    names every flown cell `run --resume` would not keep, and why, flying nothing.
cells     checks STUDY and prints each cell's name and command, flying nothing.

The study format, the folders and the rules: docs/sweep.md. PAPLAN (or --paplan; default
build/tools/paplan) is the binary. Exit status: 0 done, 1 a cell failed or the report lacks
cells, 2 a bad study or command (one line on stderr naming the field).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import engine  # noqa: E402
import study as studymod  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as every bad input of the tool
        sys.stderr.write("sweep: %s (tools/sweep/sweep.py --help)\n" % message)
        sys.exit(2)


def main():
    ap = Parser(prog="tools/sweep/sweep.py", description=__doc__.split("\n\n")[0],
                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 1)[1])
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser)
    run = sub.add_parser("run", help="fly a study and write its report")
    rep = sub.add_parser("report", help="the report again from the cell folders, flying nothing")
    stat = sub.add_parser("status", help="what run --resume would keep and fly")
    cells = sub.add_parser("cells", help="check a study and print its cells")
    for p in (run, rep, stat, cells):
        p.add_argument("study")
        p.add_argument("--paplan", default=os.environ.get("PAPLAN") or os.path.join(ROOT, "build", "tools", "paplan"),
                       help="the paplan binary (default: $PAPLAN, else build/tools/paplan)")
    for p in (run, rep, stat):
        p.add_argument("out")
    engine_opts = run.add_mutually_exclusive_group()
    engine_opts.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    engine_opts.add_argument("--serial", action="store_true", help="fly in this process, without Dask")
    engine_opts.add_argument("--scheduler", help="a running Dask scheduler, e.g. tcp://HOST:8786")
    keep = run.add_mutually_exclusive_group()
    keep.add_argument("--resume", action="store_true", help="keep the flown cells whose record matches")
    keep.add_argument("--force", action="store_true", help="fly every cell again (the old ones go to OUT/replaced/)")
    run.add_argument("--retries", type=int, default=2, help="flights of a cell whose paplan sim was killed (default 2)")
    run.add_argument("--timeout", type=int, default=10, help="seconds to reach --scheduler (default 10)")
    args = ap.parse_args()

    if args.command == "run" and args.workers is not None and args.workers < 1:
        ap.error("--workers: expected a count >= 1, got %d" % args.workers)
    if args.command == "run" and args.retries < 0:
        ap.error("--retries: expected a count >= 0, got %d" % args.retries)
    have_binary = os.access(args.paplan, os.X_OK) and os.path.isfile(args.paplan)
    if not have_binary and args.command != "report":
        return fail("--paplan: %s is not an executable (run tools/setup.sh first)" % args.paplan)
    try:
        # The report checks the study against paplan sim's options when the binary is there; it
        # needs no binary to tabulate.
        st = studymod.load(args.study, args.paplan if have_binary else None)
        if args.command == "cells":
            studymod.resolve(st, args.paplan, "")  # what paplan sim refuses, before anything flies
            for c in st.cells:
                print("%s\t%s" % (c.name, " ".join(["paplan"] + c.argv)))
            sys.stderr.write("sweep: %s: %d cells of %d run(s), %d runs\n" % (st.name, len(st.cells), st.runs,
                                                                             len(st.cells) * st.runs))
            return 0
        if args.command == "report":
            return engine.report(st, args.out)
        if args.command == "status":
            return engine.status(st, args.out, os.path.abspath(args.paplan))
        return engine.run(st, args.out, os.path.abspath(args.paplan), workers=args.workers, scheduler=args.scheduler,
                          serial=args.serial, resume=args.resume, force=args.force, retries=args.retries,
                          timeout_s=args.timeout)
    except studymod.StudyError as e:
        return fail("%s: %s" % (args.study, e))
    except engine.UsageError as e:
        return fail(str(e))
    except KeyboardInterrupt:
        sys.stderr.write("sweep: interrupted: the complete cells are kept (--resume goes on)\n")
        return 130


def fail(message):
    sys.stderr.write("sweep: %s\n" % " ".join(message.split()))
    return 2


if __name__ == "__main__":
    sys.exit(main())
