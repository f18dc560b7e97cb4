"""Subcommands of the ``robot`` wing (registered into ``tart`` by :mod:`tart.cli`)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this wing's subcommands to the ``tart`` parser."""
