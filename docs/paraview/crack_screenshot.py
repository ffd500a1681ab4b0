"""Renders a facet snapshot of ldpm-run coloured by crack opening, headless, to a PNG.

    python3 docs/paraview/crack_screenshot.py RUN/facets_0001234.vtu out.png [--min 0.05]

Needs the VTK Python wheel (`pip install vtk`); it renders off screen (no display needed
where the wheel has its OSMesa/EGL back end; otherwise run it under `xvfb-run`). It does
what the ParaView steps in docs/ldpm-run.md ("ParaView") do by hand: the facets whose crack
opening exceeds --min (mm) coloured by `crack_opening_mm` on a log scale, over the faint
outline of all facets, looking at the cube from its x−/y− corner.
"""
import argparse

import vtk


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("vtu")
    ap.add_argument("png")
    ap.add_argument("--min", type=float, default=0.05, help="smallest opening shown, mm")
    ap.add_argument("--size", type=int, nargs=2, default=[1200, 900])
    a = ap.parse_args()

    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(a.vtu)
    reader.Update()
    grid = reader.GetOutput()
    w = grid.GetCellData().GetArray("crack_opening_mm")
    if w is None:
        raise SystemExit(f"{a.vtu}: no crack_opening_mm (a run with the Cusatis law writes it)")
    wmax = max(w.GetRange()[1], 10 * a.min)

    cracks = vtk.vtkThreshold()
    cracks.SetInputData(grid)
    cracks.SetInputArrayToProcess(0, 0, 0, vtk.vtkDataObject.FIELD_ASSOCIATION_CELLS,
                                  "crack_opening_mm")
    cracks.SetLowerThreshold(a.min)
    cracks.SetUpperThreshold(1e30)
    cracks.SetThresholdFunction(vtk.vtkThreshold.THRESHOLD_BETWEEN)

    lut = vtk.vtkLookupTable()
    lut.SetScaleToLog10()
    lut.SetTableRange(a.min, wmax)
    lut.SetHueRange(0.66, 0.0)
    lut.Build()
    cmap = vtk.vtkDataSetMapper()
    cmap.SetInputConnection(cracks.GetOutputPort())
    cmap.SetScalarModeToUseCellFieldData()
    cmap.SelectColorArray("crack_opening_mm")
    cmap.SetLookupTable(lut)
    cmap.UseLookupTableScalarRangeOn()
    crack_actor = vtk.vtkActor()
    crack_actor.SetMapper(cmap)

    # every facet, faint: the specimen's outline
    outline = vtk.vtkOutlineFilter()
    outline.SetInputData(grid)
    omap = vtk.vtkPolyDataMapper()
    omap.SetInputConnection(outline.GetOutputPort())
    outline_actor = vtk.vtkActor()
    outline_actor.SetMapper(omap)
    outline_actor.GetProperty().SetColor(0.2, 0.2, 0.2)
    allmap = vtk.vtkDataSetMapper()
    allmap.SetInputData(grid)
    allmap.ScalarVisibilityOff()
    all_actor = vtk.vtkActor()
    all_actor.SetMapper(allmap)
    all_actor.GetProperty().SetOpacity(0.03)
    all_actor.GetProperty().SetColor(0.5, 0.5, 0.5)

    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle("crack opening (mm)")
    bar.SetNumberOfLabels(4)
    bar.GetTitleTextProperty().SetColor(0, 0, 0)
    bar.GetLabelTextProperty().SetColor(0, 0, 0)
    bar.SetLabelFormat("%.0e")
    bar.SetMaximumWidthInPixels(110)
    bar.SetMaximumHeightInPixels(500)
    bar.UnconstrainedFontSizeOn()
    bar.GetLabelTextProperty().SetFontSize(18)
    bar.GetTitleTextProperty().SetFontSize(20)

    ren = vtk.vtkRenderer()
    ren.SetBackground(1, 1, 1)
    for actor in (all_actor, crack_actor, outline_actor, bar):
        ren.AddActor(actor)
    cam = ren.GetActiveCamera()
    b = grid.GetBounds()
    c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    cam.SetFocalPoint(*c)
    cam.SetPosition(c[0] - 2.2 * (b[1] - b[0]), c[1] - 1.6 * (b[3] - b[2]), c[2] + 1.2 * (b[5] - b[4]))
    cam.SetViewUp(0, 0, 1)
    ren.ResetCameraClippingRange()

    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(*a.size)
    win.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.Update()
    png = vtk.vtkPNGWriter()
    png.SetFileName(a.png)
    png.SetInputConnection(grab.GetOutputPort())
    png.Write()
    cracks.Update()
    print(f"{a.png}: {cracks.GetOutput().GetNumberOfCells()} of {grid.GetNumberOfCells()} facets open more than {a.min} mm (largest {w.GetRange()[1]:.3g} mm)")


if __name__ == "__main__":
    main()
