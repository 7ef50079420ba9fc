"""Toy follower with an input and an output of each pythonfmu type (Real, Integer, Boolean, String).

Memoryless: each do_step maps the inputs held over the step to the outputs,
y = 2 u, k1 = k + 1, nb = not b, s1 = s + "!". Runs in-process and as a pythonfmu FMU.
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Initial
from pythonfmu.variables import Boolean, Integer, String


class GcsToyTypes(Fmi2Slave):
    """Every pythonfmu type in and out."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.k, self.b, self.s = 0.0, 0, False, ""
        self.y, self.k1, self.nb, self.s1 = 0.0, 1, True, "!"
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        discrete = {"causality": Fmi2Causality.input, "variability": Fmi2Variability.discrete}
        self.register_variable(Integer("k", **discrete))
        self.register_variable(Boolean("b", **discrete))
        self.register_variable(String("s", **discrete))
        self.register_variable(Real("y", causality=Fmi2Causality.output, initial=Fmi2Initial.exact))
        out = {
            "causality": Fmi2Causality.output,
            "variability": Fmi2Variability.discrete,
            "initial": Fmi2Initial.exact,
        }
        self.register_variable(Integer("k1", **out))
        self.register_variable(Boolean("nb", **out))
        self.register_variable(String("s1", **out))

    def do_step(self, current_time, step_size):
        self.y = 2.0 * self.u
        self.k1 = int(self.k) + 1
        self.nb = not self.b
        self.s1 = str(self.s) + "!"
        return True
