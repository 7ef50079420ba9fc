"""A user's own bearing FMU: a linear, isotropic spring-damper (SI). Example for scenarios/user_bearing.toml.

Fx = -k x - c vx, Fy = -k y - c vy (force on the journal). Memoryless: the outputs depend only on the
inputs set before the step. Build it with

    pythonfmu build -f scenarios/user_fmus/linear_bearing.py -d build/user_fmus

which writes build/user_fmus/LinearBearing.fmu (in a copy made by ``gearcosim examples --out ex``:
``-f ex/user_fmus/linear_bearing.py``, same ``-d``). Its variables follow the damper contract (inputs x, y,
vx, vy; outputs Fx, Fy), so it wires to the gear exactly as the ERSFD damper does.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial


class LinearBearing(Fmi2Slave):
    """Linear spring-damper bearing: Fx = -k x - c vx, Fy = -k y - c vy."""

    description = "Linear isotropic spring-damper bearing (user FMU example)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 2.0e7  # N/m
        self.c = 2.0e3  # N s/m
        self.x = self.y = self.vx = self.vy = 0.0
        self.Fx = self.Fy = 0.0
        self.register_variable(
            Real(
                "k",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description="stiffness (N/m)",
            )
        )
        self.register_variable(
            Real(
                "c",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description="damping (N s/m)",
            )
        )
        for name in ("x", "y", "vx", "vy"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description="journal (m, m/s)"))
        for name in ("Fx", "Fy"):
            self.register_variable(
                Real(
                    name,
                    causality=Fmi2Causality.output,
                    initial=Fmi2Initial.exact,
                    description="force on the journal (N)",
                )
            )

    def _update(self):
        self.Fx = -self.k * self.x - self.c * self.vx
        self.Fy = -self.k * self.y - self.c * self.vy

    def exit_initialization_mode(self):
        self._update()

    def do_step(self, current_time, step_size):
        self._update()
        return True
