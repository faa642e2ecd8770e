"""python3 -m keel analyze CASE [--h H] [--json] [--out DIR]: what `keel analyze` prints and
writes, through the Python module (tests/python compares the two)."""
import argparse
import os
import sys

import keel


def analyze(args):
    builtin = args.case in ("uh60", "uh60-deg")
    if not builtin and not (args.case.lower().endswith(".json") or "/" in args.case):
        print("keel: analyze: unknown case '%s', expected uh60, uh60-deg or a case file "
              "(FILE.json)" % args.case, file=sys.stderr)
        return 2
    c, report, text, markdown = keel._analysis(args.case, args.h)
    folder = os.path.join(args.out, "analyze-" + c.name)
    keel._keel._write_report(folder, {"report.md": markdown, "table.json": text + "\n"})
    if args.json:
        sys.stdout.write(text + "\n")
    else:
        sys.stdout.write(markdown + "report: " + os.path.join(folder, "report.md") + "\n")
    rc = 0
    for loop in report.loops:
        if loop.stability.verdict == "not established":
            print("keel: stability not established: " + loop.stability.reason, file=sys.stderr)
            rc = 3
    return rc


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m keel", description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out", help="output folder (default out)")
    sub = p.add_subparsers(dest="command", required=True)
    a = sub.add_parser("analyze", help="fragility table of a built-in case or a case file")
    a.add_argument("case", nargs="?", default="uh60")
    a.add_argument("--h", type=float, default=None,
                   help="sample time of the sampled loop, s (default 0.01)")
    a.add_argument("--json", action="store_true", help="print the table as JSON")
    a.add_argument("--out", default=argparse.SUPPRESS)
    args = p.parse_args(argv)
    try:
        return analyze(args)
    except ValueError as e:
        print("keel: " + str(e), file=sys.stderr)
        return 2
    except keel.NumericalError as e:
        print("keel: error: " + str(e), file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
