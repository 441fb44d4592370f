"""Renders a response with ParaView: the grains of a response file's XDMF sidecar
as disks coloured by dsigma_yy - dsigma_xx (or one component), on a diverging
map with a symmetric range, and over them the force chains of the same snapshot
(an `eshelby export --format xdmf` file): the contacts carrying more than 1.5
times the mean normal force, as black lines.

  xvfb-run -a pvpython scripts/render_paraview.py RESPONSE.xdmf [--contacts NET.xdmf]
      [-o docs/figures/paraview-response.png] [--quantity dev|xx|yy|xy]
      [--percentile 98] [--strong 1.5] [--title TEXT] [--size 700]

Debian's ParaView 5.11 renders through X: without a display it needs xvfb-run
(scripts/install-deps.sh --viz installs both); `pvpython
--force-offscreen-rendering` crashes there in XSync with no display.

The colour range is +-the given percentile of |value| over the grains outside V,
whose own stress change is far larger than the field around it; grains beyond
the range take the end colours. --strong: the contacts drawn are those with
fn > STRONG times the mean fn.
"""
import argparse
import os
import sys

import numpy as np
from paraview import servermanager as sm
from paraview.simple import (Calculator, ColorBy, CreateView, ExtractBlock, GetColorTransferFunction,
                             GetScalarBar, Render, SaveScreenshot, Show, Text, Threshold, XDMFReader)
from vtk.util.numpy_support import vtk_to_numpy

QUANTITY = {"dev": ("dsigma_yy - dsigma_xx", "dsigma_yy - dsigma_xx [p0]"),
            "xx": ("dsigma_xx", "dsigma_xx [p0]"), "yy": ("dsigma_yy", "dsigma_yy [p0]"),
            "xy": ("dsigma_xy", "dsigma_xy [p0]")}


def first_block(data):
    """The grid of a reader's output (a multiblock of one grid, or the grid)."""
    while data.IsA("vtkMultiBlockDataSet"):
        data = data.GetBlock(0)
    return data


def point_array(source, name):
    return vtk_to_numpy(first_block(sm.Fetch(source)).GetPointData().GetArray(name))


def shrink_png(path):
    """Rewrites the PNG with a palette of 256 colours, dithered so that the
    colour bar shows no bands: a quarter of the size. Left as it is where
    Pillow is missing."""
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(path) as im:
        small = im.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE)
    small.save(path, optimize=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("response", help="RESPONSE.xdmf, the sidecar of eshelby inclusion or static")
    ap.add_argument("--contacts", help="NET.xdmf from eshelby export --format xdmf of the same snapshot")
    ap.add_argument("-o", "--output", default="docs/figures/paraview-response.png")
    ap.add_argument("--quantity", choices=sorted(QUANTITY), default="dev")
    ap.add_argument("--percentile", type=float, default=98.0)
    ap.add_argument("--strong", type=float, default=1.5)
    ap.add_argument("--title", help="a line of text above the box")
    ap.add_argument("--size", type=int, default=700, help="image height in pixels (width 1.2 times)")
    a = ap.parse_args()
    for path in [a.response] + ([a.contacts] if a.contacts else []):
        if not os.path.exists(path):
            sys.exit("render_paraview: %s: no such file" % path)

    view = CreateView("RenderView")
    view.ViewSize = [int(1.2 * a.size), a.size]
    view.OrientationAxesVisibility = 0
    view.Background = [1, 1, 1]
    try:  # ParaView >= 5.10 takes the background from the palette unless told
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass

    grains = XDMFReader(FileNames=[a.response])
    expr, title = QUANTITY[a.quantity]
    value = Calculator(Input=grains, AttributeType="Point Data", ResultArrayName="value", Function=expr)
    v, inside = point_array(value, "value"), point_array(value, "inside")
    vmax = float(np.percentile(np.abs(v[inside == 0]), a.percentile)) or 1.0
    # Disks of the grains' radii: point sprites ("Point Gaussian", plain
    # circles), as round as the pixels allow (the 2-D glyph's circle is an octagon).
    shown = Show(value, view)
    shown.SetRepresentationType("Point Gaussian")
    shown.ShaderPreset = "Plain circle"
    shown.ScaleByArray = 1
    shown.SetScaleArray = ["POINTS", "radius"]
    shown.UseScaleFunction = 0
    shown.GaussianRadius = 1.0
    ColorBy(shown, ("POINTS", "value"))
    lut = GetColorTransferFunction("value")
    lut.ApplyPreset("Cool to Warm", True)
    lut.RescaleTransferFunction(-vmax, vmax)
    lut.AutomaticRescaleRangeMode = "Never"
    bar = GetScalarBar(lut, view)
    bar.Title = title
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0, 0, 0]
    bar.WindowLocation = "Any Location"
    bar.Position = [0.80, 0.08]
    bar.ScalarBarLength = 0.8
    bar.AutomaticLabelFormat = 0
    bar.LabelFormat = bar.RangeLabelFormat = "%.1e"
    shown.SetScalarBarVisibility(view, True)

    if a.contacts:
        net = XDMFReader(FileNames=[a.contacts])
        chains = ExtractBlock(Input=net, Selectors=["/Root/contacts"])
        fn = vtk_to_numpy(first_block(sm.Fetch(chains)).GetCellData().GetArray("fn"))
        strong = Threshold(Input=chains, Scalars=["CELLS", "fn"])
        strong.LowerThreshold = a.strong * float(fn.mean())
        strong.UpperThreshold = float(fn.max())
        lines = Show(strong, view)
        ColorBy(lines, None)
        lines.AmbientColor = lines.DiffuseColor = [0, 0, 0]
        lines.LineWidth = 1.5
        lines.Position = [0, 0, 1e-3]  # above the disks

    if a.title:
        text = Text(Text=a.title)
        label = Show(text, view)
        label.WindowLocation = "Upper Center"
        label.FontSize = 13
        label.Color = [0, 0, 0]
    # Looking down z on the box, with the colour bar to its right; set after a
    # first render, which resets the camera.
    Render(view)
    (x0, x1, y0, y1, _, _) = first_block(sm.Fetch(grains)).GetBounds()
    w, h = x1 - x0, y1 - y0
    scale = 0.6 * h  # half the height seen: the box fills 5/6 of it
    shift = 0.163 * h  # the box's left edge at 4% of the width, the bar at 80%
    view.CameraParallelProjection = 1
    view.CameraFocalPoint = [x0 + 0.5 * w + shift, y0 + 0.5 * h, 0]
    view.CameraPosition = [x0 + 0.5 * w + shift, y0 + 0.5 * h, 10]
    view.CameraViewUp = [0, 1, 0]
    view.CameraParallelScale = scale
    Render(view)
    SaveScreenshot(a.output, view, ImageResolution=list(view.ViewSize), TransparentBackground=0,
                   CompressionLevel="9")
    shrink_png(a.output)
    print("%s: %s in +-%.3g p0 (percentile %g of |value| outside V)%s" %
          (a.output, expr, vmax, a.percentile,
           ", contacts with fn > %g mean fn" % a.strong if a.contacts else ""))


if __name__ == "__main__":
    main()
