"""``handling design``: vehicle parameters within bounds that meet targets, by optimisation on the graph."""

from __future__ import annotations

import argparse
import json

from ..report.text import json_safe, table


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "design", help="choose vehicle parameters within bounds so that targets hold (IPOPT on the trim equations)",
        description="Reads a design specification (TOML: vehicle, [vary] bounds, [[hold]] turns, [[targets]], "
                    "[objective]; see README) and solves it as one NLP on the trim equations with exact "
                    "derivatives through the vehicle parameters. Writes the designed vehicle file and verifies "
                    "every target on it with the trims and the stability analysis; a target that cannot be met "
                    "is reported with the closest design and what stops it.")
    parser.add_argument("spec", metavar="SPEC.toml", help="the design specification")
    parser.add_argument("--out", metavar="NEW.toml", required=True, help="the vehicle file to write")
    parser.add_argument("--json", action="store_true", help="print the result as JSON (SI)")
    parser.set_defaults(func=run)


def _number(value: float | None) -> str:
    return "—" if value is None or value != value else f"{value:.6g}"


def run(args: argparse.Namespace) -> int:
    from ..design import design

    result = design(args.spec, out=args.out)
    if args.json:
        print(json.dumps(json_safe(result.to_dict()), indent=2, allow_nan=False))
        return 0 if result.success else 1
    print(result.message)
    print(table(["parameter", "before", "after", "at a bound"],
                [[key, _number(v["before"]), _number(v["after"]), "yes" if v["at_bound"] else "no"]
                 for key, v in result.parameters.items()]))
    rows = [[t.quantity, t.point, t.wanted, _number(t.before), _number(t.after), "yes" if t.met else "NO"]
            for t in result.targets]
    if result.objective is not None:
        o = result.objective
        rows.append([o.quantity, o.point, o.wanted, _number(o.before), _number(o.after), "objective"])
    if rows:
        print(table(["quantity", "point", "wanted", "before", "after (verified)", "met"], rows))
    if result.path is not None:
        print(f"wrote {result.path}")
    return 0 if result.success else 1
