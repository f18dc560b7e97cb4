"""Subcommands of the ``study`` wing (registered into ``tart`` by :mod:`tart.cli`)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this wing's subcommands to the ``tart`` parser."""
    register_session(subparsers)


def register_session(subparsers: argparse._SubParsersAction) -> None:
    """``tart session`` (the experimenter window) and ``tart coding import``."""
    from study.coding.command import add_coding_parser
    from study.session.command import add_session_parser

    add_session_parser(subparsers)
    add_coding_parser(subparsers)
