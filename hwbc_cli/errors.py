"""The few error types hwbc raises; the CLI turns them into exit codes."""


class HwbcError(Exception):
    """Base class of every error hwbc reports to a user."""


class ModelError(HwbcError):
    """A robot folder, robot file or frame name is missing or inconsistent."""


class ScenarioError(HwbcError):
    """A scenario file is malformed; the message names file, line and field path."""


class QPError(HwbcError):
    """The wrench-distribution QP failed even with soft constraints."""


class SimulationError(HwbcError):
    """The plant was asked to do something it must refuse (e.g. apply a non-finite torque)."""
