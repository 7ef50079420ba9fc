"""Shared settings of the analysis tests."""

#: Short per-point analysis for stand-in sweeps (seconds, not the study's minutes).
FAST = {
    "transient_periods": 100,
    "max_transient_periods": 400,
    "record_periods": 256,
    "lyapunov_periods": 32,
    "steps_per_period": 32,
    "record_every": 1,
    "settle_block": 64,
    "poincare_coords": [0, 1],
    "orbit_periods": 4,
}
