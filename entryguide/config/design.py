"""A campaign's design: its draw dimensions, and the run counts a Saltelli design can have."""
from __future__ import annotations

from entryguide.config.model import DISPERSED, Config, navigation_draws


def dimensions(config: Config) -> list[str]:
    """Names of a campaign's draw dimensions, in order: dispersions, then atmosphere, then noise, then the
    navigation's knowledge errors (last: switching navigation on changes no other draw)."""
    dims = [d.name for d in DISPERSED if d.name in config.dispersions]
    if config.atmosphere.model != "none":
        dims.append("atmosphere")
    if config.sensors.noisy:
        dims.append("noise")
    dims.extend(d.name for d in navigation_draws(config.setup.navigation))
    return dims


def saltelli_base(runs: int, n_dims: int) -> int | None:
    """N of a Saltelli design of ``runs`` rows over ``n_dims`` inputs (runs = N (D + 2), N a power of 2), or None."""
    n, rest = divmod(runs, n_dims + 2)
    return n if rest == 0 and n >= 2 and n & (n - 1) == 0 else None
