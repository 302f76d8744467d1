"""Command line: ``lietorch-cartan reproduce --out DIR`` (exit status 1 when a claim fails)."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lietorch-cartan", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="reproduce the papers' results into DIR/report.md")
    rep.add_argument("--out", default="reproduce_out", help="output directory (default: %(default)s)")
    rep.add_argument("--section", action="append", default=None,
                     help="run only this section (repeatable); default: all")
    args = parser.parse_args(argv)

    if args.command == "reproduce":
        import jax

        jax.config.update("jax_enable_x64", True)  # the reproductions are float64 studies
        from lietorch_cartan.reproduce import reproduce

        report, ledger = reproduce(args.out, args.section)
        failed = ledger.failed
        print(f"wrote {report}: {len(ledger.claims) - len(failed)} of {len(ledger.claims)} "
              f"claims PASS")
        for c in failed:
            print(f"FAIL {c.paper} {c.label}: {c.statement} (error {c.error:.2e}, "
                  f"tolerance {c.tolerance:.1e})", file=sys.stderr)
        return 1 if failed else 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
