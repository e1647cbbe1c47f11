"""The ParaView Python script written beside a VTK export (``open_in_paraview.py``).

Run it with ``pvpython open_in_paraview.py`` (a window opens) or, in the ParaView GUI, *View →
Python Shell → Run Script*. It opens the series of :mod:`slidesim.io.vtk` from the script's own
folder and sets up a 2D view: disks as filled circles of their true size (2D glyphs scaled by
``radius``, factor 2: the circle glyph has unit diameter), coloured by layer with the layers'
names as categories and the colours of the figures (matplotlib's tab10); weakened disks marked
by a magenta dot on top (the layer colour stays visible around it); the contacts as lines
coloured by force magnitude (hidden at first: the eye icon shows them); broken bonds as red
points; the water table in blue and the section's lines in black. Everything else is
ParaView's defaults, so it works from ParaView 5.9 on (the names that changed are tried both
ways).
"""

from __future__ import annotations

SCRIPT_NAME = "open_in_paraview.py"

TAB10 = ((0.122, 0.467, 0.706), (1.0, 0.498, 0.055), (0.173, 0.627, 0.173),
         (0.839, 0.153, 0.157), (0.580, 0.404, 0.741), (0.549, 0.337, 0.294),
         (0.890, 0.467, 0.761), (0.498, 0.498, 0.498), (0.737, 0.741, 0.133),
         (0.090, 0.745, 0.812))
"""matplotlib's tab10, the layer colours of :mod:`slidesim.io.run_figures`."""

_TEMPLATE = '''"""Open the slidesim ParaView series of this folder (written by slidesim export-vtk).

    pvpython open_in_paraview.py          # or: ParaView > View > Python Shell > Run Script

Disks: circles scaled by radius, coloured by layer ({layers}); weakened disks: magenta dot;
contacts (force chains, hidden at first): lines coloured by |F| (N); broken bonds: red points;
water table: blue; section lines ({lines}): black. Time: the slider or the Play button.
"""
import os

from paraview.simple import (ColorBy, Glyph, GetActiveViewOrCreate, GetAnimationScene,
                             GetColorTransferFunction, Hide, PVDReader, Render, Show,
                             Threshold, XMLUnstructuredGridReader)

HERE = os.path.dirname(os.path.abspath(__file__))
LAYER_NAMES = {layers!r}
LAYER_COLOURS = {colours!r}


def path(name):
    return os.path.join(HERE, name)


def threshold(source, array, low, high):
    """A Threshold filter keeping low <= array <= high (ParaView >= 5.10 and earlier)."""
    f = Threshold(Input=source)
    f.Scalars = ["POINTS", array]
    try:
        f.LowerThreshold, f.UpperThreshold = low, high
        f.ThresholdMethod = "Between"
    except AttributeError:
        f.ThresholdRange = [low, high]
    return f


def circles(source, factor):
    """Filled circles at the points, diameter factor * radius."""
    g = Glyph(Input=source, GlyphType="2D Glyph")
    g.GlyphType.GlyphType = "Circle"
    g.GlyphType.Filled = 1
    g.GlyphType.Resolution = 24
    g.ScaleArray = ["POINTS", "radius"]
    g.ScaleFactor = factor
    g.GlyphMode = "All Points"
    return g


view = GetActiveViewOrCreate("RenderView")
view.InteractionMode = "2D"

disks = PVDReader(FileName=path("result.pvd"))
disk_glyphs = circles(disks, 2.0)
shown = Show(disk_glyphs, view)
ColorBy(shown, ("POINTS", "layer"))
lut = GetColorTransferFunction("layer")
lut.InterpretValuesAsCategories = 1
annotations, colours = [], []
for k, name in enumerate(LAYER_NAMES):
    annotations += [str(k), name]
    colours += list(LAYER_COLOURS[k % len(LAYER_COLOURS)])
lut.Annotations = annotations
lut.IndexedColors = colours
shown.SetScalarBarVisibility(view, True)

weakened = threshold(disks, "weakened", 0.5, 1.5)
weak_glyphs = circles(weakened, 0.9)
weak_shown = Show(weak_glyphs, view)
ColorBy(weak_shown, None)
weak_shown.AmbientColor = weak_shown.DiffuseColor = [0.85, 0.0, 0.85]
weak_shown.Position = [0.0, 0.0, 0.5]

contacts = PVDReader(FileName=path("contacts.pvd"))
contacts_shown = Show(contacts, view)
ColorBy(contacts_shown, ("CELLS", "force"))
contacts_shown.LineWidth = 2.0
contacts_shown.Position = [0.0, 0.0, 1.0]
Hide(contacts, view)

breaks = PVDReader(FileName=path("bond_breaks.pvd"))
breaks_shown = Show(breaks, view)
ColorBy(breaks_shown, None)
breaks_shown.SetRepresentationType("Points")
breaks_shown.AmbientColor = breaks_shown.DiffuseColor = [0.9, 0.0, 0.0]
breaks_shown.PointSize = 4.0
breaks_shown.Position = [0.0, 0.0, 2.0]

water = PVDReader(FileName=path("water_table.pvd"))
water_shown = Show(water, view)
ColorBy(water_shown, None)
water_shown.AmbientColor = water_shown.DiffuseColor = [0.1, 0.35, 1.0]
water_shown.LineWidth = 3.0
water_shown.Position = [0.0, 0.0, 1.5]

section = XMLUnstructuredGridReader(FileName=[path("section.vtu")])
section_shown = Show(section, view)
ColorBy(section_shown, None)
section_shown.AmbientColor = section_shown.DiffuseColor = [0.0, 0.0, 0.0]
section_shown.LineWidth = 2.0

GetAnimationScene().UpdateAnimationUsingDataTimeSteps()
view.ResetCamera()
Render()
'''


def paraview_script(layer_names: list[str], line_names: list[str]) -> str:
    """The text of ``open_in_paraview.py`` for these layers and lines."""
    return _TEMPLATE.format(layers=list(layer_names), lines=", ".join(line_names) or "none",
                            colours=[tuple(c) for c in TAB10])
