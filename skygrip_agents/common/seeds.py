"""The seed blocks (DESIGN.md): development seeds below :data:`REPORT_SEEDS`, report seeds from it up.

Seeds 0-199,999 are for development and tuning (100,000-199,999 were the report block
before 0.2: they are development seeds now); every published figure is measured on report
seeds from 200,000 up. A report run is played only by the command that makes its table:
everything that trains, collects, selects or tunes checks its seeds with
:func:`check_development_seeds`, the one guard, and so do the outputs made for looking into
single episodes (plots, videos, per-episode logs).
"""

from __future__ import annotations

from skygrip_env import ConfigError

__all__ = ["REPORT_SEEDS", "check_development_seeds"]

#: The first report seed: published figures are measured from here up, and nothing is tuned on them.
REPORT_SEEDS = 200_000


def check_development_seeds(first: int, count: int, what: str = "selection") -> None:
    """ConfigError unless seeds ``first`` .. ``first + count - 1`` all lie below the report seeds."""
    if first < 0 or first + count > REPORT_SEEDS:
        raise ConfigError(f"seeds {first}..{first + count - 1}: {what} must use development seeds, "
                          f"0..{REPORT_SEEDS - 1}, below the report seeds ({REPORT_SEEDS} up)")
