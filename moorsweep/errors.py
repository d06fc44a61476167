"""Exception hierarchy of moorsweep."""


class MoorsweepError(Exception):
    """Base class of every error moorsweep raises on purpose."""


class ConfigError(MoorsweepError, ValueError):
    """Bad input: carries one line per problem, ``FILE: key.path: reason (got VALUE)``."""

    def __init__(self, lines: list[str]):
        self.lines = list(lines)
        super().__init__("\n".join(self.lines))


class SolverError(MoorsweepError, RuntimeError):
    """The time integration failed (blow-up, NaN, runaway strain) at a known time."""

    def __init__(self, reason: str, t: float):
        self.reason = reason
        self.t = float(t)
        super().__init__(f"{reason} at t = {t:.3f} s")
