"""``slidesim verify [--json] [--case NAME]``: the analytic verification suite
(:mod:`slidesim.verification`, docs/verification.md); exit 1 if a case fails."""

from __future__ import annotations

import json
import sys

import click

from slidesim.cli_guard import EXIT_FAILED, EXIT_OK, guarded


@click.command("verify")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@click.option("--case", "names", multiple=True,
              help="Run only these cases (repeatable); default: all.")
@guarded()
def verify_command(as_json: bool, names: tuple[str, ...]) -> None:
    """Run the analytic verification suite: expected, measured, error and tolerance per case.

    Exits with code 1 if any case fails.
    """
    from slidesim.verification import CASES, run_suite

    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise click.BadParameter(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(CASES)}",
                                 param_hint="--case")
    rows = run_suite(list(names) or None)
    passed = all(r.passed for r in rows)
    if as_json:
        click.echo(json.dumps({"cases": [r.as_dict() for r in rows], "passed": passed}, indent=1))
    else:
        width = max(len(r.name) for r in rows)
        click.echo(f"{'case':<{width}}  {'expected':>12} {'measured':>12} {'error':>10} "
                   f"{'tolerance':>10}  unit        pass")
        for r in rows:
            click.echo(f"{r.name:<{width}}  {r.expected:>12.6g} {r.measured:>12.6g} "
                       f"{r.error:>10.3g} {r.tolerance:>10.3g}  {r.unit:<10}  "
                       f"{'ok' if r.passed else 'FAIL'}")
        click.echo(f"{sum(r.passed for r in rows)} passed, {sum(not r.passed for r in rows)} failed")
    sys.exit(EXIT_OK if passed else EXIT_FAILED)
