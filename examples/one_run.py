"""One short run of the RW scenario with Alpha0.5, from a config dict, in Python."""

from adaptsamp.study import execute, expand, parse_study

study = parse_study(
    {
        "name": "one-run",
        "seed": 1,
        "scenarios": {
            "RW": {
                "team": {
                    "starts": [[4.5, 0.0]],
                    "speed": 3.6,
                    "battery_s": 120.0,
                    "sample_time_s": 2.15,
                }
            }
        },
        "sweep": {"scenarios": ["RW"], "variants": ["Alpha0.5"], "sources": [[4, 7]]},
    }
)
(spec,) = expand(study)
steps = execute(spec)
print(steps[["sample", "time_s", "x", "y", "rmse", "variance", "distance", "localized"]].tail())
final = steps.iloc[-1]
print(f"{len(steps)} samples, final RMSE {final.rmse:.3f} dBm, localised: {bool(final.localized)}")
