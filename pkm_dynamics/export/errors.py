"""The error of the exporters."""

from pkm_dynamics.core.errors import PkmDynamicsError


class ExportError(PkmDynamicsError):
    """An export could not be written (unknown language, missing exporter, unsupported model)."""

    reason = "export"
