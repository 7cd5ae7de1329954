"""Design a passive band for one user: predict the gait, place the spring, size it.

Run with ``python examples/hip_band_for_a_user.py`` (220 s on two cores, 2026-12-13). The pattern
is ``build_problem(config)`` to set everything up from a small config, then ``main()`` to solve
and print; change ``CONFIG`` for another body, speed or stiffness. Each gait is the better of
the two normative starts (what ``walkassist gait`` and a study do), the speeds in parallel.
"""

from walkassist import HumanModel
from walkassist.gait import predict_speeds, validate
from walkassist.optimize import optimize_placement, optimize_stiffness

CONFIG = {"height_m": 1.85, "mass_kg": 85.0, "speeds_m_s": (1.1, 1.3), "stiffness_N_per_m": 5000.0, "seed": 1}


def build_problem(config: dict):
    """The user's body model and predicted gaits at each speed (SI units)."""
    model = HumanModel(height=config["height_m"], mass=config["mass_kg"])
    return model, predict_speeds(model, config["speeds_m_s"])


def main(config: dict = CONFIG) -> None:
    model, gaits = build_problem(config)
    print(model.summary())
    for speed, gait in gaits.items():
        check = validate(gait)
        print(f"\n{speed} m/s: cadence {gait.cadence:.1f} steps/min, Eq. 2 {gait.objective:.1f} W "
              f"({gait.objective_per_kg:.3f} W/kg), realistic: {check.passed}")
        for failure in check.failures:
            print("   miss:", failure)
    first = gaits[config["speeds_m_s"][-1]]
    placement = optimize_placement(first, stiffness=config["stiffness_N_per_m"], seed=config["seed"])
    d = placement.as_dict()
    print(f"\nplacement: {d['body1']} (u={d['u1']:.3f}, v={100 * d['v1_m']:+.1f} cm) -> "
          f"{d['body2']} (u={d['u2']:.3f}, v={100 * d['v2_m']:+.1f} cm), "
          f"reduction {d['reduction_pct']:.1f} %")
    designs = optimize_stiffness(list(gaits.values()), placement).as_dict()
    for design in designs["speed_specific"]:
        print(f"  {design['speed_m_s']} m/s: k = {design['stiffness_N_per_m']:.0f} N/m, "
              f"free length {design['free_length_m']:.3f} m, reduction {design['reduction_pct']:.1f} %")
    print(f"  general: k = {designs['general']['stiffness_N_per_m']:.0f} N/m")


if __name__ == "__main__":
    main()
