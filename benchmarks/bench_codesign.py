"""Device in the loop: the cost of a prediction with a fixed device, and of the four-speed co-design.

Run: ``python benchmarks/bench_codesign.py [--nodes 50] [--speeds 0.9 1.1 1.3 1.5] [--processes 2]
[--skip-codesign] [--shared] [--band-pairs N]``.

Part 1 (one speed, 1.3 m/s): from the same normative start (the tracking solution
:func:`walkassist.gait.predict` starts from), the plain prediction and the prediction with the
step-1 springs worn (:func:`walkassist.optimize.optimize_placement` on the plain gait, 5 kN/m),
each in a fresh NLP (wall time includes building the NLP and IPOPT's functions); then the device
prediction started from the plain gait (what ``walkassist gait --device`` and the co-design do).
Target (issue): device <= 1.5 x plain.

Part 2: :func:`walkassist.codesign` over the speeds, everything included (unassisted gaits by
:func:`~walkassist.gait.predict_speeds`, step 1 and 2, re-predicted and co-designed gaits), with
the time of each stage and the codesign.json figures per speed. Target (issue): <= 5 min on 2 cores.
With ``--shared`` also one device for all speeds (the coupled NLP: its iterations and time), with
``--band-pairs N`` the co-design in the N - 1 next best band pairs (the stages' marks give their times).
"""

import argparse
import time

from walkassist import HumanModel, codesign
from walkassist.gait import CollocationSettings, PredictSettings, predict
from walkassist.gait.problems.starts import normative_start
from walkassist.optimize import optimize_placement

PAPER_SPEEDS = (0.9, 1.1, 1.3, 1.5)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nodes", type=int, default=50, help="mesh intervals per half cycle")
    parser.add_argument("--speeds", type=float, nargs="+", default=list(PAPER_SPEEDS), help="m/s")
    parser.add_argument("--processes", type=int, default=2, help="worker processes of the co-design")
    parser.add_argument("--skip-codesign", action="store_true", help="part 1 only")
    parser.add_argument("--shared", action="store_true", help="also one device for all speeds")
    parser.add_argument("--band-pairs", type=int, default=1, help="band pairs to co-design in")
    args = parser.parse_args()
    model = HumanModel()
    settings = PredictSettings(collocation=CollocationSettings(nodes=args.nodes))
    print(f"walkassist co-design benchmark: {model.height:.2f} m, {model.mass:.0f} kg, nodes = {args.nodes}")
    start = normative_start(model, 1.3, settings.collocation, "normative")
    t = time.perf_counter()
    plain = predict(model, 1.3, settings=settings, initial_guess=start)
    plain_wall = time.perf_counter() - t
    placement = optimize_placement(plain)
    springs = placement.springs()
    t = time.perf_counter()
    worn = predict(model, 1.3, settings=settings, initial_guess=start, device=springs)
    worn_wall = time.perf_counter() - t
    t = time.perf_counter()
    again = predict(model, 1.3, settings=settings, initial_guess=plain, device=springs)
    again_wall = time.perf_counter() - t
    print(f"1.3 m/s plain:        wall {plain_wall:6.1f} s, IPOPT {plain.solver['time_s']:6.1f} s, "
          f"{plain.solver['iterations']} it, J {plain.solver['objective_nlp']:.4f}, Eq. 2 {plain.objective:.2f} W")
    print(f"1.3 m/s with device:  wall {worn_wall:6.1f} s, IPOPT {worn.solver['time_s']:6.1f} s, "
          f"{worn.solver['iterations']} it, J {worn.solver['objective_nlp']:.4f}, "
          f"Eq. 2 with device {worn.solver['objective_with_device_W']:.2f} W  (ratio wall {worn_wall / plain_wall:.2f}, "
          f"per iteration {worn.solver['time_s'] / worn.solver['iterations'] / (plain.solver['time_s'] / plain.solver['iterations']):.2f})")
    print(f"  from the plain gait: wall {again_wall:6.1f} s, {again.solver['iterations']} it, "
          f"Eq. 2 with device {again.solver['objective_with_device_W']:.2f} W; step-1 design "
          f"{placement.body1}-{placement.body2}, fixed motion {placement.objective_assisted:.2f} W")
    if args.skip_codesign:
        return
    marks = [time.perf_counter()]

    def progress(message):
        marks.append(time.perf_counter())
        print(f"  [{marks[-1] - marks[0]:6.1f} s] {message}", flush=True)

    result = codesign(model, args.speeds, settings=settings, processes=args.processes, shared=args.shared,
                      band_pairs=args.band_pairs, progress=progress)
    progress("done")
    print(f"co-design over {len(args.speeds)} speeds: wall {result.wall_time_s:.1f} s "
          f"(processes {args.processes})")
    print(result.table())
    for v, r in result.speeds.items():
        stages = r.as_dict()["stages"]
        print(f"  {v:.2f} m/s: re-predicted {stages['repredicted']['iterations']} it {stages['repredicted']['time_s']:.1f} s, "
              f"co-design {stages['codesign']['iterations']} it {stages['codesign']['time_s']:.1f} s; angles change "
              f"{stages['repredicted']['angles_rms_deg']:.2f} / {stages['codesign']['angles_rms_deg']:.2f} deg RMS; "
              f"validation {stages['repredicted']['validation_passed']} / {stages['codesign']['validation_passed']}")
    for v, r in (result.shared or {}).items():
        stages = r.as_dict()["stages"]
        print(f"  shared {v:.2f} m/s: re-predicted with the general design {stages['repredicted']['iterations']} it "
              f"{stages['repredicted']['time_s']:.1f} s; coupled co-design {stages['codesign']['iterations']} it "
              f"{stages['codesign']['time_s']:.1f} s; reductions {r.reduction(r.fixed_motion_W):.2f} / "
              f"{r.reduction(r.repredicted_W):.2f} / {r.reduction(r.codesigned_W):.2f} %; angles change "
              f"{stages['repredicted']['angles_rms_deg']:.2f} / {stages['codesign']['angles_rms_deg']:.2f} deg RMS; "
              f"validation {stages['codesign']['validation_passed']}")
    search = result.band_search_summary()
    if search is not None:
        for label, pair in search["pairs"].items():
            for key, row in pair["speeds"].items():
                print(f"  band pair {label} {key} m/s: " + (f"failed {row['error']}" if row.get("status") == "failed" else
                      f"{row['fixed_motion_reduction_pct']:.2f} / {row['repredicted_reduction_pct']:.2f} / "
                      f"{row['codesign_reduction_pct']:.2f} %, co-designed k {row['codesign_design']['stiffness_N_per_m']:.0f} N/m"))


if __name__ == "__main__":
    main()
