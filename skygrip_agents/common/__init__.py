"""What every layer of :mod:`skygrip_agents` uses: the agent protocol, the settings pattern,
validators, the ``K=V`` parser, the seed blocks, atomic files, provenance records and the command-line helpers.

The bottom layer: it imports nothing of :mod:`skygrip_agents` above it.
"""

from __future__ import annotations

from skygrip_agents.common.agent import Agent, ReportsMode, ReportsOverrides, ReportsTarget, SB3Predict
from skygrip_agents.common.arguments import (
    ArgumentParser,
    add_env_arguments,
    exit_on_error,
    parse_env_kwargs,
    positive_int,
)
from skygrip_agents.common.files import write_atomic, write_json
from skygrip_agents.common.literals import literal_value, parse_pairs
from skygrip_agents.common.provenance import file_hashes, provenance, sha256, with_provenance, write_result
from skygrip_agents.common.seeds import REPORT_SEEDS, check_development_seeds
from skygrip_agents.common.settings import Settings, settings_table
from skygrip_agents.common.validation import FINITE, above, below, check_real, errors_as

__all__ = [
    "FINITE", "REPORT_SEEDS", "Agent", "ArgumentParser", "ReportsMode", "ReportsOverrides", "ReportsTarget",
    "SB3Predict", "Settings",
    "above", "add_env_arguments", "below", "check_development_seeds", "check_real", "errors_as", "exit_on_error",
    "file_hashes", "literal_value", "parse_env_kwargs", "parse_pairs", "positive_int", "provenance",
    "settings_table", "sha256", "with_provenance", "write_atomic", "write_json", "write_result",
]
