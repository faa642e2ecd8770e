"""python3 -m keel analyze CASE [--h H] [--json] [--out DIR]: what `keel analyze` prints and
writes, through the Python module (tests/python compares the two). Errors are one line on stderr:
exit 2 for refused input (a bad option, case file or --out), 1 for a numerical failure or an I/O
error, 130 on Ctrl-C."""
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
    c = keel._case(args.case)
    folder = os.path.join(args.out, "analyze-" + c.name)
    keel._keel._check_report_target(folder)  # before the work, as the keel command
    c, report, text, markdown = keel._analysis(c, args.h, "--h")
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


class _Parser(argparse.ArgumentParser):
    """argparse with keel's one-line errors (no usage block): 'keel: argument --h: ...', exit 2."""

    def error(self, message):
        self.exit(2, "keel: %s (python3 -m keel --help)\n" % message)


def main(argv=None):
    p = _Parser(prog="python3 -m keel", description=__doc__.split("\n")[0])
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
    except OSError as e:  # the report folder cannot be written
        print("keel: error: " + (e.strerror or str(e)) +
              (": " + str(e.filename) if e.filename else ""), file=sys.stderr)
        return 1
    except RuntimeError as e:  # an I/O failure writing the report (keel's std::runtime_error)
        print("keel: error: " + str(e).splitlines()[0] if str(e) else "keel: error", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("keel: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
