"""``slidesim init --out DIR``: write a documented, runnable case and section for a simple slope."""

from __future__ import annotations

import json
from pathlib import Path

import click

from slidesim.cli_guard import FiniteFloat, guarded
from slidesim.errors import InputError

CASE_NAME = "case.yaml"
SECTION_NAME = "section.geojson"


def _thicknesses(ctx, param, value: str) -> tuple[float, ...]:
    try:
        values = tuple(FiniteFloat(min=0, min_open=True).convert(v, param, ctx)
                       for v in value.split(",") if v.strip())
    except click.BadParameter:
        raise click.BadParameter(f"{value!r}: give positive thicknesses in m, bottom layer "
                                 "first, e.g. 10,10") from None
    if not values:
        raise click.BadParameter("give at least one layer thickness (m)")
    return values


@click.command("init")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Folder to write case.yaml and section.geojson into.")
@click.option("--dip-deg", type=FiniteFloat(min=0, max=40, min_open=True), default=21.0,
              show_default=True, help="Dip of the rupture surface SR (degrees).")
@click.option("--length-m", type=FiniteFloat(min=0, min_open=True), default=800.0,
              show_default=True, help="Length of SR along the dip (m).")
@click.option("--layers", "thicknesses", default="12,12", show_default=True,
              callback=_thicknesses, help="Layer thicknesses normal to SR, bottom first (m).")
@click.option("--d-min-m", type=FiniteFloat(min=0, min_open=True), default=3.0,
              show_default=True, help="Smallest grain diameter (m).")
@click.option("--d-max-m", type=FiniteFloat(min=0, min_open=True), default=8.0,
              show_default=True, help="Largest grain diameter (m).")
@click.option("--mu-s", type=FiniteFloat(min=0), default=0.3, show_default=True,
              help="Sliding friction between grains.")
@click.option("--mu-r", type=FiniteFloat(min=0), default=0.1, show_default=True,
              help="Rolling friction between grains.")
@click.option("--sigma-a", type=FiniteFloat(min=0), default=1e5, show_default=True,
              help="Bond strength between grains (N/m).")
@click.option("--sr-mu-s", type=FiniteFloat(min=0), default=0.3, show_default=True,
              help="Friction of the rupture surface SR.")
@click.option("--water-height-m", type=FiniteFloat(min=0), default=None,
              help="Final height of the water table above SR (m; default 1.5 × the slab).")
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True)
@click.option("--force", is_flag=True, help="Replace case.yaml and section.geojson if present.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@guarded()
def init_command(out_dir: Path, dip_deg, length_m, thicknesses, d_min_m, d_max_m, mu_s, mu_r,
                 sigma_a, sr_mu_s, water_height_m, seed, force, as_json) -> None:
    """Write DIR/case.yaml (every key commented) and DIR/section.geojson for layers on a planar
    rupture surface held by a frontal buttress, with a rising water table; check it at once."""
    from slidesim.case import CaseError, load_case
    from slidesim.case_template import SlopeOptions, simple_case_text
    from slidesim.scene.crosssection import SectionError
    from slidesim.scene.template import simple_slope, to_geojson

    opts = SlopeOptions(dip_deg=dip_deg, length_m=length_m, thicknesses_m=thicknesses,
                        d_min_m=d_min_m, d_max_m=d_max_m, mu_s=mu_s, mu_r=mu_r,
                        sigma_a_n_m=sigma_a, sr_mu_s=sr_mu_s, water_height_m=water_height_m,
                        seed=seed)
    thin = [f"L{k + 1} ({h:g} m)" for k, h in enumerate(thicknesses) if h < d_max_m]
    if thin:
        raise InputError(f"layer(s) {', '.join(thin)} thinner than the largest grain "
                         f"(--d-max-m {d_max_m:g}): grains would not fit; thicken the layers or "
                         "use smaller grains")
    try:
        section = simple_slope(dip_deg, length_m, list(thicknesses))
    except SectionError as exc:
        raise InputError(str(exc)) from None
    case_path, section_path = out_dir / CASE_NAME, out_dir / SECTION_NAME
    existing = [p for p in (case_path, section_path) if p.exists()]
    if existing and not force:
        raise InputError(f"{', '.join(map(str, existing))} exist(s); give another --out, or "
                         "--force to replace")
    out_dir.mkdir(parents=True, exist_ok=True)
    section_path.write_text(json.dumps(to_geojson(section), indent=1) + "\n")
    case_path.write_text(simple_case_text(opts, SECTION_NAME))
    try:
        loaded = load_case(case_path)
    except CaseError as exc:  # e.g. grains larger than a layer: say which option to change
        for p in (case_path, section_path):
            p.unlink(missing_ok=True)
        raise InputError("these options make an invalid case (nothing written):\n"
                         + "\n".join(f"  - {p}" for p in exc.problems)) from None
    size = loaded.size
    if as_json:
        click.echo(json.dumps({"ok": True, "case": str(case_path), "section": str(section_path),
                               "size_estimate": size.as_dict() if size else None}))
        return
    click.echo(f"wrote {case_path} and {section_path}: {size.summary() if size else ''}")
    click.echo(f"next: slidesim run {case_path} --out {out_dir / 'run'}")
