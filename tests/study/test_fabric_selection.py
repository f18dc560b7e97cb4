"""Choosing fabrics from a catalogue and a confusion matrix."""

from __future__ import annotations

import pandas as pd
import pytest

from protocols import DesignError
from study.fabric_selection import read_catalogue, select_confused_fabrics


def matrix(names, rows):
    return pd.DataFrame(rows, index=names, columns=names, dtype=float)


def test_pairwise_prefers_mutually_confused_fabrics():
    # Hand computation: rates R = counts / 10. Pair scores R+R^T: A-B 0.5, C-D 0.4, E-A 0.3;
    # best 4-set is {A, B, C, D} (0.9) over {A, B, E, C} (0.5 + 0.3 + 0 ...).
    m = matrix(list("ABCDE"), [[5, 3, 0, 0, 2], [2, 8, 0, 0, 0], [0, 0, 8, 2, 0],
                               [0, 0, 2, 8, 0], [1, 0, 0, 0, 9]])
    assert select_confused_fabrics(m, 4) == ["A", "B", "C", "D"]


def test_per_fabric_keeps_lowest_diagonal():
    m = matrix(list("ABCDE"), [[5, 5, 0, 0, 0], [0, 9, 1, 0, 0], [0, 0, 7, 3, 0],
                               [0, 0, 0, 10, 0], [4, 0, 0, 0, 6]])
    # diagonal rates: A .5, B .9, C .7, D 1.0, E .6 -> lowest four: A, E, C, B
    assert select_confused_fabrics(m, 4, method="per-fabric") == ["A", "B", "C", "E"]


def test_k_larger_than_catalogue():
    m = matrix(list("ABCD"), [[1, 0, 0, 0]] * 4)
    with pytest.raises(DesignError, match="cannot choose 5 fabrics from 4"):
        select_confused_fabrics(m, 5)


def test_catalogue_formats(tmp_path):
    yaml_file = tmp_path / "c.yaml"
    yaml_file.write_text("fabrics:\n  - id: F01\n    weave: plain\n  - id: F02\n")
    assert read_catalogue(yaml_file) == ["F01", "F02"]
    text = tmp_path / "c.txt"
    text.write_text("# my fabrics\nF03\nF04  # denim\n")
    assert read_catalogue(text) == ["F03", "F04"]
    dupes = tmp_path / "c.csv"
    dupes.write_text("fabric,name\nF01,a\nF01,b\n")
    with pytest.raises(DesignError, match=r"c.csv: row 3: column 'fabric': fabric F01 is "
                                          r"listed twice"):
        read_catalogue(dupes)
