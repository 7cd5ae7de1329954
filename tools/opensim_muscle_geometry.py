"""OpenSim's muscle-tendon lengths and moment arms of a model at given joint angles.

Runs in the separate OpenSim environment (imports OpenSim, never walkassist or casadi); called by
``tools/fit_muscle_geometry.py`` and ``benchmarks/check_muscle_geometry.py``. Two modes:

``samples MODEL ANGLES.csv OUT.csv --muscles m1,m2 --coordinates c1,c2``
    For every row of ANGLES.csv (a header of coordinate names, angles in rad; coordinates not
    named stay 0) the state's coordinates are set, and each muscle's ``getLength`` and
    ``computeMomentArm`` about each coordinate are written: the quantities OpenSim's MuscleAnalysis
    records, without its time-spline of the coordinates.

``analyze MODEL MOTION.mot OUTDIR``
    OpenSim's AnalyzeTool with a MuscleAnalysis (moment arms about every coordinate) on a motion
    file, no filtering: its ``*_MuscleAnalysis_Length.sto`` and ``*_MomentArm_<coordinate>.sto`` go
    to OUTDIR.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys

import opensim as osim

# OpenSim would otherwise append to opensim.log in the working directory.
osim.Logger.removeFileSink()


def samples(model_file: str, angles_file: str, out_file: str, muscles: list[str], coordinates: list[str]) -> None:
    model = osim.Model(model_file)
    state = model.initSystem()
    coordinate_set = model.getCoordinateSet()
    with open(angles_file, encoding="utf-8") as f:
        rows = list(csv.reader(f))
    names, values = rows[0], [[float(v) for v in r] for r in rows[1:]]
    handles = [coordinate_set.get(n) for n in names]
    muscle_handles = [model.getMuscles().get(m) for m in muscles]
    moment_coordinates = [coordinate_set.get(c) for c in coordinates]
    header = [f"{m}:length" for m in muscles] + [f"{m}:{c}" for m in muscles for c in coordinates]
    out_rows = []
    for row in values:
        for handle, v in zip(handles, row):
            handle.setValue(state, v, False)
        model.realizePosition(state)
        lengths = [m.getLength(state) for m in muscle_handles]
        arms = [m.computeMomentArm(state, c) for m in muscle_handles for c in moment_coordinates]
        out_rows.append([repr(v) for v in lengths + arms])
    tmp = f"{out_file}.tmp"
    with open(tmp, "w", encoding="utf-8", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(out_rows)
    os.replace(tmp, out_file)


def analyze(model_file: str, motion_file: str, out_dir: str) -> None:
    motion = osim.Storage(motion_file)
    tool = osim.AnalyzeTool()
    tool.setName("walkassist")
    tool.setModelFilename(os.path.abspath(model_file))
    tool.setCoordinatesFileName(os.path.abspath(motion_file))
    tool.setLowpassCutoffFrequency(-1.0)
    tool.setInitialTime(motion.getFirstTime())
    tool.setFinalTime(motion.getLastTime())
    os.makedirs(out_dir, exist_ok=True)
    tool.setResultsDir(os.path.abspath(out_dir))
    analysis = osim.MuscleAnalysis()
    analysis.setComputeMoments(True)
    analysis.setStepInterval(1)
    names = osim.ArrayStr()
    names.append("all")
    analysis.setCoordinates(names)
    analysis.setMuscles(names)
    tool.getAnalysisSet().cloneAndAppend(analysis)
    setup = os.path.join(os.path.abspath(out_dir), "analyze_setup.xml")
    tool.printToXML(setup)
    # Built from its setup file, the tool loads the model and turns the coordinates into states.
    if not osim.AnalyzeTool(setup).run():
        sys.exit("AnalyzeTool failed")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    s = sub.add_parser("samples")
    s.add_argument("model")
    s.add_argument("angles")
    s.add_argument("out")
    s.add_argument("--muscles", required=True)
    s.add_argument("--coordinates", required=True)
    a = sub.add_parser("analyze")
    a.add_argument("model")
    a.add_argument("motion")
    a.add_argument("out_dir")
    args = parser.parse_args()
    if args.mode == "samples":
        samples(args.model, args.angles, args.out, args.muscles.split(","), args.coordinates.split(","))
    else:
        analyze(args.model, args.motion, args.out_dir)


if __name__ == "__main__":
    main()
