"""What a landslide run reports, computed from its result datasets (state flows one way: the run
records, the report reads).

- :mod:`~slidesim.report.summary`: :func:`build_summary`, the content of ``summary.json``;
- :mod:`~slidesim.report.summary_keys`: its keys and definitions, rendered into
  ``docs/outputs.md`` (``python -m slidesim.report.summary_keys > docs/outputs.md``);
- :mod:`~slidesim.report.phases`: the four phases of thesis fig. 5.11 from the mean speed;
- :mod:`~slidesim.report.smoothing`: the trailing averages on even or adaptive steps;
- :mod:`~slidesim.report.static_phase`: the static-phase force balance on SR and BF;
- :mod:`~slidesim.report.energy`: the run's energy budget;
- :mod:`~slidesim.report.limit_equilibrium`: the limit-equilibrium model of the slab;
- :mod:`~slidesim.report.le_comparison`: that model beside the DEM run.
"""
