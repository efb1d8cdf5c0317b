"""The error of the bag tools: bad, empty or truncated files, missing topics, wrong robot."""

from pkm_dynamics.core.errors import PkmDynamicsError


class BagError(PkmDynamicsError):
    """An MCAP log cannot be used (the CLI prints one line and exits 2)."""

    reason = "bag"
