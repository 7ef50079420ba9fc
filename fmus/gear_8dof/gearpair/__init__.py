"""gearpair: 8-DOF spiral bevel gear pair dynamics (SI), RK4 and modal analysis."""
