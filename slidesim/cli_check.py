"""``slidesim check CASE [--json]``: validate a case without running it; print the resolved case."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import click
import yaml

from slidesim.case import CaseError, case_cache_key, load_case
from slidesim.cli_guard import EXIT_BAD_INPUT, guarded


@click.command("check")
@click.argument("case", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--json", "as_json", is_flag=True,
              help="Print one JSON object (the resolved case, or the errors) instead of YAML.")
@click.pass_context
@guarded()
def check_command(ctx: click.Context, case: Path, as_json: bool) -> None:
    """Validate CASE and print it with every default filled in and paths made absolute.

    Exit code 0 when valid; 2 with every problem listed (field path, message, fix) when not.
    """
    try:
        loaded = load_case(case)
    except CaseError as exc:
        if as_json:
            click.echo(json.dumps({"valid": False, "case": str(case), "errors": exc.as_dicts()},
                                  ensure_ascii=False))
        else:
            click.echo(str(exc), err=True)
        ctx.exit(EXIT_BAD_INPUT)
        return
    validated = loaded.case
    resolved = validated.resolved()
    size = loaded.size
    section_notes = list(loaded.section.notes)
    if as_json:
        estimate = {"size_estimate": size.as_dict()} if size is not None else {}
        notes = {"section_notes": section_notes} if section_notes else {}
        mappings = {name: dataclasses.asdict(m.strength_mapping)
                    for name, m in validated.materials.items() if m.strength_mapping is not None}
        targets = {"strength_targets": mappings} if mappings else {}
        click.echo(json.dumps({**resolved, **estimate, **notes, **targets}, ensure_ascii=False))
        return
    click.echo(f"# {case}: valid")
    for note in section_notes:
        click.echo(f"# note: {note}")
    if size is not None:
        click.echo(f"# size: {size.summary()}")
    for name, material in validated.materials.items():
        if material.strength_mapping is not None:
            target = material.strength
            click.echo(f"# strength target of {name}: φ*_P {target.phi_peak_deg:g}°, c "
                       f"{target.c_peak_kpa:g} kPa → {material.strength_mapping.summary()}")
    click.echo(f"# relaxed-scene cache key: {case_cache_key(loaded, 'relaxed')}")
    click.echo(yaml.safe_dump(resolved, sort_keys=False, allow_unicode=True), nl=False)
