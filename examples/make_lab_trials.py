"""Lab files to try the data route on: a predicted gait walked over two force plates.

Run ``python examples/make_lab_trials.py GAIT_DIR OUT_DIR`` with a gait folder from
``walkassist gait --speed 1.3 --out GAIT_DIR``. The pattern is ``build_problem(config)`` to set
everything up from a small config, then ``main()`` to write the files:

- ``OUT_DIR/opensim/``: one overground trial as a lab's OpenSim processing leaves it (IK ``.mot``
  in degrees with the pelvis origin of an OpenSim gait model, a GRF ``.mot`` with one set of
  columns per plate and a tab after every line, an ExternalLoads ``.xml`` whose ``<datafile>`` is
  the Windows path of the machine that wrote it, and a minimal subject ``.osim`` with its hip joint);
- ``OUT_DIR/c3d/``: two C3D trials of the same walk started at different phases (Plug-in Gait
  markers at 100 Hz, two type-2 force platforms at 1 kHz).

Each trial starts 30 % (or 40 %) of a cycle before a right heel strike and lasts 1.8 cycles;
plate 1 holds that right stance and plate 2 the next left one (walkassist.gait.data.lab_trial), so each
foot has one stance on a plate, and the left push-off at the start of the cycle is off the plates.
docs/lab_data.md reads them back.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from walkassist.gait import Gait
from walkassist.gait.data.lab_trial import overground_trial, write_c3d_trial, write_opensim_trial

CONFIG = {
    "first_phases": (-0.3, -0.4),
    "duration_cycles": 1.8,
    "hip_in_pelvis_m": (-0.0724, -0.0677),  # the subject model of OpenSim's gait10dof18musc example
    "datafile": r"C:\Users\lab\Documents\Trials\GRF_walk_01.mot",
}
SUBJECT_OSIM = """<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000"><Model name="subject"><JointSet><objects>
<CustomJoint name="hip_r"><socket_parent_frame>pelvis_offset</socket_parent_frame><frames>
<PhysicalOffsetFrame name="pelvis_offset"><socket_parent>/bodyset/pelvis</socket_parent>
<translation>{x!r} {y!r} 0.0835</translation></PhysicalOffsetFrame></frames></CustomJoint>
</objects></JointSet></Model></OpenSimDocument>
"""


def build_problem(config: dict, gait_dir: Path) -> list:
    """The trials of ``config`` made from the gait in ``gait_dir``."""
    gait = Gait.load(gait_dir)
    return [overground_trial(gait, first_phase=phase, duration_cycles=config["duration_cycles"])
            for phase in config["first_phases"]]


def main(argv: list[str]) -> None:
    gait_dir, out = Path(argv[0]), Path(argv[1])
    trials = build_problem(CONFIG, gait_dir)
    opensim = out / "opensim"
    files = write_opensim_trial(trials[0], opensim, hip_in_pelvis=CONFIG["hip_in_pelvis_m"],
                                datafile=CONFIG["datafile"], trailing_tabs=True)
    shutil.move(files["grf"], opensim / "GRF_walk_01.mot")
    x, y = CONFIG["hip_in_pelvis_m"]
    (opensim / "subject.osim").write_text(SUBJECT_OSIM.format(x=x, y=y), encoding="utf-8")
    for k, trial in enumerate(trials, start=1):
        write_c3d_trial(trial, out / "c3d" / f"walk_{k:02d}.c3d")
    print(f"wrote {opensim} (ik.mot, GRF_walk_01.mot, external_loads.xml, subject.osim) and {out / 'c3d'}")


if __name__ == "__main__":
    main(sys.argv[1:])
