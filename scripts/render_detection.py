#!/usr/bin/env python3
"""Renders the output of `curvkit detect` to a PNG without ParaView: the surface samples
coloured by FeatureMarkers (or any point-data array) and the refinement boxes as wireframes.

    pip install vtk
    python3 scripts/render_detection.py trench-detect.vtp trench-boxes.vtu docs/detect-trench.png

Uses VTK's Python package with an off-screen render window (no display needed).
"""
import sys

import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (registers the OpenGL back end)
from vtkmodules.vtkCommonCore import vtkLookupTable
from vtkmodules.vtkFiltersCore import vtkGlyph3D
from vtkmodules.vtkFiltersGeometry import vtkGeometryFilter
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader, vtkXMLUnstructuredGridReader
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkRenderWindow,
    vtkWindowToImageFilter,
)


def main(surface_path, boxes_path, png_path, array="FeatureMarkers"):
    surface = vtkXMLPolyDataReader()
    surface.SetFileName(surface_path)
    surface.Update()
    data = surface.GetOutput()
    bounds = data.GetBounds()
    size = max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4])
    points = data.GetNumberOfPoints()
    # the samples as small spheres: a level set's samples have no faces
    dot = vtkSphereSource()
    dot.SetRadius(0.35 * size / max(points, 1) ** 0.5)
    dot.SetThetaResolution(6)
    dot.SetPhiResolution(6)
    glyphs = vtkGlyph3D()
    glyphs.SetInputData(data)
    glyphs.SetSourceConnection(dot.GetOutputPort())
    glyphs.SetScaleModeToDataScalingOff()
    data.GetPointData().SetActiveScalars(array)
    colours = vtkLookupTable()
    colours.SetNumberOfTableValues(2)
    colours.SetTableValue(0, 0.75, 0.78, 0.82, 1.0)
    colours.SetTableValue(1, 0.85, 0.15, 0.1, 1.0)
    colours.Build()
    surface_mapper = vtkPolyDataMapper()
    surface_mapper.SetInputConnection(glyphs.GetOutputPort())
    surface_mapper.SetScalarModeToUsePointFieldData()
    surface_mapper.SelectColorArray(array)
    surface_mapper.SetLookupTable(colours)
    surface_mapper.SetScalarRange(0, 1)
    surface_actor = vtkActor()
    surface_actor.SetMapper(surface_mapper)

    renderer = vtkRenderer()
    renderer.SetBackground(1.0, 1.0, 1.0)
    renderer.AddActor(surface_actor)
    if boxes_path:
        boxes = vtkXMLUnstructuredGridReader()
        boxes.SetFileName(boxes_path)
        outline = vtkGeometryFilter()
        outline.SetInputConnection(boxes.GetOutputPort())
        boxes_mapper = vtkPolyDataMapper()
        boxes_mapper.SetInputConnection(outline.GetOutputPort())
        boxes_mapper.ScalarVisibilityOff()
        boxes_actor = vtkActor()
        boxes_actor.SetMapper(boxes_mapper)
        boxes_actor.GetProperty().SetRepresentationToWireframe()
        boxes_actor.GetProperty().SetColor(0.1, 0.3, 0.8)
        boxes_actor.GetProperty().SetLineWidth(1.0)
        renderer.AddActor(boxes_actor)
    camera = renderer.GetActiveCamera()
    camera.SetViewUp(0, 0, 1)
    camera.SetPosition(1.0, -1.6, 0.9)
    camera.SetFocalPoint(0, 0, 0)
    renderer.ResetCamera()
    camera.Zoom(1.3)

    window = vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.AddRenderer(renderer)
    window.SetSize(900, 600)
    window.Render()
    image = vtkWindowToImageFilter()
    image.SetInput(window)
    image.Update()
    writer = vtkPNGWriter()
    writer.SetFileName(png_path)
    writer.SetInputConnection(image.GetOutputPort())
    writer.Write()
    print(f"wrote {png_path}: {points} samples coloured by {array}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4, 5):
        sys.exit(__doc__)
    main(*sys.argv[1:])
